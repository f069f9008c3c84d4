# Virtual experiment 1 (thesis figures 6.3-6.5): how jagged is the estimate xh on a digital loop?
#
# The setup of chapter 6 (asymmetric friction of Table 2.1, L_c+ = 94.4, n1 = 0.4, n2 = 0.02) with a
# digital controller and zero-order-hold observer (docs/model.md, 'The sampled-data loop'), slightly over-compensated
# (r = 1.01, the value the thesis matches figure 6.3 with) so that the loop keeps oscillating and the
# estimate can be measured in steady state. Swept: the observer gain L (10, 35, 100: figures 6.3, 6.4,
# 6.5), the sample rate (250 Hz, 1 kHz, 4 kHz), the encoder resolution (none, or 3.835e-5 rad per
# count at the link) and white measurement noise (none, or one count standard deviation). Metric: the
# rms of the sample-to-sample change of xh over the tail, against the closed-form count size L q.
#
# Run the whole study:   python -m fricobs.studies.sampled --out results/experiments   (make experiments)
# or this sweep alone:   fricobs sweep configs/experiments/jaggedness.yaml -o results/jaggedness.h5
plant: {J: 0.026}
friction:                     # Table 2.1, asymmetric; the non-smooth model (4.1), exact stick/slip
  model: nonsmooth
  treatment: event
  positive: {Fs: 0.5735, Fc: 0.3990, vs: 0.0688, b: 0.0828, beta: 1}
  negative: {Fs: 0.5123, Fc: 0.3887, vs: 0.0817, b: 0.0790, beta: 1}
controller: {n1: 0.4, n2: 0.02}
observer: {L: 10}
compensation: {r: 1.01}
simulation: {t_end: 100, x0: [0.5, 0.0, 0.0], rtol: 1.0e-10, atol: 1.0e-12}
sampling: {rate: 1000, observer: zoh, quantization: 0.0, noise: 0.0, seed: 0, delay: 0}
sweep:
  axes:
    observer.L: [10, 35, 100]
    sampling.rate: [250, 1000, 4000]           # Hz
    sampling.quantization: [0.0, 3.835e-5]     # rad per encoder count at the link
    sampling.noise: [0.0, 3.835e-5]            # rad, standard deviation (seeded)
  initial_conditions: {list: [[0.5, 0.0, 0.0]]}
  tail: 40                                     # s: the steady state the metrics are taken over
