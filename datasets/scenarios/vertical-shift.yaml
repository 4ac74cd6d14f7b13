%YAML:1.0
---
# A rig rigcal's defaults were not tuned to: a narrower fisheye pair (640x480, about 112 degrees
# across), a board that looks the same turned by 180 degrees (9x7 inner corners: cols + rows even),
# and a depth sensor whose misalignment has a vertical part, (3.2, -0.4) px. The IR camera and the
# depth distortion are the default rig's.
name: vertical-shift
level: image
board: { cols: 9, rows: 7, square_mm: 40., margin_mm: 40. }
cameras:
   left:  { model: fisheye, width: 640, height: 480, fx: 330., fy: 330.4, cx: 321.6, cy: 238.9,
            distortion: [ 0.025, -0.008, 0.0015, -0.0002 ] }
   right: { model: fisheye, width: 640, height: 480, fx: 329.1, fy: 329.6, cx: 317.2, cy: 242.3,
            distortion: [ 0.022, -0.007, 0.0012, -0.00018 ] }
   ir:    { model: pinhole, width: 640, height: 480, fx: 570.3, fy: 571.1, cx: 318.4, cy: 241.7,
            distortion: [ -0.06, 0.09, 0.0006, -0.0004, -0.04 ] }
T_left_right: { axis_angle_deg: [ -0.3, 0.5, 0.2 ], translation_mm: [ 64.8, -0.4, 0.7 ] }
T_left_ir:    { axis_angle_deg: [ 0.6, -0.9, 0.5 ], translation_mm: [ 31.5, -30.0, -5.0 ] }
depth:
   unit_mm: 1.
   shift_u: 3.2
   shift_v: -0.4
   W: [ 0., 1.5e-3, 6.e-7 ]
   pattern: { radial: 1., saddle: 0.35, waves: 0.25, wave_period_px: 170. }
   range_mm: [ 400., 4000. ]
   noise_mm: 0.
   noise_mm_at_1m: 0.8
   hole_fraction: 0.01
   edge_dropout_px: 2
   background_mm: 3500.
board_frames: { layout: random, count: 30, distance_mm: [ 600., 2000. ], max_tilt_deg: 45., max_roll_deg: 25., ir_fraction: 0.5 }
wall_frames: { count: 8, distance_mm: [ 1000., 3000. ], max_tilt_deg: 8. }
image: { supersample: 4, blur_px: 0.6, noise_grey: 2., black: 25., white: 230., background: 120. }
observations: { pixel_noise_px: 0.3 }
