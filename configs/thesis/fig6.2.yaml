# Figure 6.2: "Limit cycle found for (5.7) with n1 = 0.4, n2 = 0.02, L = 10, eta = 1e-9 and r = 1.01
# (non-exact compensation)", asymmetric friction of Table 2.1, compared with the two cycles of figure 6.1.
# Unstated, chosen here: x0 = [0.001, 0.001, 0.002], t_end = 150 s, tail 90 s, rtol 1e-10, atol 1e-12.
# Run: fricobs simulate configs/thesis/fig6.2.yaml
plant: {J: 0.026}
friction:
  model: nonsmooth
  treatment: switch
  eta: 1.0e-9
  positive: {Fs: 0.5735, Fc: 0.3990, vs: 0.0688, b: 0.0828, beta: 1}
  negative: {Fs: 0.5123, Fc: 0.3887, vs: 0.0817, b: 0.0790, beta: 1}
controller: {n1: 0.4, n2: 0.02}
observer: {L: 10}
compensation: {r: 1.01}
simulation: {t_end: 150, x0: [0.001, 0.001, 0.002], rtol: 1.0e-10, atol: 1.0e-12}
