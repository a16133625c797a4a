# Ablation: the paper's own perspectives, the head camera's image rotated
# in its plane, instead of 3-D cameras around the demonstrator; two
# rotations in between are never trained.
perspectives:
  - !ImageRotation {name: v1, roll_deg: 45.0}
  - !ImageRotation {name: v2, roll_deg: 90.0}
  - !ImageRotation {name: v3, roll_deg: 135.0}
  - !ImageRotation {name: v4, roll_deg: 180.0}
  - !ImageRotation {name: v5, roll_deg: 270.0}
  - !ImageRotation {name: v6, roll_deg: 315.0}
  - !ImageRotation {name: v7, roll_deg: 67.5, trained: false}
  - !ImageRotation {name: v8, roll_deg: 292.5, trained: false}
