%YAML:1.0
---
# A Kinect v2 as iai_kinect2 records it: colour 1920x1080, IR 512x424 at 16 bit (dark, the board's
# squares a few hundred values apart, saturated speckles), ToF depth in mm on the IR grid (the same
# sensor: no shift) whose error grows with distance, a small 5x7 board of 30 mm squares (iai_kinect2's
# default, 180-degree symmetric, printed with white squares at its corners) at 0.7-1.5 m, no walls.
name: kinect-v2
level: image
board: { cols: 5, rows: 7, square_mm: 30., margin_mm: 20., inverted: 1 }
cameras:
   left:  { model: pinhole, width: 1920, height: 1080, fx: 1060.5, fy: 1061.2, cx: 955.2, cy: 540.7,
            distortion: [ 0.05, -0.07, 0.001, -0.002, 0.01 ] }
   ir:    { model: pinhole, width: 512, height: 424, fx: 365.1, fy: 365.3, cx: 256.9, cy: 207.2,
            distortion: [ 0.09, -0.27, 0.0004, -0.0003, 0.09 ] }
T_left_ir:    { axis_angle_deg: [ 0.25, -0.35, 0.1 ], translation_mm: [ -52.1, 0.3, 1.1 ] }
depth:
   unit_mm: 1.
   model: polynomial
   W: [ 18., 0.006, 0. ]              # a correction by distance alone: 24 mm at 1 m, 27 mm at 1.5 m
   pattern: { constant: 1. }
   range_mm: [ 500., 4500. ]
   noise_mm: 1.
   noise_mm_at_1m: 0.5
   hole_fraction: 0.01
   edge_dropout_px: 2
   background_mm: 4000.
board_frames: { layout: random, count: 30, distance_mm: [ 700., 1500. ], max_tilt_deg: 40., max_roll_deg: 25., ir_fraction: 0.7 }
image: { supersample: 4, blur_px: 0.7, noise_grey: 2., black: 25., white: 225., background: 110., ir_bits: 16, ir_scale: 20.,
         ir_offset: 1500., ir_speckles: 0.002 }
observations: { pixel_noise_px: 0.3 }
