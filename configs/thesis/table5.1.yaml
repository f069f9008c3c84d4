# Table 5.1: "Computed bifurcation value [r] and corresponding eigenvalues of (5.2) for various values of L
# and eps and with n1 = 0.4, n2 = 0.02 and for the average friction parameters of table 2.1": the table's
# six (L, eps) rows as a zipped sweep. Computed by fricobs stability (Jacobian (5.2), Routh, r_b (5.6)).
# Unstated, chosen here: r = 1 (the base value; r_b does not depend on it), x0 and t_end (not simulated).
# Run per row: fricobs reproduce --chapter 5 computes all six; one row by hand (the same config without its
# sweep: section): fricobs stability configs/table-5.2.yaml --set observer.L=7.35 --set friction.eps=1e4
plant: {J: 0.026}
friction: {model: smooth, eps: 1.0e4, Fs: 0.5429, Fc: 0.3939, vs: 0.0753, b: 0.0809, beta: 1}
controller: {n1: 0.4, n2: 0.02}
observer: {L: 7.35}
compensation: {r: 1.0}
simulation: {t_end: 20, x0: [0.05, 0.0, 0.0]}
sweep:
  axes:
    observer.L: [7.35, 7.35, 73.5, 73.5, 735.0, 7350.0]
    friction.eps: [1.0e4, 1.0e6, 1.0e4, 1.0e6, 1.0e6, 1.0e6]
  zip: true
