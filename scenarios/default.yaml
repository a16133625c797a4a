# The full model (the built-in default scenario, spelled out): the head
# camera v0 plus six trained perspective cameras around the demonstrator
# and five never trained (recall only: two between trained cameras, one
# higher, one farther, one rolled), every Table 1 action babbled three
# times, associated twice and recalled once.
random_seed: 0
plant:                  # Drake's MultibodyPlantConfig (the rest: its defaults)
  time_step: 0.002
  discrete_contact_approximation: sap
robot:
  motion: pd            # pd | kinematic
  kp: 40.0
  kd: 0.5
  head_tilt_rad: 0.66
  mirror_distance_m: 0.4
  urdf: ""              # "" = models/darwin_op.urdf
camera:
  width: 320
  height: 240
  focal: !FovDegrees {y: 46.0}
  fps: 30.0
  renderer_class: RenderEngineGl   # | RenderEngineVtk
  background: {rgba: [0.55, 0.60, 0.65, 1.0]}
  clipping_near: 0.01
  z_near: 0.05
  z_far: 5.0
perspectives:
  - {name: v1, azimuth_deg: 45.0}
  - {name: v2, azimuth_deg: 90.0, elevation_deg: 60.0}
  - {name: v3, azimuth_deg: 135.0}
  - {name: v4, azimuth_deg: 180.0}
  - {name: v5, azimuth_deg: 270.0, elevation_deg: 60.0}
  - {name: v6, azimuth_deg: 315.0}
  - {name: v7, azimuth_deg: 67.5, trained: false}
  - {name: v8, azimuth_deg: 292.5, trained: false}
  - {name: v9, azimuth_deg: 45.0, elevation_deg: 25.0, trained: false}
  - {name: v10, azimuth_deg: 180.0, distance_m: 1.0, trained: false}
  - {name: v11, azimuth_deg: 315.0, roll_deg: 10.0, trained: false}
  # The paper's kind: - !ImageRotation {name: r1, roll_deg: 45.0}
viewpoint_variety:      # moving cameras while babbling (0 = none)
  phases: [babbling]    # babbling | association
  azimuth_deg: 20.0
  elevation_deg: 12.0
  roll_deg: 0.0
  distance_scale: [1.0, 1.0]
  detector_azimuth_deg: 0.0   # the part detector's frames: wider (0 = as above)
  detector_elevation_deg: 0.0
  detector_pixel_stride: 2  # ... which reads every n-th pixel each way
  detector_frame_stride: 15 # ... and learns from every n-th frame
  max_dictionary: 500   # STSp's, for a view with a moving camera
  block_frames: 300     # ... whose view-tolerant features learn in these blocks
  n_components: 0       # ... and how many (0 = stsp.n_components)
  tolerant_input: body_parts  # ... read from: body_parts | image
  body_parts_from: detector   # ... found by: detector (learned, depth) | label_image
  body_parts_gamma: 1.0 # ... their Inc-KSFA kernel's gamma on body parts
repertoire:             # Table 1's 24 (repertoires/table1.yaml), and what a file adds
  poses: {}             # name -> {ROBOTIS joint: angle}; the rest at rest
  primitives: {}        # label -> {description, start, end, duration_range_s}
  behaviours: {}        # name -> {description, primitives: [labels, rest to rest]}
babbling:
  actions: [RAR180, RBAF, RAL180, LBAF, LAR180, RLAF90, LAL180, LLAF90,
            BAR180, RRAF, BAL180, LRAF, LAR90, RRAF90, LAL90, LRAF90,
            RAR90, RLAF, RAL90, LLAF, BAR90, RBAF90, BAL90, LBAF90]
  repetitions: 3
  duration_range_s: [1.0, 2.0]
  pause_range_s: [0.3, 1.0]
  fluid_probability: 0.25
