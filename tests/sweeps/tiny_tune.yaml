# Tuning on the tiny scenario (the tests): STSp's start threshold and F5's
# vigilance, for the self view's segmentation F1 and the trained views'
# recall (as a share).
scenarios: [tests/sweeps/tiny.yaml]
seeds: [0]
parameters:
  - {field: stsp.tau, low: 0.001, high: 0.004, log: true}
  - {field: f5.vigilance, low: 0.7, high: 0.95}
objective:
  - {path: segmentation.per_view.v0.boundary_f1, weight: 1.0}
  - {path: recall.overall_pct, weight: 0.01}
direction: maximize
trials: 4
sampler_seed: 0
