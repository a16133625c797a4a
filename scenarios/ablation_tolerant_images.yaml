# Ablation: the view-tolerant features read STSp's frames (grey, 40 x 30)
# instead of the demonstrator's body parts (docs/view_invariance.md,
# "Body parts"). Its channels learn no part detector, so every camera is
# routed as declared.
viewpoint_variety:
  tolerant_input: image
recall:
  routing: declared
