# The default scenario at seeds 0-4: the README's Table 1 and Table 2 as
# means with 95 % intervals.
#   mns-drake sweep diagrams/sweeps/seeds.yaml --out sweeps/seeds
scenarios: [diagrams/default.yaml]
variants:
  - {name: default}
seeds: [0, 1, 2, 3, 4]
