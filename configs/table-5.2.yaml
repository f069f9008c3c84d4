# Thesis section 5.1, figure 5.2 (branch I) and Table 5.2, first row: the smooth loop (5.1) with
# eps = 1e4, n1 = 0.4, n2 = 0.02, L = 73.5 and the average friction parameters of Table 2.1.
#   fricobs continue configs/table-5.2.yaml                         # Hopf r_b -> fold r_Fold -> stable cycles
#   fricobs continue configs/table-5.2.yaml --set controller.n2=0.2   # third row
#   fricobs continue configs/table-5.2.yaml --set friction.eps=1e6    # second row (branch II)
# Thesis: r_b = 1.05282, r_Fold = 1.000612 (n2 = 0.02); 1.14708, 1.001637 (n2 = 0.2);
# eps = 1e6: 1.05279, 1.000033 and 1.14699, 1.000086.
plant: {J: 0.026}
friction: {model: smooth, eps: 1.0e4, Fs: 0.5429, Fc: 0.3939, vs: 0.0753, b: 0.0809, beta: 1}
controller: {n1: 0.4, n2: 0.02}
observer: {L: 73.5}
compensation: {r: 1.0}
# used by --from simulation only: r = 1.01 settles on the stable cycle of figure 5.4 (top) from here
simulation: {t_end: 60, x0: [0.05, 0.0, 0.0], rtol: 1.0e-10, atol: 1.0e-12, method: radau5, coordinates: estimate}
