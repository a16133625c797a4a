# Ablation: F5's motor classes are fixed-size HMMs (10 left-to-right
# Gaussian states, re-trained by batch Baum-Welch on every segment of the
# class until it converges) instead of TGAR-HMMs grown by vigilance.
f5:
  model: !FixedHmm {n_states: 10}
