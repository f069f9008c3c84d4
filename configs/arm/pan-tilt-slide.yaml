# A URDF robot (pan-tilt-slide.urdf, written for fricobs): a pan and a tilt joint and a prismatic slide
# (units m, m/s, N), gravity along -z, compensated by the controller's model; smooth friction (3.1) at every
# joint, the slide's a linear guide's (N, N s/m). Needs the optional extra: pip install -e '.[urdf]'.
# Run: fricobs simulate configs/arm/pan-tilt-slide.yaml --plot
plant: {kind: urdf, file: pan-tilt-slide.urdf}
friction: {model: smooth, eps: 1.0e3, Fs: 0.30, Fc: 0.20, vs: 0.05, b: 0.05, beta: 1,
           joints: {slide: {Fs: 2.0, Fc: 1.5, vs: 0.01, b: 2.0}}}
controller: {n1: 5.0, n2: 0.3, gravity: true, q_ref: [0.5, 0.3, 0.05], joints: {slide: {n1: 200.0, n2: 20.0}}}
observer: {L: 100, joints: {slide: {L: 300}}}
compensation: {r: 1.0}
simulation: {t_end: 10, x0: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0], rtol: 1.0e-8, atol: 1.0e-10}
