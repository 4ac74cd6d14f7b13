%YAML:1.0
---
# Corner noise from 0.1 to 1.0 px on the default rig (fisheye stereo + Structure Sensor), staged
# against joint, at observation level (noisy corners, no images). The joint runs compute the
# covariance, so the summary's efficiency check compares the predicted sigmas with the scatter.
# Run: build/rigcal study --spec datasets/studies/noise-sweep.yaml --out out/studies/noise-sweep
name: noise-sweep
scenario: ../scenarios/default.yaml
realizations: 30
seed: 1
set:
   depth_step_px: 4
sweep:
   pixel_noise_px: [ 0.1, 0.3, 0.6, 1.0 ]
   method: [ staged, joint ]
