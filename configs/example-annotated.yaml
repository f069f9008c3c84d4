# fricobs experiment config, annotated.
#
# One YAML file describes one closed-loop experiment: the one-link robot (2.3) with dry friction,
# the reduced-order velocity observer (2.8), the PD controller (2.12) and model-based friction
# compensation scaled by r (5.1)/(5.7). Numbers in parentheses are equation numbers of the thesis
# (the thesis is not part of the repository). States are x_b = [x1, x2, xh]: position (rad), true velocity (rad/s) and
# estimated velocity xh (x-hat-2 in the thesis, rad/s).
#
# This file, as written, is the case of thesis figure 4.13 (same physics as configs/default.yaml):
# the symmetric "average" friction of Table 2.1, the non-smooth model with the thin-band switch
# treatment (eta = 1e-9), n1 = 0.4, n2 = 0.02, L = 74 > L_c = 73.0, x_b(0) = [1, 0, 0], t_end = 20 s.
#
# Rules: unknown keys are errors (check the spelling); every number must be finite (no .nan/.inf);
# booleans and quoted strings are not numbers. Any key can be overridden on the command line with
# --set dotted.key=value, e.g. --set observer.L=80 --set simulation.x0=[0.5,0,0]; values are read
# as YAML scalars (1e-9 is a float), and an empty value (--set observer.b=) removes an optional key.
# Try it: fricobs validate configs/example-annotated.yaml   (prints the fully resolved config)

plant:
  # J: total inertia of driveline and arm seen by the link, kg m^2/rad; > 0. Enters (2.3) and
  # every coefficient b1..b4 of the closed loop (3.2)/(4.4).
  J: 0.026

friction:
  # model: which dry-friction law acts on the plant (required):
  #   nonsmooth  slip g(v) sgn(v), stick (v = 0) saturated at the static level Fs (4.1), with the
  #              compensation rule (4.2); needs `treatment`.
  #   smooth     f(v) = (2/pi) g(v) atan(eps v) (3.1), compensation f(xh); needs `eps`
  #              (see the commented-out smooth alternative below).
  model: nonsmooth
  # treatment (model: nonsmooth only, required there): how stick/slip is integrated:
  #   switch  the thesis's switch model (4.50)/(4.52): a thin band |v| <= eta is treated as stick;
  #           needs `eta`.
  #   event   exact event-driven stick/slip (stick solved exactly with x2 = 0); no `eta`.
  treatment: switch
  # eta (treatment: switch only, required there): half width of the stick band of (4.50), rad/s; > 0.
  # Figures 4.13 and 5.7 use 1e-9.
  eta: 1.0e-9
  # eps (model: smooth only, required there, not allowed otherwise): atan steepness of (3.1), s/rad;
  # > 0, eps >> 1 (the thesis uses 1e3 and 1e6).
  #
  # Symmetric friction: one Stribeck curve (2.2) g(v) = Fc + (Fs - Fc) exp(-(|v|/vs)^beta) for both
  # directions, plus viscous friction b v. Values: the "average" column of Table 2.1.
  # Fs: static (break-away) level, Nm; > 0 and Fs >= Fc.
  Fs: 0.5429
  # Fc: Coulomb level, Nm; > 0.
  Fc: 0.3939
  # vs: Stribeck velocity, rad/s; > 0.
  vs: 0.0753
  # b: viscous coefficient, Nms/rad; >= 0. It is the b of (2.3), and by default also the observer's.
  b: 0.0809
  # beta: Stribeck shape parameter of (2.2), dimensionless; >= 1 (for beta < 1 the slope g' is
  # unbounded at v = 0, section 2.1). Optional, default 1. For beta > 1 the factor eta_beta in the
  # critical gain (3.13) is the maximum of beta s^(beta-1) exp(-s^beta) over s > 0.
  beta: 1
  # Asymmetric friction instead replaces Fs, Fc, vs, b, beta by two complete sets, `positive:` (for
  # v > 0) and `negative:` (for v < 0), each with the keys Fs, Fc, vs, b and optional beta; give both
  # sets and none of the symmetric keys. See the commented-out asymmetric alternative below.
  #
  # drift (optional; absent: the levels never change): the plant's levels drift in time while the
  # compensation keeps its own (docs/adaptive.md). shape: warmup (default, s = 1 - exp(-t/tau)) or sine
  # (s = sin(2 pi t/tau)); tau (s, > 0): time constant or period; factors Fs, Fc, b (default 1 each): each
  # level is p0 (1 + (k - 1) s(t)); or shape: table with file: a CSV of t and the measured levels Fs, Fc, b
  # (interpolated). Validation refuses a drift that makes Fs < Fc at some time. For example:
  # drift: {shape: warmup, tau: 30, Fs: 0.8, Fc: 0.8}

