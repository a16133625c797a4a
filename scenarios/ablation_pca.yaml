# Ablation: STSp's features are incremental PCA (the most variant, not the
# slowest, directions), segmented by the same rule.
stsp:
  features: !Pca {}
