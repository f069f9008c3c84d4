# A six-axis URDF arm (six-axis.urdf, written for fricobs) under gravity with gravity compensation and smooth
# friction at every joint; the wrist joints have lighter friction and gains. The observer gains keep the
# observer error's dynamics near rest, e' = -(diag(L) - M^-1 diag((Fs - Fc)/vs - b)) e, stable at every
# position (the light wrist and flange need far larger gains than the one-link rule (3.13) with their own
# inertias suggests); the estimates start 0.05 rad/s off. Every joint settles on its set point with exact
# compensation (r = 1). It is also the six-joint case of bench/arm.py.
# Needs the optional extra: pip install -e '.[urdf]'. Run: fricobs simulate configs/arm/six-axis.yaml --plot
plant: {kind: urdf, file: six-axis.urdf}
friction: {model: smooth, eps: 1.0e3, Fs: 0.5429, Fc: 0.3939, vs: 0.0753, b: 0.0809, beta: 1,
           joints: {wrist_roll: {Fs: 0.1, Fc: 0.07, b: 0.01}, wrist_pitch: {Fs: 0.1, Fc: 0.07, b: 0.01},
                    flange: {Fs: 0.05, Fc: 0.035, b: 0.005}}}
controller: {n1: 20.0, n2: 2.0, gravity: true, q_ref: [0.3, 0.4, -0.5, 0.2, 0.3, -0.2],
             joints: {wrist_roll: {n1: 2.0, n2: 0.1}, wrist_pitch: {n1: 2.0, n2: 0.1}, flange: {n1: 0.5, n2: 0.02}}}
observer: {L: 300, joints: {elbow: {L: 600}, wrist_roll: {L: 2000}, wrist_pitch: {L: 2000},
                            flange: {L: 10000}}}
compensation: {r: 1.0}
simulation: {t_end: 20, rtol: 1.0e-8, atol: 1.0e-10,
             x0: [0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0.05, 0.05, 0.05, 0.05, 0.05, 0.05]}