stsp:
  features: !IncKsfa    # | !LinearSfa {max_rank: 60} | !Pca {max_rank: 60}
    gamma: 0.2
    max_dictionary: 150
    ald_threshold: 0.01
  image_width: 40
  image_height: 30
  median_filter: 0
  self_view_median_filter: 3
  framing: body         # body | none
  framing_zoom: 1.0
  n_components: 16
  segmentation_components: 0   # segments on the slowest so many (0 = all)
  whiten_tol: 0.001
  warm_up_frames: 150
  block_frames: 40
  tau: 0.002
  tau_end: 0.006
  look_ahead: 2
  valley_ratio: 0.05
  valley_rise: 8.0
  valley_frames: 3
  min_frames: 6
  noise_floor_factor: 3.0
  noise_floor_frames: 90
  change_half_width: 0
f5:
  model: !TgarHmm       # | !FixedHmm {n_states: 10, n_iter: 15, tol: 0.01} | !Plugin
    pi0: 0.1
    a0: 0.1
  vigilance: 0.85
  initial_covariance: 0.3
  covariance_floor: 0.01
  class_match: 0.3
  sweep_vigilance: [0.5, 0.6, 0.7, 0.8, 0.85, 0.9, 0.95]
association:            # babbling again, STSp and F5 frozen
  actions: []           # [] = the babbling's
  repetitions: 2
  duration_range_s: [1.0, 2.0]
  pause_range_s: [0.6, 1.0]
  fluid_probability: 0.0
pf:
  memory: !TgarAm {}    # | !Plugin {name: ..., settings: "..."}
  vigilance: 0.85
  initial_covariance: 30.0
  covariance_floor: 0.01
  recall_match: 0.01
  vigilance_features: 0   # features each vigilance is for (0 = as given)
  path_vigilance: 0.8   # recall: the whole path's test too (0 = ends only)
stsa:
  memory: !TgarAm {}
  vigilance: 0.85
  initial_covariance: 30.0
  covariance_floor: 0.01
  recall_match: 0.01
  vigilance_features: 0   # features each vigilance is for (0 = as given)
  enabled: true
  own_view_end_vigilance: 0.95       # a trained camera's own STSp
  own_view_loose_end_vigilance: 0.85   # ... a second try: one end loose
  own_view_loose_path_vigilance: 0.9   # ... and its path close
  known_view_path_vigilance: 0.72    # ... and one framing registers (0 = off)
  new_direction_end_vigilance: [0.85, 0.75]   # a view read through another's
  new_direction_path_vigilance: 0.65          # ... and its path (0 = off)
  new_direction_loose_ends: 1        # ends that may pass a looser test alone
  own_view_tolerant_end_vigilance: 0.8  # own answers checked by body parts
recall:
  schedule:
    actions: []
    repetitions: 1
    duration_range_s: [1.0, 2.0]
    pause_range_s: [0.6, 1.0]
    fluid_probability: 0.0
  salt_pepper: [0.0, 0.1, 0.2, 0.3, 0.4]
  denoise_median: 3
  denoise_change_half_width: 4
  partner:              # how the partner looks (default: as the twin)
    colours: {}         # link or glob -> rgba: {"*_upper_arm": [0.15, 0.15, 0.18, 1]}
    scale: 1.0          # uniform, about its torso
    urdf: ""            # "" = robot.urdf
  routing: pixels       # a camera's STSp: pixels (its part detectors) | declared (pose)
  behaviours:           # behaviours performed instead of primitives (scenarios/behaviours.yaml)
    names: []           # the repertoire's behaviours ([] = primitives, as schedule says)
    watched: 1          # each shown this often first, named, to be learned
    repetitions: 2      # ... then performed this often, in a random order
    unknown_chains: 6   # chains of primitives that are no behaviour, mixed in
    pause_range_s: [1.0, 1.5]   # between chains; within one, none
    chain_gap_s: 0.75   # the observer's: a pause this long ends a chain
ground_truth:
  speed_threshold_rad_s: 0.1
  min_frames: 3
area_blocks: {}         # area -> a registered block: {aip: {name: ..., settings: ...}}
log_signals: ["stsp_*.*", "f5.*", "pf.*", "stsa.*", "aip.*", "behaviours.*"]   # SYSTEM.PORT
visualization:          # Drake's VisualizationConfig (Meshcat's replay)
  publish_period: 0.03333333333333333
  publish_proximity: false
  publish_contacts: false
  publish_inertia: false
