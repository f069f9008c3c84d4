# Figure 6.1: "Two coexisting limit cycles found for (5.7) with n1 = 0.4, n2 = 0.02, L = 10, eta = 1e-9 and
# r = 1 (exact compensation)" with the asymmetric friction parameters of Table 2.1 (L_c = 94.4); top: x1, xh,
# e against t, bottom: projection on x2 = 0. Switch model. Each initial state is simulated (make chapter6).
# Unstated, chosen here: the initial states (figure 4.7's pair), observer b = mean 0.0809 (fricobs default),
# t_end = 150 s, tail 90 s, rtol 1e-10, atol 1e-12. Run: fricobs sweep configs/thesis/fig6.1.yaml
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
  initial_conditions:
    list: [[0.001, 0.001, 0.002], [-0.001, -0.001, -0.002]]
  tail: 90.0
