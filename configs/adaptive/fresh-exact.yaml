# The reference of the warm-up study: the warm machine (friction levels 0.8 of warmup-fixed.yaml's, no drift)
# with a fresh, exact compensation (r = 1 on those levels): the accuracy an adaptive compensation can at best
# recover.
plant: {J: 0.026}
friction: {model: nonsmooth, treatment: switch, eta: 1.0e-9, Fs: 0.43432, Fc: 0.31512, vs: 0.0753, b: 0.0809,
           beta: 1}
controller: {n1: 0.4, n2: 0.02}
observer: {L: 74}
compensation: {r: 1.0}
simulation: {t_end: 200, x0: [1.0, 0.0, 0.0], rtol: 1.0e-10, atol: 1.0e-12}
