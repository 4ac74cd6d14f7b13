%YAML:1.0
---
# The covariance's prediction against the scatter on a corners-only pinhole pair at 1 px corner
# noise (the case whose covariance used to fail as rank-deficient), 20 realizations, joint only.
# Run: build/rigcal study --spec datasets/studies/coverage-pinhole-stereo.yaml --out out/studies/coverage-pinhole-stereo
name: coverage-pinhole-stereo
scenario: ../scenarios/pinhole-stereo.yaml
realizations: 20
seed: 7
set:
   method: joint
   pixel_noise_px: 1.0
