%YAML:1.0
---
# A Kinect v1 as the second seed (Staranowicz & Mariottini) and Herrera et al. calibrate it: a 640x480
# colour camera and the depth camera, raw 11-bit disparity (2047 = no measurement) with Herrera's
# disparity-domain distortion, and no IR images: the depth camera is known from the depth maps alone
# (docs/conventions.md, "Depth-only sensors"). Depth intrinsics near the values Herrera et al.
# publish (f 585-590 px); the depth map's own principal point (no separate IR shift).
name: kinect-v1
level: image
board: { cols: 8, rows: 6, square_mm: 50., margin_mm: 30. }
cameras:
   left:  { model: pinhole, width: 640, height: 480, fx: 521.2, fy: 520.6, cx: 318.4, cy: 243.7,
            distortion: [ 0.19, -0.48, 0.0008, -0.0006, 0.32 ] }
   ir:    { model: pinhole, width: 640, height: 480, fx: 585.8, fy: 584.9, cx: 317.6, cy: 240.9,
            distortion: [ -0.05, 0.12, 0.0004, -0.0003, -0.08 ], images: false }
T_left_ir:    { axis_angle_deg: [ 0.35, -0.25, 0.15 ], translation_mm: [ 25.2, 0.4, -1.1 ] }
depth:
   encoding: kinect_disparity
   invalid: 2047
   model: herrera
   c0: 3.0946
   c1: -0.0028
   alpha: [ 1.8, 0.0029 ]              # D exp(a0 - a1 d): 1.2 disparity units at 0.7 m, 0.4 at 3 m (D RMS 1)
   pattern: { radial: 1., saddle: 0.4, waves: 0.2, wave_period_px: 150. }
   range_mm: [ 500., 4000. ]
   noise_disparity: 0.7
   hole_fraction: 0.02
   edge_dropout_px: 2
   background_mm: 3800.
board_frames: { layout: random, count: 26, distance_mm: [ 700., 3200. ], max_tilt_deg: 45., max_roll_deg: 25., ir_fraction: 0.5 }
wall_frames: { count: 12, distance_mm: [ 500., 1600. ], max_tilt_deg: 15. }
image: { supersample: 4, blur_px: 0.6, noise_grey: 2., black: 25., white: 230., background: 120. }
observations: { pixel_noise_px: 0.3 }
