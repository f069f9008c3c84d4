# Figure 4.5 (top): "Contour plot of the closed regions (solid) where (3.8) is larger than zero for
# increasing values of L and the zero observer error set (dashed) for the symmetric non-smooth friction
# model"; worst cases on the axes x2 = 0, xh = 0 (case III of section 4.3). Thesis: "for L > 73 the observer
# error will be asymptotically stable", L_c = 73 necessary. Average friction of Table 2.1.
# Unstated, chosen here: the L values (5, 20, 35, 50, 65, 72.9, 73, 74), grid +-0.3 rad/s, 301 points.
# Run: fricobs lyapunov-regions configs/thesis/fig4.5.yaml --L 5,20,35,50,65,72.9,73,74
plant: {J: 0.026}
friction: {model: nonsmooth, treatment: switch, eta: 1.0e-9, Fs: 0.5429, Fc: 0.3939, vs: 0.0753, b: 0.0809, beta: 1}
controller: {n1: 0.4, n2: 0.02}
observer: {L: 73}
compensation: {r: 1.0}
simulation: {t_end: 20, x0: [1.0, 0.0, 0.0]}
