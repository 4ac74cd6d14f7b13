%YAML:1.0
---
# The second seed's DCCT simulation (Staranowicz & Mariottini, Sect. 3.1, Table 1; issue 28): 64 ball
# positions inside a cube (2 m a side, centred 2 m ahead: balls at 1-3 m) in front of a Kinect-like rig, 0.5 px noise on the outline points, 1 mm on
# the depth. The same cameras as kinect-comparison: `left` is the colour camera (525 px), `ir` the
# depth camera (580 px, no IR images), T_left_ir 25 mm; no depth distortion (W = 0), no shift, as DCCT
# models it. A basketball's radius, 120 mm. Observation level: the ball is not rendered into images.
name: dcct-spheres
level: observations
board: { cols: 9, rows: 9, square_mm: 80., margin_mm: 40. }
cameras:
   left: { model: pinhole, width: 640, height: 480, fx: 525., fy: 525., cx: 319.5, cy: 239.5,
           distortion: [ 0., 0., 0., 0., 0. ] }
   ir:   { model: pinhole, width: 640, height: 480, fx: 580., fy: 580., cx: 314.5, cy: 235.5,
           distortion: [ 0., 0., 0., 0., 0. ], images: false }
T_left_ir: { axis_angle_deg: [ 0.2, -0.3, 0.1 ], translation_mm: [ -25., 0., 0. ] }
depth:
   unit_mm: 1.
   shift_u: 0.
   shift_v: 0.
   W: [ 0., 0., 0. ]
   range_mm: [ 400., 6000. ]
   noise_mm: 1.
   noise_mm_at_1m: 0.
   hole_fraction: 0.
   edge_dropout_px: 0
   background_mm: 8000.
board_frames: { count: 0 }
sphere_frames: { count: 64, radius_mm: 120., layout: cube, distance_mm: 2000., side_mm: 2000., outline_points: 100 }
observations: { pixel_noise_px: 0.5 }
