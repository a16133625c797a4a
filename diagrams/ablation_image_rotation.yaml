# Ablation: the paper's own perspectives, the head camera's image rotated
# in its plane, instead of 3-D cameras around the demonstrator; two
# rotations in between are never trained.
perspectives:
  - {name: v1, kind: image_rotation, roll_deg: 45.0}
  - {name: v2, kind: image_rotation, roll_deg: 90.0}
  - {name: v3, kind: image_rotation, roll_deg: 135.0}
  - {name: v4, kind: image_rotation, roll_deg: 180.0}
  - {name: v5, kind: image_rotation, roll_deg: 270.0}
  - {name: v6, kind: image_rotation, roll_deg: 315.0}
  - {name: v7, kind: image_rotation, roll_deg: 67.5, trained: false}
  - {name: v8, kind: image_rotation, roll_deg: 292.5, trained: false}
