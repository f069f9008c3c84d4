# Figure 5.10: "Branch of solutions for non-smooth friction model with n1 = 0.4, n2 = 0.02, L = 73.5 and the
# asymmetrical friction parameters of table 2.1 ...": brute-force bifurcation diagram as for figure 5.9.
# Note L = 73.5 < L_c = 94.4 for these parameters. Observer b: the mean 0.0809 (unstated; fricobs default).
# Unstated, chosen here: as fig5.9.yaml (r in [0.8, 1.1], 31 values, 10 random states, t_end 200 s, tail 50 s).
# Run: fricobs sweep configs/thesis/fig5.10.yaml -o results/fig5.10.h5 && fricobs plot results/fig5.10.h5
plant: {J: 0.026}
friction:
  model: nonsmooth
  treatment: switch
  eta: 1.0e-9
  positive: {Fs: 0.5735, Fc: 0.3990, vs: 0.0688, b: 0.0828, beta: 1}
  negative: {Fs: 0.5123, Fc: 0.3887, vs: 0.0817, b: 0.0790, beta: 1}
controller: {n1: 0.4, n2: 0.02}
observer: {L: 73.5}
compensation: {r: 1.0}
simulation: {t_end: 200, x0: [1.0, 0.0, 0.0], rtol: 1.0e-10, atol: 1.0e-12}
sweep:
  axes:
    compensation.r: {start: 0.8, stop: 1.1, num: 31}
  initial_conditions:
    random: {n: 10, low: [-0.5, -0.5, -0.5], high: [0.5, 0.5, 0.5], seed: 1}
  tail: 50.0
