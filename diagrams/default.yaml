# The full model (the built-in default scenario, spelled out): the head
# camera v0 plus six perspective cameras around the demonstrator, every
# Table 1 action babbled three times.
random_seed: 0
robot:
  motion: pd            # pd | kinematic
  kp: 40.0
  kd: 0.5
  head_tilt_rad: 0.66
  mirror_distance_m: 0.4
camera:
  width: 160
  height: 120
  focal: !FovDegrees {y: 46.0}
  fps: 30.0
  background: {rgba: [0.55, 0.60, 0.65, 1.0]}
perspectives:
  - {name: v1, azimuth_deg: 45.0}
  - {name: v2, azimuth_deg: 90.0}
  - {name: v3, azimuth_deg: 135.0}
  - {name: v4, azimuth_deg: 180.0}
  - {name: v5, azimuth_deg: 270.0}
  - {name: v6, azimuth_deg: 315.0}
babbling:
  actions: [RAR180, RBAF, RAL180, LBAF, LAR180, RLAF90, LAL180, LLAF90,
            BAR180, RRAF, BAL180, LRAF, LAR90, RRAF90, LAL90, LRAF90,
            RAR90, RLAF, RAL90, LLAF, BAR90, RBAF90, BAL90, LBAF90]
  repetitions: 3
  duration_range_s: [1.0, 2.0]
  pause_range_s: [0.3, 1.0]
  fluid_probability: 0.25
ground_truth:
  speed_threshold_rad_s: 0.05
  min_frames: 3
