# Table 4.1: "Bounds for the difference between the compensated and the actual friction for the case
# sgn(x2) != sgn(xh) and x2, xh != 0": <= -2 Fc for x2 > 0 > xh, >= 2 Fc for x2 < 0 < xh (non-smooth model
# (4.1) with compensation (4.2), average friction of Table 2.1). Checked on a (x2, xh) grid of +-0.3 rad/s.
# Unstated, chosen here: L = 35, x0, t_end (irrelevant for the table).
plant: {J: 0.026}
friction: {model: nonsmooth, treatment: switch, eta: 1.0e-9, Fs: 0.5429, Fc: 0.3939, vs: 0.0753, b: 0.0809, beta: 1}
controller: {n1: 0.4, n2: 0.02}
observer: {L: 35}
compensation: {r: 1.0}
simulation: {t_end: 20, x0: [0.001, 0.001, 0.002]}
