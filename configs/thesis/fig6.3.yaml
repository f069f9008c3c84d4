# Figure 6.3: "Experimental results for n1 = 0.4, n2 = 0.02, L = 10" compared with the limit cycle for
# r = 1.01 (figure 6.2). Asymmetric friction of Table 2.1, switch model.
# Virtual counterpart: the sampled-data loop (docs/model.md, 'The sampled-data loop') with the setup's encoder resolution
# 3.835e-5 rad (chapter 6), in the `sampling:` section below.
# Unstated, chosen here: sample rate 1 kHz (the thesis gives none; dSPACE board), zoh observer, no noise.
# t_end = 150 s. Run: fricobs simulate configs/thesis/fig6.3.yaml
plant: {J: 0.026}
friction:
  model: nonsmooth
  treatment: switch
  eta: 1.0e-9
  positive: {Fs: 0.5735, Fc: 0.3990, vs: 0.0688, b: 0.0828, beta: 1}
  negative: {Fs: 0.5123, Fc: 0.3887, vs: 0.0817, b: 0.0790, beta: 1}
controller: {n1: 0.4, n2: 0.02}
observer: {L: 10}
compensation: {r: 1.01}
simulation: {t_end: 150, x0: [0.001, 0.001, 0.002], rtol: 1.0e-10, atol: 1.0e-12}
sampling: {rate: 1000, observer: zoh, quantization: 3.835e-5}
