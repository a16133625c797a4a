# Tuning the thresholds the paper sets by hand, on the quick scenario at
# two seeds: STSp's start and end thresholds (tau, tau_end) and the
# vigilance of F5, PF and STSa; for the mean of the self view's
# segmentation F1 and the trained views' recall (as a share).
#   mns-drake tune scenarios/sweeps/tune_thresholds.yaml --out tune
scenarios: [scenarios/quick.yaml]
seeds: [1, 2]
parameters:
  - {field: stsp.tau, low: 0.0005, high: 0.005, log: true}
  - {field: stsp.tau_end, low: 0.005, high: 0.02, log: true}
  - {field: f5.vigilance, low: 0.7, high: 0.95}
  - {field: pf.vigilance, low: 0.7, high: 0.95}
  - {field: stsa.vigilance, low: 0.7, high: 0.95}
objective:
  - {path: segmentation.per_view.v0.boundary_f1, weight: 0.5}
  - {path: recall.overall_pct, weight: 0.005}
direction: maximize
trials: 30
sampler_seed: 0
