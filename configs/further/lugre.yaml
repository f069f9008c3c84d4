# Further research 1 (thesis section 6.2, "a more sophisticated (dynamical) friction model"): does the
# design rule (L above L_c, r at most 1: the set-point reached, no limit cycle) hold when the plant's
# friction is LuGre (docs/further.md) and the compensation the static rule (4.2)?
#
# The curve is Table 2.1's average (the thesis's loop of figure 4.13: L = 74 > L_c = 72.99); swept: the
# bristle stiffness sigma0 (1e2 .. 1e6 Nm/rad, sigma1 = 0) and the compensation scale r.
# Run the study:   python -m fricobs.studies.further --out results/further   (make further)
# or this sweep:   fricobs sweep configs/further/lugre.yaml -o results/lugre-sweep.h5
plant: {J: 0.026}
friction: {model: lugre, sigma0: 1.0e4, sigma1: 0.0, Fs: 0.5429, Fc: 0.3939, vs: 0.0753, b: 0.0809, beta: 1}
controller: {n1: 0.4, n2: 0.02}
observer: {L: 74}
compensation: {r: 1.0, law: nonsmooth}
simulation: {t_end: 80, x0: [1.0, 0.0, 0.0, 0.0], rtol: 1.0e-10, atol: 1.0e-12}
sweep:
  axes:
    friction.sigma0: [1.0e2, 1.0e3, 1.0e4, 1.0e5, 1.0e6]
    compensation.r: [0.9, 0.95, 0.98, 1.0, 1.05]
  tail: 30
