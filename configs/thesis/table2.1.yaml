# Table 2.1: "Results of friction identification" (positive and negative velocity columns).
# Parameters: J = 0.026 (section 2.4), the asymmetric Stribeck sets of Table 2.1, n1 = 0.4, n2 = 0.02.
# Used for: L_c+ = 94.4 and L_c- = 55.07 (section 4.3) and the average column (mean of the two sides).
# Unstated, chosen here: the observer's viscous coefficient is the mean b = 0.0809 (fricobs's default for
# asymmetric friction; with it the thesis's L_c+ and L_c- follow); L = 95 (the chapter 6 setting), switch
# model with eta = 1e-9 (irrelevant for L_c). Run: fricobs critical-gain configs/thesis/table2.1.yaml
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
simulation: {t_end: 20, x0: [0.2, 0.0, 0.0]}
