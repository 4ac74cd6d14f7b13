%YAML:1.0
---
# The paper's rig (default.yaml's cameras, transforms and Structure Sensor) in ordinary scenes, for
# `rigcal fuse` and the scene check (issue 29, docs/apply.md "Scene frames"): 30 frames of a textured
# floor, back wall (6-10 m, beyond the sensor's 4 m) and side wall with five panels at 0.5-4 m in the
# sensor's view, a fifth of them dark (no depth). No board: calibrate the rig with `default`, whose
# truth is the same rig, or fuse with this dataset's ground_truth.yaml.
name: fusion-default
level: image
board: { cols: 9, rows: 6, square_mm: 40., margin_mm: 40. }
cameras:
   left:  { model: fisheye, width: 1280, height: 800, fx: 480., fy: 480.6, cx: 641.3, cy: 398.2,
            distortion: [ 0.03, -0.01, 0.002, -0.0003 ] }
   right: { model: fisheye, width: 1280, height: 800, fx: 478.9, fy: 479.4, cx: 636.8, cy: 402.5,
            distortion: [ 0.028, -0.0085, 0.0016, -0.00025 ] }
   ir:    { model: pinhole, width: 640, height: 480, fx: 570.3, fy: 571.1, cx: 318.4, cy: 241.7,
            distortion: [ -0.06, 0.09, 0.0006, -0.0004, -0.04 ] }
T_left_right: { axis_angle_deg: [ 0.25, -0.6, 0.15 ], translation_mm: [ 60.2, 0.3, -0.6 ] }
T_left_ir:    { axis_angle_deg: [ -0.8, 1.1, 0.4 ], translation_mm: [ 29.5, -34.0, -6.0 ] }
depth:
   unit_mm: 1.
   shift_u: 3.
   shift_v: 0.
   W: [ 0., 1.5e-3, 6.e-7 ]
   pattern: { radial: 1., saddle: 0.35, waves: 0.25, wave_period_px: 170. }
   range_mm: [ 400., 4000. ]
   noise_mm: 0.
   noise_mm_at_1m: 0.8
   hole_fraction: 0.01
   edge_dropout_px: 2
   background_mm: 3500.
board_frames: { count: 0 }
scene_frames: { count: 30, distance_mm: [ 500., 10000. ], objects: 5, dark_share: 0.2 }
image: { supersample: 2, blur_px: 0.6, noise_grey: 2., black: 25., white: 230., background: 120. }
