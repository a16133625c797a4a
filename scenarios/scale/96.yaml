# The repertoire at 96 primitives: the 48 of scenarios/scale/48.yaml and 48
# more of the same kind: eight more arm poses (sideways to 45 degrees, the
# elbow bent at rest, forward 45 and 90 degrees and sideways 90, backward,
# high on the diagonal, and sideways to 135 with the elbow half bent), each
# by the right, the left or both arms, raised from rest and lowered back;
# all babbled as the default babbles Table 1's. Lay it over the default
# scenario:
#   mns-drake run scenarios/scale/96.yaml --out scale96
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
    r_s45: {r_shoulder_roll: 0.1}
    l_s45: {l_shoulder_roll: -0.1}
    both_s45: {r_shoulder_roll: 0.1, l_shoulder_roll: -0.1}
    r_fe: {r_shoulder_pitch: 1.571, r_elbow: 0.0}
    l_fe: {l_shoulder_pitch: -1.571, l_elbow: 0.0}
    both_fe: {r_shoulder_pitch: 1.571, r_elbow: 0.0,
              l_shoulder_pitch: -1.571, l_elbow: 0.0}
    r_se: {r_shoulder_roll: 0.785, r_elbow: 0.0}
    l_se: {l_shoulder_roll: -0.785, l_elbow: 0.0}
    both_se: {r_shoulder_roll: 0.785, r_elbow: 0.0,
              l_shoulder_roll: -0.785, l_elbow: 0.0}
    r_he: {r_elbow: 0.0}
    l_he: {l_elbow: 0.0}
    both_he: {r_elbow: 0.0, l_elbow: 0.0}
    r_bk: {r_shoulder_pitch: -0.6}
    l_bk: {l_shoulder_pitch: 0.6}
    both_bk: {r_shoulder_pitch: -0.6, l_shoulder_pitch: 0.6}
    r_dh: {r_shoulder_pitch: 2.3, r_shoulder_roll: 0.785}
    l_dh: {l_shoulder_pitch: -2.3, l_shoulder_roll: -0.785}
    both_dh: {r_shoulder_pitch: 2.3, r_shoulder_roll: 0.785,
              l_shoulder_pitch: -2.3, l_shoulder_roll: -0.785}
    r_f45e: {r_shoulder_pitch: 0.785, r_elbow: 0.0}
    l_f45e: {l_shoulder_pitch: -0.785, l_elbow: 0.0}
    both_f45e: {r_shoulder_pitch: 0.785, r_elbow: 0.0,
                l_shoulder_pitch: -0.785, l_elbow: 0.0}
    r_s135e: {r_shoulder_roll: 1.5, r_elbow: -0.8}
    l_s135e: {l_shoulder_roll: -1.5, l_elbow: 0.8}
    both_s135e: {r_shoulder_roll: 1.5, r_elbow: -0.8,
                 l_shoulder_roll: -1.5, l_elbow: 0.8}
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
    RRAS45:
      description: Raise Right Arm Sideways 45deg
      start: rest
      end: r_s45
    LRAS45:
      description: Lower Right Arm Sideways 45deg
      start: r_s45
      end: rest
    RLAS45:
      description: Raise Left Arm Sideways 45deg
      start: rest
      end: l_s45
    LLAS45:
      description: Lower Left Arm Sideways 45deg
      start: l_s45
      end: rest
    RBAS45:
      description: Raise Both Arms Sideways 45deg
      start: rest
      end: both_s45
    LBAS45:
      description: Lower Both Arms Sideways 45deg
      start: both_s45
      end: rest
    RRAFE:
      description: Raise Right Arm Front 90deg Elbow Bent
      start: rest
      end: r_fe
    LRAFE:
      description: Lower Right Arm Front 90deg Elbow Bent
      start: r_fe
      end: rest
    RLAFE:
      description: Raise Left Arm Front 90deg Elbow Bent
      start: rest
      end: l_fe
    LLAFE:
      description: Lower Left Arm Front 90deg Elbow Bent
      start: l_fe
      end: rest
    RBAFE:
      description: Raise Both Arms Front 90deg Elbow Bent
      start: rest
      end: both_fe
    LBAFE:
      description: Lower Both Arms Front 90deg Elbow Bent
      start: both_fe
      end: rest
    RRASE:
      description: Raise Right Arm Sideways 90deg Elbow Bent
      start: rest
      end: r_se
    LRASE:
      description: Lower Right Arm Sideways 90deg Elbow Bent
      start: r_se
      end: rest
    RLASE:
      description: Raise Left Arm Sideways 90deg Elbow Bent
      start: rest
      end: l_se
    LLASE:
      description: Lower Left Arm Sideways 90deg Elbow Bent
      start: l_se
      end: rest
    RBASE:
      description: Raise Both Arms Sideways 90deg Elbow Bent
      start: rest
      end: both_se
    LBASE:
      description: Lower Both Arms Sideways 90deg Elbow Bent
      start: both_se
      end: rest
    RRAHE:
      description: Raise Right Arm Hanging Elbow Bent
      start: rest
      end: r_he
    LRAHE:
      description: Lower Right Arm Hanging Elbow Bent
      start: r_he
      end: rest
    RLAHE:
      description: Raise Left Arm Hanging Elbow Bent
      start: rest
      end: l_he
    LLAHE:
      description: Lower Left Arm Hanging Elbow Bent
      start: l_he
      end: rest
    RBAHE:
      description: Raise Both Arms Hanging Elbow Bent
      start: rest
      end: both_he
    LBAHE:
      description: Lower Both Arms Hanging Elbow Bent
      start: both_he
      end: rest
    RRABK:
      description: Raise Right Arm Backward
      start: rest
      end: r_bk
    LRABK:
      description: Lower Right Arm Backward
      start: r_bk
      end: rest
    RLABK:
      description: Raise Left Arm Backward
      start: rest
      end: l_bk
    LLABK:
      description: Lower Left Arm Backward
      start: l_bk
      end: rest
    RBABK:
      description: Raise Both Arms Backward
      start: rest
      end: both_bk
    LBABK:
      description: Lower Both Arms Backward
      start: both_bk
      end: rest
    RRADH:
      description: Raise Right Arm Diagonal High
      start: rest
      end: r_dh
    LRADH:
      description: Lower Right Arm Diagonal High
      start: r_dh
      end: rest
    RLADH:
      description: Raise Left Arm Diagonal High
      start: rest
      end: l_dh
    LLADH:
      description: Lower Left Arm Diagonal High
      start: l_dh
      end: rest
    RBADH:
      description: Raise Both Arms Diagonal High
      start: rest
      end: both_dh
    LBADH:
      description: Lower Both Arms Diagonal High
      start: both_dh
      end: rest
    RRAF45E:
      description: Raise Right Arm Front 45deg Elbow Bent
      start: rest
      end: r_f45e
    LRAF45E:
      description: Lower Right Arm Front 45deg Elbow Bent
      start: r_f45e
      end: rest
    RLAF45E:
      description: Raise Left Arm Front 45deg Elbow Bent
      start: rest
      end: l_f45e
    LLAF45E:
      description: Lower Left Arm Front 45deg Elbow Bent
      start: l_f45e
      end: rest
    RBAF45E:
      description: Raise Both Arms Front 45deg Elbow Bent
      start: rest
      end: both_f45e
    LBAF45E:
      description: Lower Both Arms Front 45deg Elbow Bent
      start: both_f45e
      end: rest
    RRAS135E:
      description: Raise Right Arm Sideways 135deg Elbow Half Bent
      start: rest
      end: r_s135e
    LRAS135E:
      description: Lower Right Arm Sideways 135deg Elbow Half Bent
      start: r_s135e
      end: rest
    RLAS135E:
      description: Raise Left Arm Sideways 135deg Elbow Half Bent
      start: rest
      end: l_s135e
    LLAS135E:
      description: Lower Left Arm Sideways 135deg Elbow Half Bent
      start: l_s135e
      end: rest
    RBAS135E:
      description: Raise Both Arms Sideways 135deg Elbow Half Bent
      start: rest
      end: both_s135e
    LBAS135E:
      description: Lower Both Arms Sideways 135deg Elbow Half Bent
      start: both_s135e
      end: rest
