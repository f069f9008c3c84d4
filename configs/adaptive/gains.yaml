# The adaptation gain on the warm-up case (warmup-adaptive.yaml): from which gain does the adaptation follow
# the drift, and from which does it cause oscillation of its own?
#   fricobs sweep configs/adaptive/gains.yaml -o results/adaptive-gains.h5
plant: {J: 0.026}
friction: {model: nonsmooth, treatment: switch, eta: 1.0e-9, Fs: 0.5429, Fc: 0.3939, vs: 0.0753, b: 0.0809,
           beta: 1, drift: {shape: warmup, tau: 30, Fs: 0.8, Fc: 0.8}}
controller: {n1: 0.4, n2: 0.02}
observer: {L: 74}
compensation: {r: 1.0, adapt: {}}  # the sweep sets adapt.gain
simulation: {t_end: 200, x0: [1.0, 0.0, 0.0], rtol: 1.0e-10, atol: 1.0e-12}
sweep:
  axes:
    compensation.adapt.gain: [0.2, 1, 5, 20, 100, 500, 2000]
  tail: 50
