# The headline: the default scenario (body parts from depth through each
# channel's learned part detector) and the label-image oracle, over the
# held-out seeds 5-9, on which nothing was chosen (docs/results.md):
#   mns-drake sweep scenarios/sweeps/pixels_held_out.yaml --out sweeps/pixels_held_out
# 10 runs, about 70 minutes on two cores.
scenarios: [scenarios/default.yaml]
variants:
  - {name: detector}
  - {name: label_parts, overlays: [scenarios/ablation_label_parts.yaml]}
seeds: [5, 6, 7, 8, 9]
