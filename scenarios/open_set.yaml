# Open set: the observer babbles (and associates) five of the twelve
# raise-lower pairs (LRAF90 is RRAF90's lower), and the partner performs
# all 24 primitives. The
# primitives never babbled must fail explicitly on every view
# (report.json: recall.open_set, per view unknown_rejected_pct), while the
# babbled ones are recalled as before. Lay it over a scenario:
#   mns-drake run scenarios/open_set.yaml --out open_set
babbling:
  actions: [RAR180, LAR180, BAR180, RRAF90, LRAF90, BAR90]
recall:
  schedule:
    actions: [RAR180, RBAF, RAL180, LBAF, LAR180, RLAF90, LAL180, LLAF90,
              BAR180, RRAF, BAL180, LRAF, LAR90, RRAF90, LAL90, LRAF90,
              RAR90, RLAF, RAL90, LLAF, BAR90, RBAF90, BAL90, LBAF90]
