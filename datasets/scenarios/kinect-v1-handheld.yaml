%YAML:1.0
---
# A second Kinect v1 as a hand-held capture shows it (issue 27's second real set): colour 640x480 like
# the depth map, a small 8x5 board of 30 mm on a larger panel held by a person at 0.8-2.5 m, and a
# fifth of the frames whose colour and depth are not from the same moment (the board moved 30-120 mm
# between them). Otherwise kinect-v1-real's sensor: raw disparity with Herrera's distortion, the dead
# right columns, edge dropout, holes, 8 walls; no IR images.
name: kinect-v1-handheld
level: image
board: { cols: 8, rows: 5, square_mm: 30., margin_mm: 20., panel_mm: [ 260., 180., 150., 320. ] }
cameras:
   left:  { model: pinhole, width: 640, height: 480, fx: 525.3, fy: 524.9, cx: 318.2, cy: 243.8,
            distortion: [ 0.21, -0.52, 0.0006, -0.0009, 0.38 ] }
   ir:    { model: pinhole, width: 640, height: 480, fx: 583.4, fy: 584.1, cx: 314.2, cy: 238.6,
            distortion: [ -0.03, 0.06, 0.0002, -0.0002, 0. ], images: false }
T_left_ir:    { axis_angle_deg: [ 0.4, -0.3, 0.2 ], translation_mm: [ -23.7, 0.6, -1.9 ] }
depth:
   encoding: kinect_disparity
   invalid: 2047
   model: herrera
   c0: 3.0946
   c1: -0.0028
   alpha: [ 1.8, 0.0029 ]
   pattern: { radial: 1., saddle: 0.4, waves: 0.2, wave_period_px: 150. }
   range_mm: [ 500., 4000. ]
   noise_disparity: 0.7
   hole_fraction: 0.02
   edge_dropout_px: 2
   dead_right_columns: 8
   background_mm: 3800.
board_frames: { layout: random, count: 24, distance_mm: [ 800., 2500. ], max_tilt_deg: 40., max_roll_deg: 20., ir_fraction: 0.6 }
wall_frames: { count: 8, distance_mm: [ 700., 2500. ], max_tilt_deg: 12. }
inconsistent_frames: { share: 0.2, kinds: [ moved_depth ], moved_mm: [ 30., 120. ] }
image: { supersample: 4, blur_px: 0.8, noise_grey: 2.5, black: 30., white: 220., background: 120., panel: 35. }
observations: { pixel_noise_px: 0.3 }
