# A quick scenario for tests: three raise-lower pairs, twice each, the head
# camera, two trained perspectives and one between them never trained.
random_seed: 1
babbling:
  actions: [RAR90, RRAF90, BAR180]
  repetitions: 2
perspectives:
  - {name: v1, azimuth_deg: 90.0}
  - {name: v2, azimuth_deg: 180.0}
  - {name: v3, azimuth_deg: 135.0, trained: false}
