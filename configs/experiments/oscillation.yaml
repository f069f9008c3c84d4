# Virtual experiment 2 (thesis figures 6.4, 6.5): does the sampled, quantized loop still oscillate
# at the super-critical gain L = 100 > L_c+ = 94.4?
#
# Chapter 6's setup (asymmetric friction of Table 2.1, exact stick/slip) with n1 = 0.4, n2 = 0.02,
# L = 100, from two initial states, for exact compensation (r = 1, where the continuous model's origin
# is globally asymptotically stable) and slight over-compensation (r = 1.01, 1.05). A full factorial of
# the three effects of a digital implementation: sample rate (4 kHz: close to continuous, 1 kHz,
# 250 Hz), encoder quantization (none or 3.835e-5 rad) and a one-sample computational delay. The study
# adds the continuous loop (no sampling section) as the reference and checks r = 1 with the switch
# model (eta = 1e-9) too. Each run is classified over its last 50 s by the engine's steady-state
# analysis, refined by whether the motion over the tail keeps its size.
#
# Run the whole study:   python -m fricobs.studies.sampled --out results/experiments   (make experiments)
# or this sweep alone:   fricobs sweep configs/experiments/oscillation.yaml -o results/oscillation.h5
plant: {J: 0.026}
friction:                     # Table 2.1, asymmetric; the non-smooth model (4.1), exact stick/slip
  model: nonsmooth
  treatment: event
  positive: {Fs: 0.5735, Fc: 0.3990, vs: 0.0688, b: 0.0828, beta: 1}
  negative: {Fs: 0.5123, Fc: 0.3887, vs: 0.0817, b: 0.0790, beta: 1}
controller: {n1: 0.4, n2: 0.02}
observer: {L: 100}
compensation: {r: 1.0}
simulation: {t_end: 200, x0: [0.5, 0.0, 0.0], rtol: 1.0e-10, atol: 1.0e-12}
sampling: {rate: 1000, observer: zoh, quantization: 0.0, noise: 0.0, seed: 0, delay: 0}
sweep:
  axes:
    compensation.r: [1.0, 1.01, 1.05]
    sampling.rate: [4000, 1000, 250]           # Hz
    sampling.quantization: [0.0, 3.835e-5]     # rad per encoder count
    sampling.delay: [0, 1]                     # samples
  initial_conditions: {list: [[0.5, 0.0, 0.0], [-0.3, 0.0, 0.0]]}
  tail: 50
