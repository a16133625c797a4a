# Behaviours made of Table 1's primitives (lay it over a scenario, or
# recall a saved model with it: mns-drake recall --model DIR/model.npz
# scenarios/behaviours.yaml). The partner shows each behaviour once, named,
# then performs each twice more and six chains that are no behaviour, in
# a random order, each chain's primitives without pauses
# (docs/design.md, "Behaviours").
repertoire:
  behaviours:
    clap: {description: Both arms forward and down,
           primitives: [RBAF90, LBAF90]}
    wave_right: {description: The right arm raised sideways twice,
                 primitives: [RAR180, RAL180, RAR180, RAL180]}
    wave_left: {description: The left arm raised sideways twice,
                primitives: [LAR180, LAL180, LAR180, LAL180]}
    march: {description: Each arm forward in turn,
            primitives: [RRAF90, LRAF90, RLAF90, LLAF90]}
    star: {description: "Both arms sideways, then up",
           primitives: [BAR90, BAL90, BAR180, BAL180]}
    stretch: {description: "Each arm up in front, then both",
              primitives: [RRAF, LRAF, RLAF, LLAF, RBAF, LBAF]}
recall:
  salt_pepper: [0.0]    # the noise curve is the primitives' (default.yaml)
  behaviours:
    names: [clap, wave_right, wave_left, march, star, stretch]
    watched: 1
    repetitions: 2
    unknown_chains: 6
    pause_range_s: [1.0, 1.5]
    chain_gap_s: 0.75
