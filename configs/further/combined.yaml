# Every further-research block at once (docs/further.md): LuGre friction (state z),
# a full-order observer (state xh1) and integral action (state q), with the static compensation (4.2).
# States: [x1, x2, z, xh1, xh, q]. Add a sampling: section (or --set sampling.rate=1000) for the digital loop.
plant: {J: 0.026}
friction: {model: lugre, sigma0: 1.0e4, Fs: 0.5429, Fc: 0.3939, vs: 0.0753, b: 0.0809}
controller: {n1: 0.4, n2: 0.02, ni: 0.1}
observer: {kind: full, l1: 148, l2: 10952}
compensation: {r: 0.9}
simulation: {t_end: 20, x0: [1.0, 0, 0, 0, 0, 0]}
