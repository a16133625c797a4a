# Ablation: STSa's recall tests as before them (docs/view_invariance.md,
# "Recall tests"): every camera's end frames at the memory's vigilance,
# no path test, no second try of a camera's own classes, no looser tests
# for a view read through another's channel, and no check of a camera's
# own answer by its view-tolerant classes; PF's self view without a path
# test.
pf:
  path_vigilance: 0.0
stsa:
  own_view_end_vigilance: 0.85
  own_view_loose_end_vigilance: 0.0
  known_view_path_vigilance: 0.0
  new_direction_end_vigilance: [0.85]
  new_direction_path_vigilance: 0.0
  new_direction_loose_ends: 2
  own_view_tolerant_end_vigilance: 0.0
