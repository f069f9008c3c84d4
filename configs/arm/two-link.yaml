# A two-link arm in the horizontal plane (a SCARA's first two axes): the thesis's friction, a PD with a
# reduced-order observer and exact compensation at each joint. Both joints start off their set points and
# settle on them: the thesis's "settle" verdict, per joint and for the arm. The observer gains follow the
# one-link rule (3.13), L > ((Fs - Fc)/vs - b)/J, with J the smallest inertia a joint feels when the other
# joint moves freely, 1/(M^-1)_ii, at its smallest over the elbow angles (the stretched arm): 0.022 kg m^2
# for the shoulder (L > 86) but only 0.0019 for the elbow (L > 1020), three times less than its
# mass-matrix diagonal M_22 = 0.0058 (L > 330). With the elbow's L = 400 the arm stops off its set point:
#   fricobs simulate configs/arm/two-link.yaml --set observer.joints.elbow.L=400
# Run: fricobs simulate configs/arm/two-link.yaml --plot
plant:
  kind: chain
  links:
    - {name: shoulder, m: 0.5, l: 0.30, lc: 0.15, I: 0.004}
    - {name: elbow, m: 0.3, l: 0.25, lc: 0.12, I: 0.0015}
friction: {model: nonsmooth, treatment: switch, eta: 1.0e-9,
           Fs: 0.5429, Fc: 0.3939, vs: 0.0753, b: 0.0809, beta: 1}
controller: {n1: 2.0, n2: 0.3, q_ref: [0.5, -0.3], joints: {elbow: {n1: 0.4, n2: 0.04}}}
observer: {L: 120, joints: {elbow: {L: 1500}}}
compensation: {r: 1.0}
simulation: {t_end: 20, x0: [1.0, 0.4, 0.0, 0.0, 0.0, 0.0], rtol: 1.0e-10, atol: 1.0e-12}
