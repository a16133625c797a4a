# Views never trained, on a small scenario: four raise-lower pairs babbled
# twice, two trained perspectives (v1 at azimuth 45, v2 at 180), and views
# 15 and 25 degrees from v1, farther, rolled and outside every sector. The partner
# also performs two pairs never babbled (the open set). Both levers are on
# (the defaults); lay tests/scenarios/no_variety.yaml over it for framing
# alone, scenarios/ablation_view_specific.yaml for neither. Its body parts
# come from the label image (the oracle), so that the levers are measured
# apart from the part detector, whose cost on views never trained
# docs/results.md measures on the default scenario.
viewpoint_variety:
  body_parts_from: label_image
random_seed: 1
babbling:
  actions: [RAR90, RRAF90, BAR180, LAR180]
  repetitions: 2
perspectives:
  - {name: v1, azimuth_deg: 45.0}
  - {name: v2, azimuth_deg: 180.0}
  - {name: between, azimuth_deg: 60.0, trained: false}
  - {name: farther, azimuth_deg: 45.0, distance_m: 1.0, trained: false}
  - {name: rolled, azimuth_deg: 45.0, roll_deg: 10.0, trained: false}
  - {name: outside, azimuth_deg: 100.0, trained: false}
  - {name: wider, azimuth_deg: 70.0, trained: false}
recall:
  schedule:
    actions: [RAR90, RRAF90, BAR180, LAR180, LAR90, BAR90]
  salt_pepper: [0.0]
