# Table 2.1, column "average": the symmetric friction model used in chapters 3-5 (L_c = 73).
# Parameters: J = 0.026, Fs = 0.5429, Fc = 0.3939, vs = 0.0753, b = 0.0809, beta = 1; n1 = 0.4, n2 = 0.02.
# Unstated, chosen here: L = 74 (figure 4.13), switch model eta = 1e-9; the x0 and t_end are irrelevant here.
# Run: fricobs critical-gain configs/thesis/table2.1-average.yaml
plant: {J: 0.026}
friction: {model: nonsmooth, treatment: switch, eta: 1.0e-9, Fs: 0.5429, Fc: 0.3939, vs: 0.0753, b: 0.0809, beta: 1}
controller: {n1: 0.4, n2: 0.02}
observer: {L: 74}
compensation: {r: 1.0}
simulation: {t_end: 20, x0: [1.0, 0.0, 0.0]}
