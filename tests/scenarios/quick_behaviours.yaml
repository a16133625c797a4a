# Behaviours of the quick scenario's primitives, for a recall on its
# model (tests/test_run.py): two behaviours, each shown once and then
# performed once, and one chain that is no behaviour.
repertoire:
  behaviours:
    salute: {primitives: [RRAF90, LRAF90, RAR90, RAL90]}
    flap: {primitives: [BAR180, BAL180]}
recall:
  salt_pepper: [0.0]
  behaviours:
    names: [salute, flap]
    watched: 1
    repetitions: 1
    unknown_chains: 1
