# Optuna over the recall tests (PF's and STSa's thresholds,
# docs/view_invariance.md sections 3 and 5), on replays of saved runs: each
# trial decides the recall of checked_recall.yaml's ten runs again (seconds
# a run, nothing simulated), for the trained views' recall, the views never
# trained's (a wrong answer costing five failures) and the open set's share
# rejected, pooled over the runs; the best trial's values and the
# defaults' are then read on the held-out seeds of held_out.yaml.
#   mns-drake sweep scenarios/sweeps/checked_recall.yaml --out sweeps/checked
#   mns-drake sweep scenarios/sweeps/held_out.yaml --out sweeps/held_out
#   mns-drake tune scenarios/sweeps/tune_recall_tests.yaml --out sweeps/tune_recall
# A trial about 75 s on two cores. The ranges keep each second try's end
# test below its first (own_view_loose_end_vigilance < own_view_end_vigilance).
replay: ["sweeps/checked/runs/*/seed_*"]
held_out: ["sweeps/held_out/runs/*/seed_*"]
parameters:
  - {field: stsa.own_view_end_vigilance, low: 0.9, high: 0.99}
  - {field: stsa.own_view_loose_end_vigilance, low: 0.75, high: 0.89}
  - {field: stsa.own_view_loose_path_vigilance, low: 0.8, high: 0.97}
  - {field: stsa.known_view_path_vigilance, low: 0.5, high: 0.9}
  - {field: stsa.new_direction_path_vigilance, low: 0.5, high: 0.8}
  - {field: stsa.own_view_tolerant_end_vigilance, low: 0.5, high: 0.95}
  - {field: pf.path_vigilance, low: 0.6, high: 0.95}
objective:
  - {path: recall.overall_pct, weight: 1.0}
  - {path: recall.never_trained.recall_pct, weight: 1.0}
  - {path: recall.never_trained.wrong_pct, weight: -5.0}
  - {path: recall.open_set.rejected_pct, weight: 1.0}
direction: maximize
trials: 24
sampler_seed: 0
