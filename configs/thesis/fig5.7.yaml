# Figure 5.7: "Several solutions for an under-compensated system (r = 0.9) projected on the plane x2 = 0
# revealing the attractive equilibrium set for n1 = 0.4, n2 = 0.02, L = 73.5, eta = 1e-9 and the average
# friction parameters of table 2.1". Switch model. Each initial state is simulated (make chapter5).
# Unstated, chosen here: the eight initial states below, t_end = 60 s, tail 20 s, rtol 1e-10, atol 1e-12.
# Run: fricobs sweep configs/thesis/fig5.7.yaml
plant: {J: 0.026}
friction: {model: nonsmooth, treatment: switch, eta: 1.0e-9, Fs: 0.5429, Fc: 0.3939, vs: 0.0753, b: 0.0809, beta: 1}
controller: {n1: 0.4, n2: 0.02}
observer: {L: 73.5}
compensation: {r: 0.9}
simulation: {t_end: 60, x0: [0.5, 0.0, 0.0], rtol: 1.0e-10, atol: 1.0e-12}
sweep:
  initial_conditions:
    list: [[0.5, 0.0, 0.0], [-0.5, 0.0, 0.0], [0.2, 0.5, 0.0], [-0.2, -0.5, 0.0], [0.0, 1.0, 1.0],
           [0.0, -1.0, -1.0], [1.0, 0.0, 0.5], [-1.0, 0.3, -0.5]]
  tail: 20.0
