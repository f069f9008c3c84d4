# Further research 4 (a practitioner's question): integral action instead of (or with) compensation. It
# removes the steady-state error of under-compensation, but with stiction it is known to hunt. Table 2.1's
# average friction with the switch model (the thesis's loop of figure 4.13, L = 74) and integral gains ni;
# the study adds the PD loop beside each point and the same with a LuGre plant (sigma0 = 1e4).
# Run the study:   python -m fricobs.studies.further --out results/further --only integral
# or this sweep:   fricobs sweep configs/further/integral.yaml -o results/integral-sweep.h5
plant: {J: 0.026}
friction: {model: nonsmooth, treatment: switch, eta: 1.0e-9, Fs: 0.5429, Fc: 0.3939, vs: 0.0753, b: 0.0809, beta: 1}
controller: {n1: 0.4, n2: 0.02, ni: 0.1}
observer: {L: 74}
compensation: {r: 0.9}
simulation: {t_end: 300, x0: [1.0, 0.0, 0.0, 0.0], rtol: 1.0e-10, atol: 1.0e-12}
sweep:
  axes:
    compensation.r: [0.5, 0.9, 1.0]
    controller.ni: [0.02, 0.05, 0.1, 0.2, 0.5]
  tail: 150
