# Figure 5.9 (right), zoomed in close to r = 1: "the branch of stable limit cycles for the non-smooth case
# could only be followed until r = 1 + 1e-5". Brute force: does a limit cycle exist at r - 1 = 1e-5 ... 1e-2?
# Same model as fig5.9.yaml. Unstated, chosen here: r - 1 in {1e-5, 1e-4, 1e-3, 1e-2}, 6 random initial
# states (seed 2), t_end = 300 s, tail 60 s. Run: fricobs sweep configs/thesis/fig5.9-zoom.yaml
plant: {J: 0.026}
friction: {model: nonsmooth, treatment: switch, eta: 1.0e-9, Fs: 0.5429, Fc: 0.3939, vs: 0.0753, b: 0.0809, beta: 1}
controller: {n1: 0.4, n2: 0.02}
observer: {L: 73.5}
compensation: {r: 1.0}
simulation: {t_end: 300, x0: [1.0, 0.0, 0.0], rtol: 1.0e-10, atol: 1.0e-12}
sweep:
  axes:
    compensation.r: [1.00001, 1.0001, 1.001, 1.01]
  initial_conditions:
    random: {n: 6, low: [-0.5, -0.5, -0.5], high: [0.5, 0.5, 0.5], seed: 2}
  tail: 60.0