controller:
  # PD control on measured position and estimated velocity (2.12): uc = -n1 x1 - n2 xh.
  # n1: proportional gain, Nm/rad; > 0.
  n1: 0.4
  # n2: derivative gain, Nms/rad; > 0.
  n2: 0.02

observer:
  # Reduced-order observer (2.6)-(2.9).
  # L: observer gain, 1/s; > 0. With L > L_c of (3.13) the observer error e = x2 - xh tends to zero
  # (sections 3.2, 4.3-4.4); `fricobs critical-gain` computes L_c (73.0 for these values).
  L: 74
  # b: optional, the observer model's viscous coefficient, Nms/rad; >= 0. It enters b4 = (L J + b +
  # n2)/J of (3.2), the error dynamics (3.6) and L_c (3.13). Default: friction.b, or the mean of the
  # positive and negative b for asymmetric friction. Written out here with its default value.
  b: 0.0809

compensation:
  # r: scale of the model-based friction compensation (5.1)/(5.7), dimensionless; >= 0. Optional,
  # default 1. r = 1 exact compensation, r < 1 under-compensation (an equilibrium set appears,
  # (5.8)-(5.10)), r > 1 over-compensation, r = 0 no compensation.
  r: 1.0
  # model (optional; absent: the plant's own friction parameters above, the thesis's loop): the
  # friction model the compensation uses, for a plant whose friction has drifted from it. Symmetric
  # keys Fs: (Nm), Fc: (Nm), vs: (rad/s), required, and beta: (-, default 1) and b: (Nms/rad,
  # accepted, unused by the rules), or positive: and negative: sets of those keys, checked like the
  # friction section's (Fs >= Fc > 0). The compensation (3.1)/(4.2)/(4.52) is then r times this
  # model's curve while the plant keeps its own; the loop runs on the composed blocks, same states.
  # Not with treatment: event (unless sampling: is given). For example:
  # model: {Fs: 0.5, Fc: 0.36, vs: 0.0753}
  # adapt (optional; absent: fixed levels): adaptive compensation, factors theta.Fs, theta.Fc on the
  # compensation's levels estimated on line by a gradient law from y, xh and uc (docs/adaptive.md); adds
  # the states eh, theta.Fs, theta.Fc after the controller's. {} takes the defaults: gain (1/(Nm rad);
  # default from the rule of docs/adaptive.md), gain_Fs, gain_Fc, bandwidth (1/s, default 5 L), lower
  # (0.5), upper (1), dead_zone (rad/s, 0), leakage (1/s, 0). For example:
  # adapt: {}

