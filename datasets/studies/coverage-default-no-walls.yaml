%YAML:1.0
---
# Issue 31: on the default rig without wall frames (D held for lack of walls, its spread carried into
# the sigmas: docs/joint.md, "Held is not known"), does the covariance predict the scatter, and are the
# answers unbiased? 20 realizations at observation level, joint only; the summary's efficiency check
# gives per parameter the mean signed error, the spread and the RMS predicted sigma (docs/studies.md,
# "Coverage").
# Run: build/rigcal study --spec datasets/studies/coverage-default-no-walls.yaml --out out/studies/coverage-default-no-walls
name: coverage-default-no-walls
scenario: ../scenarios/default-no-walls.yaml
realizations: 20
seed: 11
set:
   method: joint
   depth_step_px: 4
