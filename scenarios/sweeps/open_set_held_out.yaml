# The open set (scenarios/open_set.yaml: five raise-lower pairs babbled,
# all 24 primitives performed) with the default's part detectors and
# routing from pixels, on the held-out seeds 5-9 (docs/results.md):
#   mns-drake sweep scenarios/sweeps/open_set_held_out.yaml --out sweeps/open_set_held_out
scenarios: [scenarios/default.yaml, scenarios/open_set.yaml]
variants:
  - {name: detector}
seeds: [5, 6, 7, 8, 9]