simulation:
  # t_end: end time of the simulation, s; > 0 and finite. Optional, default 20.
  t_end: 20
  # x0: initial state x_b(0) = [x1, x2, xh] (rad, rad/s, rad/s): exactly three finite numbers.
  # Optional, default [0, 0, 0]. Figure 4.13: [1, 0, 0].
  x0: [1.0, 0.0, 0.0]
  # rtol, atol: relative and absolute integration tolerances, each strictly between 0 and 1.
  # Optional, defaults 1e-10 and 1e-12 (the thesis integrates with TOL = 1e-12, section 3.6).
  rtol: 1.0e-10
  atol: 1.0e-12
  # method: integrator. auto (default) picks by model, stiffness and tolerance: dopri5 (explicit
  # Dormand-Prince 5(4): the non-smooth model, sampled-data runs), dop853 (explicit Dormand-Prince
  # 8(5,3): where the smooth model is integrated as log|e|, at rtol <= 1e-9) or radau5 (implicit
  # Radau IIA order 5, for the stiff smooth model with large eps).
  method: auto
  # coordinates: state in which the equations are integrated. error (default) uses [x1, x2, e]
  # with e = x2 - xh (3.6), which keeps e = 0 exactly invariant and follows tiny |e| without
  # cancellation; estimate uses the thesis's [x1, x2, xh] of (3.2)/(4.4). x0 is always [x1, x2, xh].
  coordinates: error
  # output_dt: optional output sampling interval, s; > 0. Omitted or null: every accepted step.
  output_dt: null
  # max_steps: step budget of the integrator, a positive integer; a run that needs more steps
  # fails (exit code 1). Optional; null (default): 2000 per second of t_end, at least 5000000.
  max_steps: null
  # error_accuracy: relative | absolute (default relative). Only matters where the engine
  # integrates w = log|e| (smooth model, r = 1, one viscous coefficient, e(0) != 0):
  # relative gives log|e| the tolerances, so e keeps a relative accuracy of about atol however
  # small it gets (it reaches 1e-35000 in figure 3.3's case); absolute gives e the tolerances
  # atol + rtol |e| like every other state (2-5x fewer steps; e below atol is not tracked).
  # max_output_mb: 1024    # refuse, before the run, an output above this many MB (default 1024)
  error_accuracy: relative

# >>> asymmetric alternative: Table 2.1's positive and negative columns (thesis figure 5.10 and
# chapter 6). Replace the whole friction: section above with this block; observer.b = 0.0809 above
# is the mean of the two sides' b, its default for asymmetric friction. L_c+ = 94.4 and
# L_c- = 55.1, so L_c = 94.4: use L = 95, e.g. --set observer.L=95.
# friction:
#   model: nonsmooth
#   treatment: event
#   positive: {Fs: 0.5735, Fc: 0.3990, vs: 0.0688, b: 0.0828, beta: 1}
#   negative: {Fs: 0.5123, Fc: 0.3887, vs: 0.0817, b: 0.0790, beta: 1}
# <<<

# >>> smooth alternative: the smooth model (3.1) of chapter 3 with the average friction of Table
# 2.1 (symmetric only). Replace the whole friction: section above with this block; figure 3.10
# uses eps = 1e6, L = 73.5 and x0 = [0.092, 0.073, 0.030].
# friction:
#   model: smooth
#   eps: 1.0e6
#   Fs: 0.5429
#   Fc: 0.3939
#   vs: 0.0753
#   b: 0.0809
#   beta: 1
# <<<

# >>> sampled-data alternative (chapter 6's digital controller, docs/model.md, 'The sampled-data loop'): add this
# section to run controller, observer and compensation at `rate` and the plant alone in between,
# with the torque held. Without it the loop is continuous (as above).
# sampling:
#   rate: 1000            # sample rate, Hz (required)
#   observer: zoh         # zoh: exact discretization with y held | euler: explicit Euler
#   quantization: 3.835e-5  # encoder resolution, rad per count at the link (0: none)
#   noise: 0.0            # measurement noise standard deviation, rad
#   seed: 0               # seed of the noise (numpy default_rng)
#   delay: 0              # computational delay: 0 or 1 sample
#   u_max: 2.0            # torque saturation, Nm (omit: none)
# <<<

