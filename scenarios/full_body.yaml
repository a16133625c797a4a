# Full-body primitives beside Table 1's (lay it over a scenario): the
# elbows bent from the arms raised sideways, a leg lifted, the head nodded
# and turned. Each primitive has its way back; babbling walks the pose
# graph (docs/design.md, "The repertoire"). Babbles these and a few of
# Table 1's.
repertoire:
  poses:
    r_elbow_bent: {r_shoulder_roll: 0.785, r_elbow: -0.6}
    l_elbow_bent: {l_shoulder_roll: -0.785, l_elbow: 0.6}
    r_leg_lifted: {r_hip_pitch: -0.8, r_knee: 1.2, r_ankle_pitch: 0.4}
    l_leg_lifted: {l_hip_pitch: 0.8, l_knee: -1.2, l_ankle_pitch: -0.4}
    head_down: {head_tilt: 0.45}
    head_left: {head_pan: 0.3}
  primitives:
    RBE: {description: Right Elbow Bend, start: r_sideways90,
          end: r_elbow_bent}
    RUE: {description: Right Elbow Unbend, start: r_elbow_bent,
          end: r_sideways90}
    LBE: {description: Left Elbow Bend, start: l_sideways90,
          end: l_elbow_bent}
    LUE: {description: Left Elbow Unbend, start: l_elbow_bent,
          end: l_sideways90}
    RLL: {description: Right Leg Lift, start: rest, end: r_leg_lifted}
    RLD: {description: Right Leg Down, start: r_leg_lifted, end: rest}
    LLL: {description: Left Leg Lift, start: rest, end: l_leg_lifted}
    LLD: {description: Left Leg Down, start: l_leg_lifted, end: rest}
    HND: {description: Head Nod Down, start: rest, end: head_down}
    HNU: {description: Head Nod Up, start: head_down, end: rest}
    HTL: {description: Head Turn Left, start: rest, end: head_left}
    HTB: {description: Head Turn Back, start: head_left, end: rest}
babbling:
  actions: [RAR90, LAR90, RBE, LBE, RLL, LLL, HND, HTL]
