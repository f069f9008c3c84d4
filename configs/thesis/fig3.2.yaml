# Figure 3.2: "Contour plot of the regions (solid) where dV/dt > 0 for increasing values of L and the zero
# observer error set (dashed)", V = e^2/2 (3.7), smooth model, eps = 1e6, average friction of Table 2.1.
# Thesis: "asymptotically stable for approximately L > 68.9", L_c = 73 (3.13).
# Unstated, chosen here: the L values drawn (5, 20, 35, 50, 65, 68.5, 68.6, 68.9, 73), the grid
# (+-0.3 rad/s, 301 points, refined near 0). Run: fricobs lyapunov-regions configs/thesis/fig3.2.yaml
#   --L 5,20,35,50,65,68.5,68.6,68.9,73
plant: {J: 0.026}
friction: {model: smooth, eps: 1.0e6, Fs: 0.5429, Fc: 0.3939, vs: 0.0753, b: 0.0809, beta: 1}
controller: {n1: 0.4, n2: 0.02}
observer: {L: 73}
compensation: {r: 1.0}
simulation: {t_end: 20, x0: [0.092, 0.073, 0.030]}
