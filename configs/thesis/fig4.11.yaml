# Figure 4.11 (and figure 4.12, its observer error): "Numerical solution of (4.4) and x_b(0) = [0.2, 0, 0]^T
# for n1 = 0.4, n2 = 0.02, L = 37 and eta = 1e-9". Thesis: the solution switches between the two limit
# cycles of figure 4.7 arbitrarily (figure 4.12's caption points at figure 3.8, a slip). Switch model.
# Unstated, chosen here: t_end = 150 s, tail 90 s, rtol = 1e-10, atol = 1e-12.
# Run: fricobs simulate configs/thesis/fig4.11.yaml
plant: {J: 0.026}
friction: {model: nonsmooth, treatment: switch, eta: 1.0e-9, Fs: 0.5429, Fc: 0.3939, vs: 0.0753, b: 0.0809, beta: 1}
controller: {n1: 0.4, n2: 0.02}
observer: {L: 37}
compensation: {r: 1.0}
simulation: {t_end: 150, x0: [0.2, 0.0, 0.0], rtol: 1.0e-10, atol: 1.0e-12}
