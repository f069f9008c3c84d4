# Drifting friction, fixed compensation: the machine warms up and its friction levels fall to 0.8 of the
# configured ones (time constant 30 s); the compensation keeps the cold levels, so it over-compensates by
# 25 % and the loop of figure 4.13 (L = 74, r = 1) starts to hunt (chapter 5's mechanism).
#   fricobs simulate configs/adaptive/warmup-fixed.yaml -o results/warmup-fixed.h5
#   fricobs plot results/warmup-fixed.h5 --kind adaptation
plant: {J: 0.026}
friction: {model: nonsmooth, treatment: switch, eta: 1.0e-9, Fs: 0.5429, Fc: 0.3939, vs: 0.0753, b: 0.0809,
           beta: 1, drift: {shape: warmup, tau: 30, Fs: 0.8, Fc: 0.8}}
controller: {n1: 0.4, n2: 0.02}
observer: {L: 74}
compensation: {r: 1.0}
simulation: {t_end: 200, x0: [1.0, 0.0, 0.0], rtol: 1.0e-10, atol: 1.0e-12}
