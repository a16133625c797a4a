# The 24 arm primitives of the paper's Table 1 (Dawood & Loo 2016): five
# arm poses, elbows straight, each raised from rest by the right, the left
# or both arms, and lowered back. A pose names the joints it changes
# (ROBOTIS names, radians); every other joint stays at rest (arms hanging,
# docs/robot.md). The primitives are listed in Table 1's order.
poses:
  r_side180: {r_shoulder_roll: 2.20}
  l_side180: {l_shoulder_roll: -2.20}
  both_side180: {r_shoulder_roll: 2.20, l_shoulder_roll: -2.20}
  r_sideways90: {r_shoulder_roll: 0.785}
  l_sideways90: {l_shoulder_roll: -0.785}
  both_sideways90: {r_shoulder_roll: 0.785, l_shoulder_roll: -0.785}
  r_front180: {r_shoulder_pitch: 3.05}
  l_front180: {l_shoulder_pitch: -3.05}
  both_front180: {r_shoulder_pitch: 3.05, l_shoulder_pitch: -3.05}
  r_forward90: {r_shoulder_pitch: 1.5707963267948966}
  l_forward90: {l_shoulder_pitch: -1.5707963267948966}
  both_forward90: {r_shoulder_pitch: 1.5707963267948966,
                   l_shoulder_pitch: -1.5707963267948966}
primitives:
  RAR180: {description: Right Arm Raise 180deg, start: rest, end: r_side180}
  RBAF: {description: Raise Both Arm Front, start: rest, end: both_front180}
  RAL180: {description: Right Arm Lower 180deg, start: r_side180, end: rest}
  LBAF: {description: Lower Both Arms Front, start: both_front180, end: rest}
  LAR180: {description: Left Arm Raise 180deg, start: rest, end: l_side180}
  RLAF90: {description: Raise Left Arm Front 90deg, start: rest,
           end: l_forward90}
  LAL180: {description: Left Arm Lower 180deg, start: l_side180, end: rest}
  LLAF90: {description: Lower Left Arm Front 90deg, start: l_forward90,
           end: rest}
  BAR180: {description: Both Arms Raise 180deg, start: rest,
           end: both_side180}
  RRAF: {description: Raise Right Arm Front, start: rest, end: r_front180}
  BAL180: {description: Both Arms Lower 180deg, start: both_side180,
           end: rest}
  LRAF: {description: Lower Right Arm Front, start: r_front180, end: rest}
  LAR90: {description: Left Arm Raise 90deg, start: rest, end: l_sideways90}
  RRAF90: {description: Raise Right Arm Front 90deg, start: rest,
           end: r_forward90}
  LAL90: {description: Left Arm Lower 90deg, start: l_sideways90, end: rest}
  LRAF90: {description: Lower Right Arm Front 90deg, start: r_forward90,
           end: rest}
  RAR90: {description: Right Arm Raise 90deg, start: rest, end: r_sideways90}
  RLAF: {description: Raise Left Arm Front, start: rest, end: l_front180}
  RAL90: {description: Right Arm Lower 90deg, start: r_sideways90, end: rest}
  LLAF: {description: Lower Left Arm Front, start: l_front180, end: rest}
  BAR90: {description: Both Arms Raise 90deg, start: rest,
          end: both_sideways90}
  RBAF90: {description: Raise Both Arms Front 90deg, start: rest,
           end: both_forward90}
  BAL90: {description: Both Arms Lower 90deg, start: both_sideways90,
          end: rest}
  LBAF90: {description: Lower Both Arms Front 90deg, start: both_forward90,
           end: rest}
