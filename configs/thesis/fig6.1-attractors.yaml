# Figure 6.1's "two coexisting limit cycles": distinct attractors from random initial states at its setting
# (asymmetric friction of Table 2.1, switch model eta = 1e-9, L = 10, r = 1). make chapter6 also runs it with
# friction.treatment: event and with one viscous coefficient b = 0.0809 on both sides (then e = 0 is
# invariant, as the thesis's "own side of the invariant plane e = 0" presumes).
# Unstated, chosen here: 24 random initial states in [-0.3, 0.3]^3 (seed 1), t_end = 150 s, tail 90 s.
# Run: fricobs sweep configs/thesis/fig6.1-attractors.yaml && fricobs plot OUT.h5 --kind coexistence
plant: {J: 0.026}
friction:
  model: nonsmooth
  treatment: switch
  eta: 1.0e-9
  positive: {Fs: 0.5735, Fc: 0.3990, vs: 0.0688, b: 0.0828, beta: 1}
  negative: {Fs: 0.5123, Fc: 0.3887, vs: 0.0817, b: 0.0790, beta: 1}
controller: {n1: 0.4, n2: 0.02}
observer: {L: 10}
compensation: {r: 1.0}
simulation: {t_end: 150, x0: [0.001, 0.001, 0.002], rtol: 1.0e-10, atol: 1.0e-12}
sweep:
  axes:
    observer.L: [10]                 # one value: the coexistence figure needs a swept parameter
  initial_conditions:
    random: {n: 24, low: [-0.3, -0.3, -0.3], high: [0.3, 0.3, 0.3], seed: 1}
  tail: 90.0
