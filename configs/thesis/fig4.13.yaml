# Figure 4.13 (and figure 4.14, torque and norm): "Numerical solution of (4.4) and x_b(0) = [1, 0, 0] for
# n1 = 0.4, n2 = 0.02, L = 74 and eta = 1e-9". Switch model, average friction (the packaged default config).
# Unstated, chosen here: t_end = 20 s, rtol = 1e-10, atol = 1e-12. Run: fricobs simulate configs/thesis/fig4.13.yaml
plant: {J: 0.026}
friction: {model: nonsmooth, treatment: switch, eta: 1.0e-9, Fs: 0.5429, Fc: 0.3939, vs: 0.0753, b: 0.0809, beta: 1}
controller: {n1: 0.4, n2: 0.02}
observer: {L: 74}
compensation: {r: 1.0}
simulation: {t_end: 20, x0: [1.0, 0.0, 0.0], rtol: 1.0e-10, atol: 1.0e-12}
