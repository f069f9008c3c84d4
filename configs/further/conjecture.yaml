# Further research 3 (thesis section 6.2: are "the stability of the observer error and the set-point"
# related as a fundamental property?): for the full-order observer over a grid of (l1, l2) around the
# bound l2 / l1 > L_c (fricobs critical-gain; L_c = 94.44 for Table 2.1's asymmetric friction) and two
# compensation scales, does the error [x1 - xh1, x2 - xh] tend to zero exactly when the loop reaches
# the origin? The continuous loop with the switch model (eta = 1e-9).
# Run the study:   python -m fricobs.studies.further --out results/further --only conjecture
# or this sweep:   fricobs sweep configs/further/conjecture.yaml -o results/conjecture-sweep.h5
plant: {J: 0.026}
friction:
  model: nonsmooth
  treatment: switch
  eta: 1.0e-9
  positive: {Fs: 0.5735, Fc: 0.3990, vs: 0.0688, b: 0.0828, beta: 1}
  negative: {Fs: 0.5123, Fc: 0.3887, vs: 0.0817, b: 0.0790, beta: 1}
controller: {n1: 0.4, n2: 0.02}
observer: {kind: full, l1: 94.44, l2: 8919}
compensation: {r: 1.0}
simulation: {t_end: 60, x0: [0.5, 0.0, 0.0, 0.0], rtol: 1.0e-10, atol: 1.0e-12}
sweep:
  axes:
    compensation.r: [0.95, 1.0]
    observer.l1: [47.22, 94.44, 188.88]                  # 0.5, 1, 2 L_c
    observer.l2: [3567.6, 6689.9, 8473.1, 9365.0, 10257.0, 13378.9, 17838.5, 35677.0]
  initial_conditions: {list: [[0.5, 0.0, 0.0, 0.0], [-0.3, 0.5, 0.0, 0.0]]}
  tail: 20
