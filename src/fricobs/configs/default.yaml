# Figure 4.13 of the thesis: non-smooth friction (switch model), L = 74 > L_c.
plant: {J: 0.026}
friction: {model: nonsmooth, treatment: switch, eta: 1.0e-9,
           Fs: 0.5429, Fc: 0.3939, vs: 0.0753, b: 0.0809, beta: 1}
controller: {n1: 0.4, n2: 0.02}
observer: {L: 74}
compensation: {r: 1.0}
simulation: {t_end: 20, x0: [1.0, 0.0, 0.0], rtol: 1.0e-10, atol: 1.0e-12}
