# Figures 4.7 and 6.1 show two coexisting limit cycles; this sweep counts the distinct attractors at
# figure 4.7's setting (non-smooth switch model, eta = 1e-9, L = 35, r = 1, average friction) from random
# initial states. make chapter4 also runs it with friction.treatment: event (exact stick/slip, no band) and
# with the smooth model (eps = 1e6, figure 3.6's counterpart, which figure 4.10 compares).
# Unstated, chosen here: 24 random initial states in [-0.3, 0.3]^3 (seed 1), t_end = 150 s, tail 90 s.
# Run: fricobs sweep configs/thesis/fig4.7-attractors.yaml -o results/fig4.7-attractors.h5
#      fricobs plot results/fig4.7-attractors.h5 --kind coexistence
plant: {J: 0.026}
friction: {model: nonsmooth, treatment: switch, eta: 1.0e-9, Fs: 0.5429, Fc: 0.3939, vs: 0.0753, b: 0.0809, beta: 1}
controller: {n1: 0.4, n2: 0.02}
observer: {L: 35}
compensation: {r: 1.0}
simulation: {t_end: 150, x0: [0.001, 0.001, 0.002], rtol: 1.0e-10, atol: 1.0e-12}
sweep:
  axes:
    observer.L: [35]                 # one value: the coexistence figure needs a swept parameter
  initial_conditions:
    random: {n: 24, low: [-0.3, -0.3, -0.3], high: [0.3, 0.3, 0.3], seed: 1}
  tail: 90.0
