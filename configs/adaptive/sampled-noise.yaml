# The robustness question: the loop of figure 4.13 on a 1 kHz digital controller with an encoder of 1e-4 rad
# per count and 2e-5 rad of noise, constant friction and exact compensation, over 1000 s: does the adaptation
# (compensation.adapt) let its estimates drift, and which safeguard (dead zone, leakage, bandwidth) stops it?
#   fricobs simulate configs/adaptive/sampled-noise.yaml --set compensation.adapt={dead_zone: 0.03}
plant: {J: 0.026}
friction: {model: nonsmooth, treatment: switch, eta: 1.0e-9, Fs: 0.5429, Fc: 0.3939, vs: 0.0753, b: 0.0809,
           beta: 1}
controller: {n1: 0.4, n2: 0.02}
observer: {L: 74}
compensation: {r: 1.0, adapt: {}}
sampling: {rate: 1000, quantization: 1.0e-4, noise: 2.0e-5, seed: 1}
simulation: {t_end: 1000, x0: [1.0, 0.0, 0.0], output_dt: 0.01}
