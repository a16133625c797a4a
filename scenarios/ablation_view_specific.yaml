# Ablation: STSp as it was before view invariance: each perspective's
# features learned from its camera alone (no viewpoint variety while
# babbling) and its frames read as the camera frames them (no body-centred
# framing). Views never trained then fail.
stsp:
  framing: none
viewpoint_variety:
  azimuth_deg: 0.0
  elevation_deg: 0.0
