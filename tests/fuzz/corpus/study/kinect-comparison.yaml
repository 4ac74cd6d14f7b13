%YAML:1.0
---
# The second paper's simulation (Staranowicz & Mariottini, Table 1): 12 planes of 9x9 corners on a
# hemisphere, 9 viewpoints about 3 m away, 0.5 px corner noise, 1 mm depth noise, 50 realizations.
# Its columns: the colour-depth translation error, roll / pitch / yaw errors, and the depth camera's
# intrinsics fu, fv, u0, v0. Here `left` is the colour camera and `ir` the depth camera.
# Run: build/rigcal study --spec datasets/studies/kinect-comparison.yaml --out out/studies/kinect-comparison
name: kinect-comparison
scenario: ../scenarios/kinect-comparison.yaml
realizations: 50
seed: 1
set:
   # Every 4th depth pixel in rows and columns: 4x fewer depth residuals, 35 s instead of 135 s per
   # joint run on one core (measured on this scenario, seed 1).
   depth_step_px: 4
sweep:
   method: [ staged, joint ]
   # The second seed's methods use no IR images: 0 drops the ir corners (a depth-only sensor, its
   # intrinsics and T_left_ir from the depth maps); linear is Zhang & Zhang's Z' = mu Z + eta.
   ir_images: [ 1, 0 ]
   depth_model: [ polynomial, linear ]
