# Ablation: no STSa and no AIP pathway. Only the PF pathway links what the
# self view sees with F5: the other perspectives are not recognised.
# Lay it over a scenario: mns-drake run scenarios/ablation_no_stsa.yaml
stsa:
  enabled: false
