# Figure 5.6 (left): "Contour plot for maximum steady state position error (max(x1*) [rad]) for r = 0.9
# depending on L and n1 with n2 = 0.02". Non-smooth model, average friction, (5.8)-(5.10).
# Unstated, chosen here: the ranges L in [10, 200] (96 points) and n1 in [0.05, 1] (96 points).
# Run: fricobs equilibrium-set configs/thesis/fig5.6.yaml --map observer.L=10:200:96 --map controller.n1=0.05:1:96
plant: {J: 0.026}
friction: {model: nonsmooth, treatment: switch, eta: 1.0e-9, Fs: 0.5429, Fc: 0.3939, vs: 0.0753, b: 0.0809, beta: 1}
controller: {n1: 0.4, n2: 0.02}
observer: {L: 73.5}
compensation: {r: 0.9}
simulation: {t_end: 20, x0: [0.5, 0.0, 0.0]}
