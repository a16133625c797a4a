# Ablation (the oracle): the view-tolerant features read the demonstrator's
# body parts from Drake's label image in every phase, an ideal part
# detector, instead of from the depth image through the part detector each
# channel learned from its own body while babbling (docs/view_invariance.md,
# "Body parts from depth").
viewpoint_variety:
  body_parts_from: label_image
