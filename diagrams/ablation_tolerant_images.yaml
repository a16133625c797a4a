# Ablation: the view-tolerant features read STSp's frames (grey, 40 x 30)
# instead of the demonstrator's body parts in the label image, and a
# farther camera's view-tolerant classes are tested at 0.9, as chosen for
# them (docs/view_invariance.md, "Body parts").
viewpoint_variety:
  tolerant_input: image
stsa:
  same_direction_tolerant_end_vigilance: 0.9
