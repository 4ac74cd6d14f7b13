%YAML:1.0
---
# A pinhole stereo pair with a narrower field (1280x960, f = 900 px: 71 degrees across) and the same
# kind of depth sensor as the default rig. The rectified left camera's focal length is larger than
# the IR camera's, so registration has to upsample the depth map (the case that leaves holes when
# depth pixels are scattered as points).
name: pinhole-rgbd
level: observations
board: { cols: 9, rows: 6, square_mm: 40., margin_mm: 40. }
cameras:
   left:  { model: pinhole, width: 1280, height: 960, fx: 900., fy: 900.8, cx: 642.5, cy: 478.9,
            distortion: [ -0.12, 0.06, 0.0004, -0.0003, -0.01 ] }
   right: { model: pinhole, width: 1280, height: 960, fx: 898.4, fy: 899.1, cx: 636.2, cy: 483.3,
            distortion: [ -0.115, 0.055, -0.0002, 0.0004, -0.008 ] }
   ir:    { model: pinhole, width: 640, height: 480, fx: 570.3, fy: 571.1, cx: 318.4, cy: 241.7,
            distortion: [ -0.06, 0.09, 0.0006, -0.0004, -0.04 ] }
T_left_right: { axis_angle_deg: [ 0.3, -0.5, 0.2 ], translation_mm: [ 80.4, 0.5, -0.4 ] }
T_left_ir:    { axis_angle_deg: [ 0.6, -0.9, 0.3 ], translation_mm: [ 40.2, -30.5, -4.0 ] }
depth:
   unit_mm: 1.
   shift_u: 3.
   shift_v: 0.
   W: [ 0., 1.5e-3, 6.e-7 ]
   pattern: { radial: 1., saddle: 0.35, waves: 0.25, wave_period_px: 170. }
   range_mm: [ 400., 4000. ]
   noise_mm: 0.3
   noise_mm_at_1m: 1.0
   hole_fraction: 0.03
   edge_dropout_px: 2
   background_mm: 3200.
board_frames: { layout: random, count: 30, distance_mm: [ 600., 2000. ], max_tilt_deg: 45., max_roll_deg: 25., ir_fraction: 0.5 }
wall_frames: { count: 6, distance_mm: [ 900., 3000. ], max_tilt_deg: 10. }
observations: { pixel_noise_px: 0.2 }
