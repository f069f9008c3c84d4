# A two-link arm in the horizontal plane (a SCARA's first two axes): the thesis's friction, a PD with a
# reduced-order observer and exact compensation at each joint. Both joints start off their set points and
# settle on them: the thesis's "settle" verdict, per joint and for the arm. The observer gain is the design
# rule for several joints (fricobs critical-gain configs/arm/two-link.yaml): a common gain above
# L_c = 1083 1/s, the bound over every elbow angle; it is reached at the stretched arm, where the elbow
# feels an inertia of only 0.0019 kg m^2 when the shoulder moves freely. The one-link rule (3.13) applied
# joint by joint with the mass matrix's diagonal (L > 72 and L > 326) is not enough: with L = 120 and 400
# the arm misses its set point (by 40 s at rest 3 mrad off it). Try it:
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
observer: {L: 1200}
compensation: {r: 1.0}
simulation: {t_end: 20, x0: [1.0, 0.4, 0.0, 0.0, 0.0, 0.0], rtol: 1.0e-10, atol: 1.0e-12}
