# Held-out seeds for what was chosen on seeds 0-4: checked_recall.yaml's
# two variants (the default scenario and the open set) at seeds 5 and 6,
# the held_out runs of tune_recall_tests.yaml:
#   mns-drake sweep scenarios/sweeps/held_out.yaml --out sweeps/held_out
# 4 runs, about 20 minutes on two cores.
scenarios: [scenarios/default.yaml]
variants:
  - {name: checked}
  - {name: open_set_checked, overlays: [scenarios/open_set.yaml]}
seeds: [5, 6]
