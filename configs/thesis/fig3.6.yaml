# Figure 3.6 (and figure 3.7, the same run): "Numerical solution of (3.2) with x_b(0) = [0.092, 0.073,
# 0.030]^T for n1 = 0.4, n2 = 0.02, L = 35 and eps = 1e6". Smooth model, average friction, TOL = 1e-12.
# fricobs integrates the error coordinates [x1, x2, log|e|] (simulation.coordinates: error), which keep
# e = 0 exactly invariant; the thesis's ode15s in [x1, x2, xh] crosses e = 0 (figure 3.7).
# Unstated, chosen here: t_end = 30 s (the thesis's time axis is not legible); rtol = atol = 1e-12.
# Run: fricobs simulate configs/thesis/fig3.6.yaml
plant: {J: 0.026}
friction: {model: smooth, eps: 1.0e6, Fs: 0.5429, Fc: 0.3939, vs: 0.0753, b: 0.0809, beta: 1}
controller: {n1: 0.4, n2: 0.02}
observer: {L: 35}
compensation: {r: 1.0}
simulation: {t_end: 30, x0: [0.092, 0.073, 0.030], rtol: 1.0e-12, atol: 1.0e-12}
