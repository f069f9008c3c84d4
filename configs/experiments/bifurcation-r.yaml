# Virtual experiment 4 (thesis figure 6.8): the experimental bifurcation diagram in the compensation
# scale r at L = 95, as a brute-force sweep of the sampled, quantized loop.
#
# Chapter 6's setup (asymmetric friction of Table 2.1, exact stick/slip, n1 = 0.4, n2 = 0.02) on a
# 1 kHz digital loop with the encoder's 3.835e-5 rad resolution; 16 values of r from 0.8 to 1.1, ten
# seeded random initial states each. Rest states are drawn at their final position, oscillations at
# +-max|x1| over the tail (the thesis's '*' and 'o'); the study overlays the extent of the equilibrium
# set (5.8)-(5.10) of the continuous model.
#
# Run the whole study:   python -m fricobs.studies.sampled --out results/experiments   (make experiments)
# or this sweep alone:   fricobs sweep configs/experiments/bifurcation-r.yaml -o results/bif.h5
#                        fricobs plot results/bif.h5 --kind bifurcation
plant: {J: 0.026}
friction:                     # Table 2.1, asymmetric; the non-smooth model (4.1), exact stick/slip
  model: nonsmooth
  treatment: event
  positive: {Fs: 0.5735, Fc: 0.3990, vs: 0.0688, b: 0.0828, beta: 1}
  negative: {Fs: 0.5123, Fc: 0.3887, vs: 0.0817, b: 0.0790, beta: 1}
controller: {n1: 0.4, n2: 0.02}
observer: {L: 95}
compensation: {r: 1.0}
simulation: {t_end: 150, x0: [0.5, 0.0, 0.0], rtol: 1.0e-10, atol: 1.0e-12}
sampling: {rate: 1000, observer: zoh, quantization: 3.835e-5, noise: 0.0, seed: 0, delay: 0}
sweep:
  axes:
    compensation.r: {start: 0.8, stop: 1.1, num: 16}
  initial_conditions:
    random: {n: 10, low: [-1.0, -1.0, -1.0], high: [1.0, 1.0, 1.0], seed: 8}
  tail: 50
