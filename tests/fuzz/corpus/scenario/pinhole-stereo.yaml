%YAML:1.0
---
# Two pinhole cameras only: no IR, no depth.
name: pinhole-stereo
level: image
board: { cols: 9, rows: 6, square_mm: 40., margin_mm: 30. }
cameras:
   left:  { model: pinhole, width: 1024, height: 768, fx: 820., fy: 821.5, cx: 515.2, cy: 381.9,
            distortion: [ -0.21, 0.12, 0.0008, -0.0005, -0.03 ] }
   right: { model: pinhole, width: 1024, height: 768, fx: 818.3, fy: 819.0, cx: 509.8, cy: 386.4,
            distortion: [ -0.20, 0.11, -0.0004, 0.0006, -0.025 ] }
T_left_right: { axis_angle_deg: [ 0.4, -1.2, 0.3 ], translation_mm: [ 120.5, 0.8, 1.1 ] }
board_frames: { layout: random, count: 40, distance_mm: [ 400., 1000. ], max_tilt_deg: 50., max_roll_deg: 20., ir_fraction: 0. }
image: { supersample: 4, blur_px: 0.6, noise_grey: 2., black: 25., white: 230., background: 120. }
observations: { pixel_noise_px: 0.3 }
