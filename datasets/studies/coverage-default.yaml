%YAML:1.0
---
# Does the joint covariance predict the scatter, and are the answers unbiased? 20 realizations of the
# default rig at observation level with 0.1 and 0.3 px corner noise, joint only. The summary's
# efficiency check gives, per parameter, the mean signed error, the spread of the signed errors and
# the RMS of the predicted sigma (docs/studies.md, "Coverage").
# docs/studies.md gives the figures of --realizations 160 (the ratio is uncertain by about 1/sqrt(2 n):
# 16% at 20 realizations, 6% at 160).
# Run: build/rigcal study --spec datasets/studies/coverage-default.yaml --out out/studies/coverage-default
name: coverage-default
scenario: ../scenarios/default.yaml
realizations: 20
seed: 11
set:
   method: joint
   depth_step_px: 4
sweep:
   pixel_noise_px: [ 0.1, 0.3 ]
