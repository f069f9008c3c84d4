# Figure 3.10 (and figure 3.11, the same run): "Numerical solution of (3.2) with x_b(0) = [0.092, 0.073,
# 0.03]^T for n1 = 0.4, n2 = 0.02, L = 73.5 and eps = 1e6". Smooth model, average friction, TOL = 1e-12.
# Unstated, chosen here: t_end = 20 s; rtol = atol = 1e-12. Run: fricobs simulate configs/thesis/fig3.10.yaml
plant: {J: 0.026}
friction: {model: smooth, eps: 1.0e6, Fs: 0.5429, Fc: 0.3939, vs: 0.0753, b: 0.0809, beta: 1}
controller: {n1: 0.4, n2: 0.02}
observer: {L: 73.5}
compensation: {r: 1.0}
simulation: {t_end: 20, x0: [0.092, 0.073, 0.030], rtol: 1.0e-12, atol: 1.0e-12}
