# Table 3.1: "Bounds for the difference between the friction compensation f(xh) and the actual friction
# f(x2)" (smooth model (3.1)). Checked on a (x2, xh) grid of +-0.3 rad/s (the grid is chosen here).
# Parameters: average friction of Table 2.1, eps = 1e6 (figure 3.2's value; the table holds for any eps).
# Unstated, chosen here: L = 35, x0, t_end (irrelevant for the table).
plant: {J: 0.026}
friction: {model: smooth, eps: 1.0e6, Fs: 0.5429, Fc: 0.3939, vs: 0.0753, b: 0.0809, beta: 1}
controller: {n1: 0.4, n2: 0.02}
observer: {L: 35}
compensation: {r: 1.0}
simulation: {t_end: 20, x0: [0.092, 0.073, 0.030]}