babbling:
  actions: [RAR180, RBAF, RAL180, LBAF, LAR180, RLAF90, LAL180, LLAF90,
            BAR180, RRAF, BAL180, LRAF, LAR90, RRAF90, LAL90, LRAF90, RAR90,
            RLAF, RAL90, LLAF, BAR90, RBAF90, BAL90, LBAF90, RAR135, RAL135,
            LAR135, LAL135, BAR135, BAL135, RRAF45, LRAF45, RLAF45, LLAF45,
            RBAF45, LBAF45, RRAF135, LRAF135, RLAF135, LLAF135, RBAF135,
            LBAF135, RRAD, LRAD, RLAD, LLAD, RBAD, LBAD, RRAS45, LRAS45,
            RLAS45, LLAS45, RBAS45, LBAS45, RRAFE, LRAFE, RLAFE, LLAFE,
            RBAFE, LBAFE, RRASE, LRASE, RLASE, LLASE, RBASE, LBASE, RRAHE,
            LRAHE, RLAHE, LLAHE, RBAHE, LBAHE, RRABK, LRABK, RLABK, LLABK,
            RBABK, LBABK, RRADH, LRADH, RLADH, LLADH, RBADH, LBADH, RRAF45E,
            LRAF45E, RLAF45E, LLAF45E, RBAF45E, LBAF45E, RRAS135E, LRAS135E,
            RLAS135E, LLAS135E, RBAS135E, LBAS135E]
