# The quick scenario, the full model and each ablation, at three seeds.
#   mns-drake sweep scenarios/sweeps/ablations.yaml --out sweeps/ablations
scenarios: [scenarios/quick.yaml]
variants:
  - {name: full}
  - {name: linear_sfa, overlays: [scenarios/ablation_linear_sfa.yaml]}
  - {name: pca, overlays: [scenarios/ablation_pca.yaml]}
  - {name: fixed_hmm, overlays: [scenarios/ablation_fixed_hmm.yaml]}
  - {name: no_stsa, overlays: [scenarios/ablation_no_stsa.yaml]}
  - {name: image_rotation, overlays: [scenarios/ablation_image_rotation.yaml]}
  - {name: view_specific, overlays: [scenarios/ablation_view_specific.yaml]}
seeds: [0, 1, 2]
