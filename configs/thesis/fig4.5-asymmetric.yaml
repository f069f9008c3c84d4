# Figure 4.5 (bottom): the regions where dV/dt > 0 for the asymmetrical non-smooth friction model of
# Table 2.1: "the critical value also holds for asymmetrical friction models by taking L_c = max(L_c+, L_c-)"
# with L_c+ = 94.4, L_c- = 55.07. Observer viscous coefficient: the mean b = 0.0809 (unstated; fricobs's
# default). Unstated, chosen here: the L values (20, 55, 55.2, 75, 94.3, 94.5, 95, 96, 100), grid +-0.3 rad/s, 301
# points. Run: fricobs lyapunov-regions configs/thesis/fig4.5-asymmetric.yaml --L 20,55,55.2,75,94.3,94.5,95,96,100
plant: {J: 0.026}
friction:
  model: nonsmooth
  treatment: switch
  eta: 1.0e-9
  positive: {Fs: 0.5735, Fc: 0.3990, vs: 0.0688, b: 0.0828, beta: 1}
  negative: {Fs: 0.5123, Fc: 0.3887, vs: 0.0817, b: 0.0790, beta: 1}
controller: {n1: 0.4, n2: 0.02}
observer: {L: 94.5}
compensation: {r: 1.0}
simulation: {t_end: 20, x0: [1.0, 0.0, 0.0]}
