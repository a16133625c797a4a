# The representation levers measured for the open set (docs/
# view_invariance.md, "What is left"; the valley split's in docs/
# scenario.md), each over the default scenario and the open set, seeds 0
# and 1 (the valley split was measured at seeds 0-4, the per-feature
# tests at seeds 0-3):
#   mns-drake sweep scenarios/sweeps/representation.yaml --out sweeps/representation
# 20 runs, about two and a half hours on two cores.
scenarios: [scenarios/default.yaml]
variants:
  - {name: default}
  - {name: open_set, overlays: [scenarios/open_set.yaml]}
  # 24 slow features, every test as it is (stricter in 24 dimensions).
  - {name: features_24, set: "{stsp: {n_components: 24}}"}
  - {name: open_set_features_24, overlays: [scenarios/open_set.yaml],
     set: "{stsp: {n_components: 24}}"}
  # 24 slow features, every vigilance and recall_match raised to the
  # power 24/16: the same per-feature distance as with 16.
  - {name: features_24_per_feature,
     set: &per_feature "{stsp: {n_components: 24}, pf: {vigilance: 0.7837, recall_match: 0.001}, stsa: {vigilance: 0.7837, recall_match: 0.001, own_view_end_vigilance: 0.926, own_view_loose_end_vigilance: 0.7837, own_view_loose_path_vigilance: 0.8538, known_view_path_vigilance: 0.6109, new_direction_end_vigilance: [0.7837, 0.6495], new_direction_path_vigilance: 0.5240}}"}
  - {name: open_set_features_24_per_feature,
     overlays: [scenarios/open_set.yaml], set: *per_feature}
  # A view-tolerant kernel dictionary of 800 atoms (500 by default).
  - {name: tolerant_dictionary_800,
     set: "{viewpoint_variety: {max_dictionary: 800}}"}
  - {name: open_set_tolerant_dictionary_800,
     overlays: [scenarios/open_set.yaml],
     set: "{viewpoint_variety: {max_dictionary: 800}}"}
  # The valley split waiting 5 frames for the rise (3 by default).
  - {name: valley_frames_5, set: "{stsp: {valley_frames: 5}}"}
  - {name: open_set_valley_frames_5, overlays: [scenarios/open_set.yaml],
     set: "{stsp: {valley_frames: 5}}"}
seeds: [0, 1]
