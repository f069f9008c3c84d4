# The two-link arm of two-link.yaml with the thesis's smooth friction (3.1) at both joints (eps = 1e4 s/rad),
# for the analyses that linearise or collocate the loop: its set point's Hopf value of the common compensation
# scale r (fricobs stability), and the branch of limit cycles born there, through its fold, where the arm
# starts to hunt (fricobs continue). The common observer gain is above the arm's bound (fricobs critical-gain).
# Run: fricobs continue configs/arm/two-link-smooth.yaml
plant:
  kind: chain
  links:
    - {name: shoulder, m: 0.5, l: 0.30, lc: 0.15, I: 0.004}
    - {name: elbow, m: 0.3, l: 0.25, lc: 0.12, I: 0.0015}
friction: {model: smooth, eps: 1.0e4, Fs: 0.5429, Fc: 0.3939, vs: 0.0753, b: 0.0809}
controller: {n1: 2.0, n2: 0.3, q_ref: [0.5, -0.3], joints: {elbow: {n1: 0.4, n2: 0.04}}}
observer: {L: 1200}
compensation: {r: 1.0}
simulation: {t_end: 12, x0: [0.5001, -0.3001, 0, 0, 0, 0], rtol: 1.0e-10, atol: 1.0e-13, output_dt: 0.01}
