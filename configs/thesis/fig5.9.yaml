# Figure 5.9: "Branch of solutions for non-smooth friction model with n1 = 0.4, n2 = 0.02, L = 73.5 and the
# average friction parameters of table 2.1 ((I) (stable) equilibrium set (II) and (unstable) equilibrium point
# (III) ...)". The thesis continues the branches (TOL = 1e-13); fricobs draws the brute-force diagram: the
# steady state from random initial states per r (fricobs plot --kind bifurcation). Switch model, eta = 1e-9.
# Unstated, chosen here: r in [0.8, 1.1] (31 values), 10 random initial states in [-0.5, 0.5]^3 (seed 1),
# t_end = 200 s, tail 50 s, rtol 1e-10, atol 1e-12.
# Run: fricobs sweep configs/thesis/fig5.9.yaml -o results/fig5.9.h5 && fricobs plot results/fig5.9.h5
plant: {J: 0.026}
friction: {model: nonsmooth, treatment: switch, eta: 1.0e-9, Fs: 0.5429, Fc: 0.3939, vs: 0.0753, b: 0.0809, beta: 1}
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
