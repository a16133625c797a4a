# 24 own slow features per view and 16 view-tolerant ones (segmented on
# all 24, or on the slowest 16), every
# vigilance stated per 16 features (pf/stsa.vigilance_features), over the
# default scenario and the open set, seeds 0-4 (docs/view_invariance.md,
# "What is left"):
#   mns-drake sweep scenarios/sweeps/tolerant_features.yaml --out sweeps/tolerant_features
# 20 runs, about 80 minutes on two cores.
scenarios: [scenarios/default.yaml]
variants:
  - {name: own_24_tolerant_16,
     set: &lever "{stsp: {n_components: 24}, viewpoint_variety: {n_components: 16}, pf: {vigilance_features: 16}, stsa: {vigilance_features: 16}}"}
  - {name: open_set_own_24_tolerant_16, overlays: [scenarios/open_set.yaml],
     set: *lever}
  # The same, segmented on the slowest 16 (stsp.segmentation_components):
  # the default's segments, 24 features memorized.
  - {name: own_24_segmenting_16,
     set: &segmenting "{stsp: {n_components: 24, segmentation_components: 16}, viewpoint_variety: {n_components: 16}, pf: {vigilance_features: 16}, stsa: {vigilance_features: 16}}"}
  - {name: open_set_own_24_segmenting_16,
     overlays: [scenarios/open_set.yaml], set: *segmenting}
seeds: [0, 1, 2, 3, 4]
