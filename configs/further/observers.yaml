# Further research 2 (thesis section 6.2: "reduced-order observers are even more sensitive to noise than
# full-order observers"): the reduced observer of gain L against the full-order observer with l1 = 2L,
# l2 = 2L^2 (error poles -L +/- jL, the same effective gain l2/l1 = L) on the digital loop of chapter 6
# (Table 2.1's asymmetric friction, exact stick/slip, L_c+ = 94.44), with and without the encoder's
# quantization and one count of noise. The study adds the full-order runs, the smallest stabilising gains
# and the onset of limit cycles in r on the continuous loop.
# Run the study:   python -m fricobs.studies.further --out results/further --only observers
plant: {J: 0.026}
friction:
  model: nonsmooth
  treatment: event
  positive: {Fs: 0.5735, Fc: 0.3990, vs: 0.0688, b: 0.0828, beta: 1}
  negative: {Fs: 0.5123, Fc: 0.3887, vs: 0.0817, b: 0.0790, beta: 1}
controller: {n1: 0.4, n2: 0.02}
observer: {L: 100}
compensation: {r: 1.01}
simulation: {t_end: 60, x0: [0.5, 0.0, 0.0], rtol: 1.0e-10, atol: 1.0e-12}
sampling: {rate: 1000, observer: zoh, quantization: 0.0, noise: 0.0, seed: 0, delay: 0}
sweep:
  axes:
    observer.L: [100, 150, 200]
    sampling.quantization: [0.0, 3.835e-5]   # rad per encoder count at the link
    sampling.noise: [0.0, 3.835e-5]          # rad, standard deviation (one count)
  tail: 30
