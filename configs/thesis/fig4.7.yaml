# Figure 4.7 (and figures 4.8, 4.9, 4.10, the same runs): "Numerical solution of (4.4) with x_b(0) =
# [0.001, 0.001, 0.002]^T (solid) and x_b(0) = -[0.001, 0.001, 0.002]^T (dashed) for n1 = 0.4, n2 = 0.02,
# L = 35 and eps = 1e6". The caption's "eps = 1e6" is a slip: the model is the non-smooth switch model with
# eta = 1e-9 (section 4.7). Figure 4.9 shows t in [0, 150] without the first 60 s; average friction, ode45
# with TOL = 1e-12. The two initial states are the sweep's list; each is simulated (make chapter4).
# Unstated, chosen here: rtol = 1e-10, atol = 1e-12 (fricobs's switch-model defaults: TOL = 1e-12 relative
# makes the step size underflow in the band), t_end = 150 s, steady-state tail 90 s (t > 60 s).
# Run: fricobs sweep configs/thesis/fig4.7.yaml  (table) or make chapter4 (trajectories and figures)
plant: {J: 0.026}
friction: {model: nonsmooth, treatment: switch, eta: 1.0e-9, Fs: 0.5429, Fc: 0.3939, vs: 0.0753, b: 0.0809, beta: 1}
controller: {n1: 0.4, n2: 0.02}
observer: {L: 35}
compensation: {r: 1.0}
simulation: {t_end: 150, x0: [0.001, 0.001, 0.002], rtol: 1.0e-10, atol: 1.0e-12}
sweep:
  initial_conditions:
    list: [[0.001, 0.001, 0.002], [-0.001, -0.001, -0.002]]
  tail: 90.0
