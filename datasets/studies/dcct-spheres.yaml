%YAML:1.0
---
# Issue 28: the second seed's DCCT simulation (Staranowicz & Mariottini, Table 1's DCCT row), run by
# rigcal: 64 ball positions in a cube at 1-3 m, 0.5 px outline noise, 1 mm depth noise,
# 50 realizations. Columns as kinect-comparison's: translation, roll / pitch / yaw, the depth camera's
# fu, fv, u0, v0 (docs/spheres.md has the table beside the paper's).
# Run: build/rigcal study --spec datasets/studies/dcct-spheres.yaml --out out/studies/dcct-spheres
name: dcct-spheres
scenario: ../scenarios/dcct-spheres.yaml
realizations: 50
seed: 28
sweep:
   # dcct: the method as the second seed describes it; joint: rigcal's refinement of the outline points
   # and depth points themselves, started from dcct (docs/spheres.md).
   method: [ dcct, joint ]
