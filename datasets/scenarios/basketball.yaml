%YAML:1.0
---
# The second seed's real DCCT experiment (Staranowicz & Mariottini, Sect. 3.2, Table 2; issue 28) as a
# simulation: one basketball (radius 120 mm) at 50 positions 1-4 m away, along random rays of the
# colour view, seen by a Kinect v1: the kinect-v1 scenario's colour camera (640x480, with its lens
# distortion) and depth camera, raw 11-bit disparity (2047 = none) with Herrera's distortion and its
# decay with disparity, 0.7 disparity units of noise, holes and edge dropout; a room wall 4.5 m away.
# No IR images. Image level: the ball is rendered into the colour images and found there.
name: basketball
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
   alpha: [ 1.8, 0.0029 ]
   pattern: { radial: 1., saddle: 0.4, waves: 0.2, wave_period_px: 150. }
   range_mm: [ 500., 5000. ]
   noise_disparity: 0.7
   hole_fraction: 0.02
   edge_dropout_px: 2
   background_mm: 4500.
board_frames: { count: 0 }
sphere_frames: { count: 50, radius_mm: 120., layout: random, distance_mm_range: [ 1000., 4000. ] }
image: { supersample: 4, blur_px: 0.6, noise_grey: 2., black: 25., white: 230., background: 120. }
observations: { pixel_noise_px: 0.3 }
