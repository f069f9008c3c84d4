# Virtual experiment 3 (thesis figures 6.6, 6.7): the equilibrium set of the under-compensated
# (r = 0.8) and uncompensated (r = 0) loop at L = 95, measured from many initial states.
#
# Chapter 6's setup (asymmetric friction of Table 2.1, exact stick/slip, n1 = 0.4, n2 = 0.02) on a
# 1 kHz digital loop with the encoder's 3.835e-5 rad resolution. Each run is drawn as xh against the
# measured position (the projection on x2 = 0 the thesis plots) with the line
# x1 = -(b + L J + n2)/n1 xh (5.9) on which every equilibrium lies; the final rest positions are
# compared with the equilibrium set (5.8)-(5.10) of the continuous model.
#
# Run the whole study:   python -m fricobs.studies.sampled --out results/experiments   (make experiments)
# or this sweep alone:   fricobs sweep configs/experiments/equilibrium-sets.yaml -o results/eqsets.h5
plant: {J: 0.026}
friction:                     # Table 2.1, asymmetric; the non-smooth model (4.1), exact stick/slip
  model: nonsmooth
  treatment: event
  positive: {Fs: 0.5735, Fc: 0.3990, vs: 0.0688, b: 0.0828, beta: 1}
  negative: {Fs: 0.5123, Fc: 0.3887, vs: 0.0817, b: 0.0790, beta: 1}
controller: {n1: 0.4, n2: 0.02}
observer: {L: 95}
compensation: {r: 0.8}
simulation: {t_end: 30, x0: [0.5, 0.0, 0.0], rtol: 1.0e-10, atol: 1.0e-12}
sampling: {rate: 1000, observer: zoh, quantization: 3.835e-5, noise: 0.0, seed: 0, delay: 0}
sweep:
  axes:
    compensation.r: [0.8, 0.0]
  initial_conditions:
    random: {n: 16, low: [-1.0, -1.0, -1.0], high: [1.0, 1.0, 1.0], seed: 6}
  tail: 10
