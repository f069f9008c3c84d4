# A three-link arm in a vertical plane under gravity, with model-based gravity compensation
# (controller.gravity: true) and under-compensated friction (r = 0.8 at every joint): the joints come to rest
# off their set points, inside the band the missing compensation leaves (the thesis's "sticks with a
# steady-state error", chapter 5, now on a coupled arm).
# Run: fricobs simulate configs/arm/three-link-vertical.yaml --plot
plant:
  kind: chain
  gravity: 9.81
  links:
    - {name: shoulder, m: 1.0, l: 0.35, lc: 0.17, I: 0.010}
    - {name: elbow, m: 0.6, l: 0.30, lc: 0.15, I: 0.0045}
    - {name: wrist, m: 0.2, l: 0.10, lc: 0.05, I: 0.0002}
friction: {model: nonsmooth, treatment: switch, eta: 1.0e-9,
           Fs: 0.5429, Fc: 0.3939, vs: 0.0753, b: 0.0809, beta: 1,
           joints: {wrist: {Fs: 0.10, Fc: 0.07, vs: 0.05, b: 0.01}}}
controller: {n1: 4.0, n2: 0.2, gravity: true, q_ref: [1.2, -0.6, 0.3], joints: {wrist: {n1: 1.0, n2: 0.03}}}
observer: {L: 120, joints: {wrist: {L: 400}}}
compensation: {r: 0.8}
simulation: {t_end: 20, x0: [0.8, -0.2, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0], rtol: 1.0e-10, atol: 1.0e-12}
