# The default scenario at seeds 0-4: the README's Table 1 and Table 2 as
# means with 95 % intervals.
#   mns-drake sweep scenarios/sweeps/seeds.yaml --out sweeps/seeds
scenarios: [scenarios/default.yaml]
variants:
  - {name: default}
seeds: [0, 1, 2, 3, 4]