# >>> actuator alternative (a block beyond the thesis): a first-order lag between the commanded
# torque u and the torque ua on the link, ua' = (u - ua) / tau, adding the state ua (Nm): x0 then
# lists [x1, x2, xh, ua] (omitted: all 0). Runs with smooth friction or the switch treatment.
# actuator:
#   tau: 0.005            # torque time constant, s; > 0
# <<<

# >>> further-research blocks (thesis section 6.2, docs/further.md); they combine freely, and the
# initial state lists the states of the blocks chosen, in the order [x1, x2, z, xh1, xh, q] (omitted:
# all 0). Commands that need the thesis's loop (critical-gain's bound (3.13), equilibrium-set,
# lyapunov-regions) say so; simulate, sweep, plot and stability run every loop.
#
# LuGre friction (dynamic; the Stribeck curve above is its steady state), adding the bristle state z:
#   z' = x2 - sigma0 |x2| z / g(x2),   f = sigma0 z + sigma1 z' + b x2
# friction:
#   model: lugre
#   sigma0: 1.0e4         # bristle stiffness, Nm/rad; > 0
#   sigma1: 0.0           # bristle damping, Nms/rad; >= 0 (default 0)
#   Fs: 0.5429            # ... and Fc, vs, b, beta (or positive:/negative:) as above; no eps, treatment, eta
# compensation:
#   law: nonsmooth        # the static compensation of a LuGre plant: nonsmooth (4.2, default) | smooth (3.1)
#   eps: 1.0e4            # atan steepness of law: smooth (required there, not allowed otherwise)
#
# Full-order (Luenberger) observer instead of the reduced one, adding the position estimate xh1:
#   xh1' = xh + l1 (x1 - xh1),   xh' = (uc - b xh) / J + l2 (x1 - xh1)
# observer:
#   kind: full            # reduced (default, gain L) | full (gains l1, l2; no L)
#   l1: 150.0             # 1/s; > 0
#   l2: 5625.0            # 1/s^2; > 0
#
# Integral action, adding q (q' = x1, uc = -n1 x1 - n2 xh - ni q); giving ni (also 0) adds q:
# controller:
#   ni: 0.5               # integral gain, Nm/(rad s); >= 0
# <<<
#
# >>> arm alternative (several joints, every block per joint): the plant is a planar serial chain or a
# URDF robot; the state is [x1.<joint> ..., x2.<joint> ..., xh.<joint> ...] (all positions, then all
# velocities, then all estimates), x0 in that order. Examples: configs/arm/.
# plant:
#   kind: chain           # link (default: the thesis's link, J) | chain | urdf
#   gravity: 9.81         # m/s^2, >= 0, along the plane's negative vertical axis (chain default 0)
#   links:                # from the base: joint i turns link i; joint i+1 sits at link i's end
#     - {name: shoulder, m: 0.5, l: 0.30, lc: 0.15, I: 0.004}   # kg, m, m (centre of mass), kg m^2
#     - {name: elbow, m: 0.3, l: 0.25, lc: 0.12, I: 0.0015}
# plant:                  # or a URDF robot, read with pinocchio (pip install 'fricobs[urdf]'):
#   kind: urdf
#   file: six-axis.urdf   # relative to this config file
#   joints: [base_yaw, shoulder]   # the joints to actuate (default: every revolute, continuous, prismatic)
#   locked: {elbow: 0.3}  # where the others are held (default 0)
#   gravity: 9.81         # m/s^2 along -z of the base (default 9.81)
# controller:
#   q_ref: [0.5, -0.3]    # set point per joint (or one number for all; default 0): uc = -n1 (x1 - q_ref) - n2 xh
#   gravity: true         # model-based gravity compensation: u adds g(x1) (default false)
# observer:
#   L: 80
#   joints: {elbow: {L: 150}}   # per-joint values override the section's (friction:, controller:,
#                               # observer:, compensation: alike; --set observer.joints.elbow.L=150)
# <<<
