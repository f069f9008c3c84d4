# A two-link arm in the horizontal plane (a SCARA's first two axes): the thesis's friction, a PD with a
# reduced-order observer and exact compensation at each joint. Both joints start off their set points and
# settle on them: the thesis's "settle" verdict, per joint and for the arm. The observer gains are chosen
# so that the observer error decays near rest at every elbow angle: the one-link rule (3.13),
# L > ((Fs - Fc)/vs - b)/J, applied joint by joint with J = M_ii (L > 86 and L > 330) is not enough, because
# the joints' errors couple through M^-1: near rest e' = -(diag(L) - M^-1 diag((Fs - Fc)/vs - b)) e, whose
# eigenvalues stay left of -68/s for L = 300 and 1500 (the elbow feels an inertia of only 0.0019 kg m^2
# when the shoulder moves freely, at the stretched arm). Below that the design guarantees nothing: from this
# start the arm misses its set point with L = 120 and 400 (by 40 s at rest 3 mrad off it), and settles with
# L = 120 and 1500. Try it:
#   fricobs simulate configs/arm/two-link.yaml --set observer.L=120 --set observer.joints.elbow.L=400
# Run: fricobs simulate configs/arm/two-link.yaml --plot
plant:
  kind: chain
  links:
    - {name: shoulder, m: 0.5, l: 0.30, lc: 0.15, I: 0.004}
    - {name: elbow, m: 0.3, l: 0.25, lc: 0.12, I: 0.0015}
friction: {model: nonsmooth, treatment: switch, eta: 1.0e-9,
           Fs: 0.5429, Fc: 0.3939, vs: 0.0753, b: 0.0809, beta: 1}
controller: {n1: 2.0, n2: 0.3, q_ref: [0.5, -0.3], joints: {elbow: {n1: 0.4, n2: 0.04}}}
observer: {L: 300, joints: {elbow: {L: 1500}}}
compensation: {r: 1.0}
simulation: {t_end: 20, x0: [1.0, 0.4, 0.0, 0.0, 0.0, 0.0], rtol: 1.0e-10, atol: 1.0e-12}
