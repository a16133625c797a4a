# Ablation: F5's motor classes are fixed-size HMMs (10 left-to-right
# Gaussian states, re-trained by batch Baum-Welch on every segment of the
# class) instead of TGAR-HMMs grown by vigilance.
f5:
  model: fixed_hmm
  fixed_states: 10
