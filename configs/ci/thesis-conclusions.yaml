# The thesis's conclusions as a CI gate (docs/ci.md): the packaged default loop (non-smooth
# friction, switch model, L_c = 73) swept in the compensation scale r and the observer gain L from
# two initial states, with what every point must show (sweep.expect):
#   * under-compensation (r < 1) rests in the equilibrium set (5.8)-(5.10), within its band, at the
#     cost of a small steady-state error (section 5.2, figure 5.9);
#   * over-compensation (r > 1) ends on a limit cycle (section 5.2, figures 5.9 and 5.10);
#   * exact compensation (r = 1) with L above L_c reaches the origin (sections 4.3-4.4).
# Run:   fricobs sweep configs/ci/thesis-conclusions.yaml -o results/ci/thesis-conclusions.h5
# then:  fricobs compare results/ci/thesis-conclusions.csv configs/ci/thesis-conclusions-baseline.csv
# (both: make ci-sweeps). 20 points, about a second on a warm compile cache.
plant: {J: 0.026}
friction: {model: nonsmooth, treatment: switch, eta: 1.0e-9,
           Fs: 0.5429, Fc: 0.3939, vs: 0.0753, b: 0.0809, beta: 1}
controller: {n1: 0.4, n2: 0.02}
observer: {L: 74}
compensation: {r: 1.0}
simulation: {t_end: 150, x0: [1.0, 0.0, 0.0], rtol: 1.0e-10, atol: 1.0e-12}
sweep:
  axes:
    compensation.r: [0.9, 0.95, 1.0, 1.05, 1.1]
    observer.L: [80, 100]                              # both above L_c = 73 (3.13)
  initial_conditions:
    list: [[0.5, 0.0, 0.0], [-0.3, 0.2, 0.0]]
  tail: 40.0                                           # s at the end for the steady-state metrics
  expect:
    - name: under-compensation rests in the equilibrium set
      where: "compensation.r < 1"
      classification: rest_set
      max: {steady_state_error: 0.33}                  # inside the band (5.8)-(5.10): |x1| <= 0.3202 at r = 0.9, L = 80
    - name: over-compensation oscillates
      where: "compensation.r > 1"
      classification: periodic
      min: {x1_max_abs: 0.05}
    - name: L above L_c reaches the origin at r = 1
      where: "compensation.r == 1 and observer.L > 73"
      classification: rest_origin
      max: {steady_state_error: 1.0e-6}
