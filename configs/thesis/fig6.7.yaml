# Figure 6.7: "Multiple measurements for n1 = 0.4, n2 = 0.02, L = 95 and r = 0 (no compensation) depicted on
# the plane x2 = 0". Asymmetric friction of Table 2.1, switch model.
# Virtual counterpart: the sampled-data loop (docs/model.md, 'The sampled-data loop') with the setup's encoder resolution
# 3.835e-5 rad (chapter 6), in the `sampling:` section below.
# Unstated, chosen here: sample rate 1 kHz (the thesis gives none; dSPACE board), zoh observer, no noise.
# Initial states: as for figure 6.6; t_end = 60 s, tail 20 s.
# Run: fricobs sweep configs/thesis/fig6.7.yaml
plant: {J: 0.026}
friction:
  model: nonsmooth
  treatment: switch
  eta: 1.0e-9
  positive: {Fs: 0.5735, Fc: 0.3990, vs: 0.0688, b: 0.0828, beta: 1}
  negative: {Fs: 0.5123, Fc: 0.3887, vs: 0.0817, b: 0.0790, beta: 1}
controller: {n1: 0.4, n2: 0.02}
observer: {L: 95}
compensation: {r: 0.0}
simulation: {t_end: 60, x0: [0.5, 0.0, 0.0], rtol: 1.0e-10, atol: 1.0e-12}
sampling: {rate: 1000, observer: zoh, quantization: 3.835e-5}
sweep:
  initial_conditions:
    list: [[0.5, 0.0, 0.0], [-0.5, 0.0, 0.0], [0.2, 0.5, 0.0], [-0.2, -0.5, 0.0], [0.0, 1.0, 1.0],
           [0.0, -1.0, -1.0], [1.0, 0.0, 0.5], [-1.0, 0.3, -0.5]]
  tail: 20.0
