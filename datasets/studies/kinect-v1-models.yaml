%YAML:1.0
---
# The second seed's depth models on a Kinect v1 as Herrera et al. describe it (raw 11-bit disparity,
# a spatial distortion that fades with distance, no IR images): rigcal's joint with Herrera's
# disparity-domain model, the paper's polynomial model (Z from c0, c1 first) and Zhang & Zhang's
# linear Z' = mu Z + eta, on the same realizations. Observation level (noisy corners, 0.3 px), so
# that the depth models and not the corner detector make the difference.
# Run: build/rigcal study --spec datasets/studies/kinect-v1-models.yaml --out out/studies/kinect-v1-models
name: kinect-v1-models
scenario: ../scenarios/kinect-v1.yaml
realizations: 20
seed: 1
set:
   level: observations
sweep:
   method: [ joint ]
   depth_model: [ herrera, polynomial, linear ]
