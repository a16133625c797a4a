# Ablation: STSp's slow features by incremental linear SFA instead of
# Inc-KSFA (same whitening and derivative-covariance updates, no kernel).
stsp:
  features: !LinearSfa {}
