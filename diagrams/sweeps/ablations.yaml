# The quick scenario, the full model and each ablation, at three seeds.
#   mns-drake sweep diagrams/sweeps/ablations.yaml --out sweeps/ablations
scenarios: [diagrams/quick.yaml]
variants:
  - {name: full}
  - {name: linear_sfa, overlays: [diagrams/ablation_linear_sfa.yaml]}
  - {name: pca, overlays: [diagrams/ablation_pca.yaml]}
  - {name: fixed_hmm, overlays: [diagrams/ablation_fixed_hmm.yaml]}
  - {name: no_stsa, overlays: [diagrams/ablation_no_stsa.yaml]}
  - {name: image_rotation, overlays: [diagrams/ablation_image_rotation.yaml]}
  - {name: view_specific, overlays: [diagrams/ablation_view_specific.yaml]}
seeds: [0, 1, 2]
