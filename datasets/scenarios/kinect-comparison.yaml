%YAML:1.0
---
# The second paper's simulation (Staranowicz & Mariottini, Sect. 3.1): 12 planes with a 9x9 grid on
# a hemisphere, 9 viewpoints about 3 m away, 0.5 px pixel noise, 1 mm depth noise; an RGB camera as
# left and the depth sensor's IR camera, at observation level. Kinect-like intrinsics, 25 mm baseline.
name: kinect-comparison
level: observations
board: { cols: 9, rows: 9, square_mm: 80., margin_mm: 40. }
cameras:
   left: { model: pinhole, width: 640, height: 480, fx: 525., fy: 525., cx: 319.5, cy: 239.5,
           distortion: [ 0., 0., 0., 0., 0. ] }
   ir:   { model: pinhole, width: 640, height: 480, fx: 580., fy: 580., cx: 314.5, cy: 235.5,
           distortion: [ 0., 0., 0., 0., 0. ] }
T_left_ir: { axis_angle_deg: [ 0.2, -0.3, 0.1 ], translation_mm: [ -25., 0., 0. ] }
depth:
   unit_mm: 1.
   shift_u: 0.
   shift_v: 0.
   W: [ 0., 0., 0. ]
   range_mm: [ 400., 8000. ]
   noise_mm: 1.
   noise_mm_at_1m: 0.
   hole_fraction: 0.
   edge_dropout_px: 0
   background_mm: 6000.
board_frames: { layout: hemisphere, planes: 12, viewpoints: 9, radius_mm: 3000., spread_deg: 35., max_roll_deg: 20. }
observations: { pixel_noise_px: 0.5 }
