# Figure 3.3 (and figures 3.4, 3.5, the same run): "Numerical solution of (3.2) with x_b(0) = [-0.055, 0.25,
# 0.2465]^T for n1 = 0.4, n2 = 0.02, L = 5 and eps = 1e3 (states x1, x2 and e against time t)"; figure 3.4
# shows f(x2), f(xh) and log e, figure 3.5 details at t2 and t3. Smooth model, average friction, TOL = 1e-12.
# Unstated, chosen here: t_end = 20 s (by then the solution is at rest at the origin); rtol = atol = 1e-12
# for MATLAB's TOL. Run: fricobs simulate configs/thesis/fig3.3.yaml
plant: {J: 0.026}
friction: {model: smooth, eps: 1.0e3, Fs: 0.5429, Fc: 0.3939, vs: 0.0753, b: 0.0809, beta: 1}
controller: {n1: 0.4, n2: 0.02}
observer: {L: 5}
compensation: {r: 1.0}
simulation: {t_end: 20, x0: [-0.055, 0.25, 0.2465], rtol: 1.0e-12, atol: 1.0e-12}
