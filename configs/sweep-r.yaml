# A brute-force bifurcation diagram in the compensation scale r (thesis figures 5.9, 5.10, 6.8):
# the packaged default (non-smooth friction, switch model, L = 74) from 10 random initial states
# per r. Run:  fricobs sweep configs/sweep-r.yaml -o results/sweep-r.h5
#        then  fricobs plot results/sweep-r.h5 --kind bifurcation   (or --kind coexistence)
plant: {J: 0.026}
friction: {model: nonsmooth, treatment: switch, eta: 1.0e-9,
           Fs: 0.5429, Fc: 0.3939, vs: 0.0753, b: 0.0809, beta: 1}
controller: {n1: 0.4, n2: 0.02}
observer: {L: 74}
compensation: {r: 1.0}
simulation: {t_end: 200, x0: [1.0, 0.0, 0.0], rtol: 1.0e-10, atol: 1.0e-12}
sweep:
  axes:
    compensation.r: {start: 0.8, stop: 1.1, num: 31}   # or a list, "0.8:1.1:31", "linspace(0.8, 1.1, 31)"
  initial_conditions:                                    # one of list / grid / random
    random: {n: 10, low: [-0.5, -0.5, -0.5], high: [0.5, 0.5, 0.5], seed: 1}
    # list: [[0.2, 0.0, 0.0], [-0.1, 0.0, 0.0]]
    # grid: {x1: {start: -0.5, stop: 0.5, num: 5}, x2: [0.0], xh: [0.0]}
  tail: 50.0                                             # s at the end for the steady-state metrics
  # zip: true                                            # pair the axes instead of their product
