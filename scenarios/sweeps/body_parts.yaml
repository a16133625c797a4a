# View-tolerant features on the demonstrator's body parts
# (viewpoint_variety.tolerant_input: body_parts, the default since this
# sweep; it ran with a farther camera's view-tolerant test at 0.9, a
# test since retired with routing from pixels) over the default
# scenario and the open set, seeds 0-4 (docs/view_invariance.md, "Body
# parts"):
#   mns-drake sweep scenarios/sweeps/body_parts.yaml --out sweeps/body_parts
# 10 runs, about 45 minutes on two cores.
scenarios: [scenarios/default.yaml]
variants:
  - {name: body_parts, set: &lever "{viewpoint_variety: {tolerant_input: body_parts}}"}
  - {name: open_set_body_parts, overlays: [scenarios/open_set.yaml], set: *lever}
seeds: [0, 1, 2, 3, 4]
