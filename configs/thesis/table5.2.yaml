# Table 5.2: "Computed bifurcation value [r] for various values for n1, n2, L, eps and for the friction
# parameters the average values of table 2.1": L = 73.5, n1 = 0.4, n2 in {0.02, 0.2}, eps in {1e4, 1e6}.
# r_b by fricobs stability (5.6); r_Fold by limit-cycle continuation (fricobs continue, confirmed by shooting).
# Unstated, chosen here: x0 and t_end (not simulated). Run: fricobs stability configs/thesis/table5.2.yaml
plant: {J: 0.026}
friction: {model: smooth, eps: 1.0e4, Fs: 0.5429, Fc: 0.3939, vs: 0.0753, b: 0.0809, beta: 1}
controller: {n1: 0.4, n2: 0.02}
observer: {L: 73.5}
compensation: {r: 1.0}
simulation: {t_end: 20, x0: [0.05, 0.0, 0.0]}
sweep:
  axes:
    controller.n2: [0.02, 0.2]
    friction.eps: [1.0e4, 1.0e6]
