# A trained camera's own answer checked by its view-tolerant class of the
# same motor class (stsa.own_view_tolerant_end_vigilance: 0.8) and PF's
# path test (pf.path_vigilance: 0.8), the defaults since this sweep, over
# the default scenario and the open set, seeds 0-4 (docs/view_invariance.md,
# "Checked by body parts"; `mns-drake replay RUN --set "{stsa:
# {own_view_tolerant_end_vigilance: 0}}"` gives STSa's recall without the
# check on the same frames):
#   mns-drake sweep scenarios/sweeps/checked_recall.yaml --out sweeps/checked
# 10 runs, about 50 minutes on two cores.
scenarios: [scenarios/default.yaml]
variants:
  - {name: checked}
  - {name: open_set_checked, overlays: [scenarios/open_set.yaml]}
seeds: [0, 1, 2, 3, 4]
