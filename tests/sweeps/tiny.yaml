# A tiny scenario for the sweep and tune tests: one raise-lower pair
# babbled once, associated once, recalled once, from the head camera and
# one trained perspective; no noise streams beyond the clean one.
random_seed: 0
babbling:
  actions: [RAR90]
  repetitions: 1
association:
  repetitions: 1
perspectives:
  - {name: v1, azimuth_deg: 90.0}
viewpoint_variety: {azimuth_deg: 0.0, elevation_deg: 0.0}
recall:
  salt_pepper: [0.0]
