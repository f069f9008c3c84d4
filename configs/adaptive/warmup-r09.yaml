# Drifting friction, the thesis's "safety on r": the warm-up drift of warmup-fixed.yaml (levels to 0.8 of the
# configured ones) with the fixed compensation scaled by r = 0.9: no hunting, but a steady-state error band.
plant: {J: 0.026}
friction: {model: nonsmooth, treatment: switch, eta: 1.0e-9, Fs: 0.5429, Fc: 0.3939, vs: 0.0753, b: 0.0809,
           beta: 1, drift: {shape: warmup, tau: 30, Fs: 0.8, Fc: 0.8}}
controller: {n1: 0.4, n2: 0.02}
observer: {L: 74}
compensation: {r: 0.9}
simulation: {t_end: 200, x0: [1.0, 0.0, 0.0], rtol: 1.0e-10, atol: 1.0e-12}
