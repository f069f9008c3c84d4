# Figure 5.8: "Numerical solution for (5.7) with x_b(0) = 2 eta [0, 1, 1] for three values r > 1, L = 73.5,
# n1 = 0.4, n2 = 0.02, eta = 1e-9 and the average friction parameters of table 2.1, projected on the plane
# x2 = 0". Switch model. Each r is simulated (make chapter5).
# Unstated, chosen here: the three r values 1.01, 1.05, 1.1; t_end = 100 s, tail 30 s.
# Run: fricobs sweep configs/thesis/fig5.8.yaml
plant: {J: 0.026}
friction: {model: nonsmooth, treatment: switch, eta: 1.0e-9, Fs: 0.5429, Fc: 0.3939, vs: 0.0753, b: 0.0809, beta: 1}
controller: {n1: 0.4, n2: 0.02}
observer: {L: 73.5}
compensation: {r: 1.01}
simulation: {t_end: 100, x0: [0.0, 2.0e-9, 2.0e-9], rtol: 1.0e-10, atol: 1.0e-12}
sweep:
  axes:
    compensation.r: [1.01, 1.05, 1.1]
  tail: 30.0
