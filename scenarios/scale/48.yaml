# The repertoire at 48 primitives: Table 1's 24 and 24 of the same kind at
# other angles (the arms raised sideways to 135 degrees, to the front to 45
# and 135 degrees, and forward-and-out on the diagonal, each by the right,
# the left or both arms, and lowered back), all babbled as the default
# babbles Table 1's. Lay it over the default scenario:
#   mns-drake run scenarios/scale/48.yaml --out scale48
# (docs/results.md, "The repertoire's scale").
repertoire:
  poses:
    r_sideways135: {r_shoulder_roll: 1.5}
    l_sideways135: {l_shoulder_roll: -1.5}
    both_sideways135: {r_shoulder_roll: 1.5, l_shoulder_roll: -1.5}
    r_forward45: {r_shoulder_pitch: 0.785}
    l_forward45: {l_shoulder_pitch: -0.785}
    both_forward45: {r_shoulder_pitch: 0.785, l_shoulder_pitch: -0.785}
    r_forward135: {r_shoulder_pitch: 2.36}
    l_forward135: {l_shoulder_pitch: -2.36}
    both_forward135: {r_shoulder_pitch: 2.36, l_shoulder_pitch: -2.36}
    r_diagonal: {r_shoulder_pitch: 1.2, r_shoulder_roll: 0.785}
    l_diagonal: {l_shoulder_pitch: -1.2, l_shoulder_roll: -0.785}
    both_diagonal: {r_shoulder_pitch: 1.2, r_shoulder_roll: 0.785,
                    l_shoulder_pitch: -1.2, l_shoulder_roll: -0.785}
  primitives:
    RAR135: {description: Right Arm Raise 135deg, start: rest,
             end: r_sideways135}
    RAL135: {description: Right Arm Lower 135deg, start: r_sideways135,
             end: rest}
    LAR135: {description: Left Arm Raise 135deg, start: rest,
             end: l_sideways135}
    LAL135: {description: Left Arm Lower 135deg, start: l_sideways135,
             end: rest}
    BAR135: {description: Both Arms Raise 135deg, start: rest,
             end: both_sideways135}
    BAL135: {description: Both Arms Lower 135deg, start: both_sideways135,
             end: rest}
    RRAF45: {description: Raise Right Arm Front 45deg, start: rest,
             end: r_forward45}
    LRAF45: {description: Lower Right Arm Front 45deg, start: r_forward45,
             end: rest}
    RLAF45: {description: Raise Left Arm Front 45deg, start: rest,
             end: l_forward45}
    LLAF45: {description: Lower Left Arm Front 45deg, start: l_forward45,
             end: rest}
    RBAF45: {description: Raise Both Arms Front 45deg, start: rest,
             end: both_forward45}
    LBAF45: {description: Lower Both Arms Front 45deg, start: both_forward45,
             end: rest}
    RRAF135: {description: Raise Right Arm Front 135deg, start: rest,
              end: r_forward135}
    LRAF135: {description: Lower Right Arm Front 135deg,
              start: r_forward135, end: rest}
    RLAF135: {description: Raise Left Arm Front 135deg, start: rest,
              end: l_forward135}
    LLAF135: {description: Lower Left Arm Front 135deg, start: l_forward135,
              end: rest}
    RBAF135: {description: Raise Both Arms Front 135deg, start: rest,
              end: both_forward135}
    LBAF135: {description: Lower Both Arms Front 135deg,
              start: both_forward135, end: rest}
    RRAD: {description: Raise Right Arm Diagonal, start: rest,
           end: r_diagonal}
    LRAD: {description: Lower Right Arm Diagonal, start: r_diagonal,
           end: rest}
    RLAD: {description: Raise Left Arm Diagonal, start: rest,
           end: l_diagonal}
    LLAD: {description: Lower Left Arm Diagonal, start: l_diagonal,
           end: rest}
    RBAD: {description: Raise Both Arms Diagonal, start: rest,
           end: both_diagonal}
    LBAD: {description: Lower Both Arms Diagonal, start: both_diagonal,
           end: rest}
babbling:
  actions: [RAR180, RBAF, RAL180, LBAF, LAR180, RLAF90, LAL180, LLAF90,
            BAR180, RRAF, BAL180, LRAF, LAR90, RRAF90, LAL90, LRAF90,
            RAR90, RLAF, RAL90, LLAF, BAR90, RBAF90, BAL90, LBAF90,
            RAR135, RAL135, LAR135, LAL135, BAR135, BAL135,
            RRAF45, LRAF45, RLAF45, LLAF45, RBAF45, LBAF45,
            RRAF135, LRAF135, RLAF135, LLAF135, RBAF135, LBAF135,
            RRAD, LRAD, RLAD, LLAD, RBAD, LBAD]
