# The same two variants over seeds 0-4, the seeds every setting was chosen
# on (docs/results.md):
#   mns-drake sweep scenarios/sweeps/pixels_tuning.yaml --out sweeps/pixels_tuning
# 10 runs, about 70 minutes on two cores.
scenarios: [scenarios/default.yaml]
variants:
  - {name: detector}
  - {name: label_parts, overlays: [scenarios/ablation_label_parts.yaml]}
seeds: [0, 1, 2, 3, 4]
