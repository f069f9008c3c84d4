# Figure 5.2 (and the schematic figure 5.3): "Various details of the two computed branches of limit cycles
# for n1 = 0.4, n2 = 0.02, L = 73.5, the friction parameters the average values of table 2.1 (L_c = 73) and
# eps = 1e4 (I) and eps = 1e6 (II) and equilibrium point (III)". Pseudo-arclength continuation in r from the
# Hopf point r_b: by fricobs continue (collocation from the Hopf point). The sweep axis lists the two branches' eps.
# Unstated, chosen here: the starting r = 1.05282 (r_b at eps = 1e4), x0, t_end.
plant: {J: 0.026}
friction: {model: smooth, eps: 1.0e4, Fs: 0.5429, Fc: 0.3939, vs: 0.0753, b: 0.0809, beta: 1}
controller: {n1: 0.4, n2: 0.02}
observer: {L: 73.5}
compensation: {r: 1.05282}
simulation: {t_end: 50, x0: [0.05, 0.0, 0.0]}
sweep:
  axes:
    friction.eps: [1.0e4, 1.0e6]
