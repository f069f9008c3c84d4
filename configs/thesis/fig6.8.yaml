# Figure 6.8: "Experimentally found bifurcation diagrams for the scaling parameter r and n1 = 0.4, n2 = 0.02,
# L = 95 ('*' equilibrium point, 'o' maximum absolute value of the limit cycle)". Asymmetric friction.
# Virtual counterpart: the sampled-data loop (docs/model.md, 'The sampled-data loop') with the setup's encoder resolution
# 3.835e-5 rad (chapter 6), in the `sampling:` section below.
# Unstated, chosen here: sample rate 1 kHz (the thesis gives none; dSPACE board), zoh observer, no noise.
# r in [0.8, 1.1] (16 values), 8 random initial states (seed 1), t_end = 150 s, tail 50 s.
# Run: fricobs sweep configs/thesis/fig6.8.yaml && fricobs plot OUT.h5 --kind bifurcation
plant: {J: 0.026}
friction:
  model: nonsmooth
  treatment: switch
  eta: 1.0e-9
  positive: {Fs: 0.5735, Fc: 0.3990, vs: 0.0688, b: 0.0828, beta: 1}
  negative: {Fs: 0.5123, Fc: 0.3887, vs: 0.0817, b: 0.0790, beta: 1}
controller: {n1: 0.4, n2: 0.02}
observer: {L: 95}
compensation: {r: 1.0}
simulation: {t_end: 150, x0: [0.5, 0.0, 0.0], rtol: 1.0e-10, atol: 1.0e-12}
sampling: {rate: 1000, observer: zoh, quantization: 3.835e-5}
sweep:
  axes:
    compensation.r: {start: 0.8, stop: 1.1, num: 16}
  initial_conditions:
    random: {n: 8, low: [-0.5, -0.5, -0.5], high: [0.5, 0.5, 0.5], seed: 1}
  tail: 50.0
