# Figure 5.5: "Set where (5.10) is satisfied for xh > 0, r = 0.9, for various values of L and the average
# friction parameters of 2.1 (L_c = 73)". Non-smooth model; computed by fricobs equilibrium-set per L.
# Unstated, chosen here: the L values (20, 35, 50, 73.5, 100, 150, 200).
# Run: fricobs equilibrium-set configs/thesis/fig5.5.yaml --set observer.L=35 (per value)
plant: {J: 0.026}
friction: {model: nonsmooth, treatment: switch, eta: 1.0e-9, Fs: 0.5429, Fc: 0.3939, vs: 0.0753, b: 0.0809, beta: 1}
controller: {n1: 0.4, n2: 0.02}
observer: {L: 73.5}
compensation: {r: 0.9}
simulation: {t_end: 20, x0: [0.5, 0.0, 0.0]}
sweep:
  axes:
    observer.L: [20, 35, 50, 73.5, 100, 150, 200]
