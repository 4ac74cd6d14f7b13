%YAML:1.0
---
# A corners-only fisheye stereo set of the size people calibrate with: the default rig's fisheye pair
# (1280x800), an 8x6 board (48 corners), 34 views, corner observations with 0.1 px noise and no
# images. The speed comparison with OpenCV's fisheye::stereoCalibrate (tools/bench_stereo.cc) uses it.
name: fisheye-stereo-corners
level: observations
board: { cols: 8, rows: 6, square_mm: 40., margin_mm: 40. }
cameras:
   left:  { model: fisheye, width: 1280, height: 800, fx: 480., fy: 480.6, cx: 641.3, cy: 398.2,
            distortion: [ 0.03, -0.01, 0.002, -0.0003 ] }
   right: { model: fisheye, width: 1280, height: 800, fx: 478.9, fy: 479.4, cx: 636.8, cy: 402.5,
            distortion: [ 0.028, -0.0085, 0.0016, -0.00025 ] }
T_left_right: { axis_angle_deg: [ 0.25, -0.6, 0.15 ], translation_mm: [ 60.2, 0.3, -0.6 ] }
board_frames: { layout: random, count: 34, distance_mm: [ 500., 1800. ], max_tilt_deg: 45., max_roll_deg: 25., ir_fraction: 0. }
observations: { pixel_noise_px: 0.1 }
