# Figure 5.4: "Stable (top) and unstable (bottom) limit cycle for r = 1.01, L = 73.5, n1 = 0.4, n2 = 0.02,
# eps = 1e4 and for the friction parameters the average values of table 2.1". The stable cycle is simulated
# here; the unstable one by fricobs continue (collocation from the Hopf point).
# Unstated, chosen here: x0 = [0.05, 0, 0], t_end = 60 s, tail 20 s, rtol = 1e-10, atol = 1e-12.
# Run: fricobs simulate configs/thesis/fig5.4.yaml
plant: {J: 0.026}
friction: {model: smooth, eps: 1.0e4, Fs: 0.5429, Fc: 0.3939, vs: 0.0753, b: 0.0809, beta: 1}
controller: {n1: 0.4, n2: 0.02}
observer: {L: 73.5}
compensation: {r: 1.01}
simulation: {t_end: 60, x0: [0.05, 0.0, 0.0], rtol: 1.0e-10, atol: 1.0e-12}
