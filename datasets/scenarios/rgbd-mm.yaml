%YAML:1.0
---
# A RealSense / Structure-style RGB-D sensor as most users have it: one colour camera and a depth
# map in millimetres with the paper's polynomial distortion, and no IR images (the depth camera is
# known from the depth maps alone: docs/conventions.md, "Depth-only sensors").
name: rgbd-mm
level: observations
board: { cols: 9, rows: 6, square_mm: 40., margin_mm: 40. }
cameras:
   left:  { model: pinhole, width: 1280, height: 720, fx: 910.4, fy: 909.8, cx: 641.7, cy: 362.3,
            distortion: [ 0.08, -0.17, 0.0005, -0.0004, 0.09 ] }
   ir:    { model: pinhole, width: 640, height: 480, fx: 572.6, fy: 571.9, cx: 321.3, cy: 238.6,
            distortion: [ -0.03, 0.06, 0.0003, -0.0002, -0.02 ], images: false }
T_left_ir:    { axis_angle_deg: [ 0.4, -0.3, 0.2 ], translation_mm: [ 15.1, 0.3, -0.8 ] }
depth:
   unit_mm: 1.
   W: [ 0., 1.5e-3, 6.e-7 ]
   pattern: { radial: 1., saddle: 0.35, waves: 0.25, wave_period_px: 170. }
   range_mm: [ 300., 4000. ]
   noise_mm: 0.3
   noise_mm_at_1m: 1.0
   hole_fraction: 0.02
   edge_dropout_px: 2
   background_mm: 3500.
board_frames: { layout: random, count: 30, distance_mm: [ 500., 2500. ], max_tilt_deg: 45., max_roll_deg: 25., ir_fraction: 0.7 }
wall_frames: { count: 10, distance_mm: [ 600., 2500. ], max_tilt_deg: 12. }
observations: { pixel_noise_px: 0.2 }
