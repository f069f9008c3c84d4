"""Compiled inner loops of the collocation method and of the variational integration.

Everything here calls the model through the kernel contract of
:mod:`fricobs.model.kernels` (``rhs`` and ``jacobian`` with a model code), so any
model the integrators can run can also be continued; there is no second copy of
the vector field.

Layout of a periodic collocation solution (AUTO's, Doedel's lecture notes,
section "Orthogonal collocation"): ``N`` mesh intervals in the scaled time
``tau`` in [0, 1], each carrying a polynomial of degree ``m`` given by its values
at ``m + 1`` equally spaced points; neighbouring intervals share their end point
and the last point of the last interval is the first point of the first
(periodicity). ``Y`` holds the ``P = N m`` distinct points, row ``j m + i`` being
point ``i`` of interval ``j``.
"""

from __future__ import annotations

import numpy as np

from ..._jit import jit
from ...integrate.common import lu_factor, lu_solve
from ...model.kernels import jacobian, rhs


@jit
def point(j, i, m, npts):
    """Row of ``Y`` holding point ``i`` (0..m) of interval ``j`` (periodic wrap)."""
    g = j * m + i
    return g - npts if g >= npts else g


@jit
def assemble(Y, h, T, p, p_plus, p_minus, dp, model, Lz, Dz, res, vals):
    """Residual and Jacobian values of the collocation equations.

    For interval ``j`` of width ``h_j`` and Gauss node ``z_k`` the equations are
    ``sum_i Dz[k, i] Y_ji - h_j T f(sum_i Lz[k, i] Y_ji, p) = 0`` (the ODE
    ``y' = T f(y)`` in the scaled time, multiplied by ``h_j``). ``vals`` receives,
    per equation row, the ``(m + 1) n`` partials with respect to the interval's
    points, then the partial w.r.t. ``T``, then w.r.t. the continuation
    parameter (central difference of the field between ``p_plus`` and
    ``p_minus``, ``2 dp`` apart: exact for fields linear in it, such as ``r``).
    """
    npts, n = Y.shape
    N = h.shape[0]
    m = Lz.shape[0]
    y = np.empty(n)
    f = np.empty(n)
    fp = np.empty(n)
    fm = np.empty(n)
    A = np.empty((n, n))
    width = (m + 1) * n + 2
    for j in range(N):
        hj = h[j]
        for k in range(m):
            for c in range(n):
                acc = 0.0
                for i in range(m + 1):
                    acc += Lz[k, i] * Y[point(j, i, m, npts), c]
                y[c] = acc
            rhs(0.0, y, p, model, 0.0, f)
            jacobian(0.0, y, p, model, 0.0, A)
            rhs(0.0, y, p_plus, model, 0.0, fp)
            rhs(0.0, y, p_minus, model, 0.0, fm)
            for c in range(n):
                row = (j * m + k) * n + c
                acc = 0.0
                for i in range(m + 1):
                    acc += Dz[k, i] * Y[point(j, i, m, npts), c]
                res[row] = acc - hj * T * f[c]
                base = row * width
                for i in range(m + 1):
                    for d in range(n):
                        v = -hj * T * A[c, d] * Lz[k, i]
                        if c == d:
                            v += Dz[k, i]
                        vals[base + i * n + d] = v
                vals[base + (m + 1) * n] = -hj * f[c]
                vals[base + (m + 1) * n + 1] = -hj * T * (fp[c] - fm[c]) / (2.0 * dp)


@jit
def evaluate(Y, tau_mesh, m, basis_nodes, t_eval, out):
    """Values of the piecewise polynomial at the scaled times ``t_eval`` (in [0, 1])."""
    npts, n = Y.shape
    N = tau_mesh.shape[0] - 1
    j = 0
    for q in range(t_eval.shape[0]):
        t = t_eval[q]
        # intervals are searched forward from the last one (t_eval is usually sorted)
        if t < tau_mesh[j]:
            j = 0
        while j < N - 1 and t > tau_mesh[j + 1]:
            j += 1
        s = (t - tau_mesh[j]) / (tau_mesh[j + 1] - tau_mesh[j])
        for c in range(n):
            out[q, c] = 0.0
        for i in range(m + 1):
            w = 1.0
            for l in range(m + 1):
                if l != i:
                    w *= (s - basis_nodes[l]) / (basis_nodes[i] - basis_nodes[l])
            g = point(j, i, m, npts)
            for c in range(n):
                out[q, c] += w * Y[g, c]


@jit
def monodromy(Y, h, T, p, model, Lr, a_radau, b_radau, substeps, out):
    """Monodromy matrix of ``Phi' = T A(tau) Phi`` along the collocation orbit.

    Radau IIA with three stages (order 5, L-stable) on ``substeps`` equal
    sub-steps of every mesh interval; ``A`` is the model's Jacobian at the
    collocation polynomial, evaluated at the stage points (``Lr``: Lagrange
    weights of the interval's points at those points, per sub-step and stage).
    L-stability matters here: the loop's fast mode (``lambda_3`` of Table 5.1,
    -1.3e5 to -1.3e7 1/s) must give a multiplier near 0, where Gauss
    collocation's own stability function tends to 1 in modulus.
    """
    npts, n = Y.shape
    N = h.shape[0]
    m = Lr.shape[2] - 1
    s = a_radau.shape[0]
    y = np.empty(n)
    A = np.empty((s, n, n))
    M = np.zeros((s * n, s * n))
    rhs_ = np.zeros((s * n, n))
    piv = np.empty(s * n, np.int64)
    bcol = np.empty(s * n)
    K = np.empty((s * n, n))
    Phi = np.eye(n)
    for j in range(N):
        hs = h[j] / substeps
        for q in range(substeps):
            for st in range(s):
                for c in range(n):
                    acc = 0.0
                    for i in range(m + 1):
                        acc += Lr[q, st, i] * Y[point(j, i, m, npts), c]
                    y[c] = acc
                jacobian(0.0, y, p, model, 0.0, A[st])
                for a in range(n):
                    for b in range(n):
                        A[st, a, b] *= T
            # stage equations K_st = A_st (Phi + hs sum_l a[st, l] K_l)
            for st in range(s):
                for l in range(s):
                    for a in range(n):
                        for b in range(n):
                            M[st * n + a, l * n + b] = -hs * a_radau[st, l] * A[st, a, b]
                for a in range(n):
                    M[st * n + a, st * n + a] += 1.0
                    for col in range(n):
                        acc = 0.0
                        for b in range(n):
                            acc += A[st, a, b] * Phi[b, col]
                        rhs_[st * n + a, col] = acc
            # LU with partial pivoting (no LAPACK: the compiled code needs no BLAS, see fricobs._jit)
            if not lu_factor(M, piv):
                for a in range(n):
                    for b in range(n):
                        out[a, b] = np.nan
                return
            for c in range(n):
                for r in range(s * n):
                    bcol[r] = rhs_[r, c]
                lu_solve(M, piv, bcol)
                for r in range(s * n):
                    K[r, c] = bcol[r]
            for st in range(s):
                for a in range(n):
                    for col in range(n):
                        Phi[a, col] += hs * b_radau[st] * K[st * n + a, col]
    out[:, :] = Phi


@jit
def condense(vals, N, m, n, lu, piv, W, V, mono):
    """Condense the collocation Jacobian interval by interval (AUTO's local elimination); returns False if singular.

    Interval ``j``'s ``m n`` equations couple its left mesh point ``x_j``, its
    ``m - 1`` interior points, its right mesh point ``x_{j+1}`` and ``z = (T,
    value)``. The block ``K_j`` of the interior and right points is the stage
    system of one implicit Runge-Kutta (Gauss collocation) step, nonsingular for
    the A-stable method; it is factored (``lu``, ``piv``) and ``W_j = K_j^-1
    L_left``, ``V_j = K_j^-1 L_z`` are stored, so that ``[interior; x_{j+1}] =
    K_j^-1 b_j - W_j x_j - V_j z``. ``mono`` receives the product of the step maps
    ``x_j -> x_{j+1}`` (``-W_j``'s last ``n`` rows): the monodromy matrix of the
    discretised variational equation, whose eigenvalues are the Floquet
    multipliers at no extra integration (Doedel's lecture notes).
    """
    width = (m + 1) * n + 2
    q = m * n
    col = np.empty(q)
    tmp = np.empty((n, n))
    for a in range(n):
        for b in range(n):
            mono[a, b] = 1.0 if a == b else 0.0
    for j in range(N):
        K = lu[j]
        for r in range(q):
            base = (j * q + r) * width
            for c in range(q):
                K[r, c] = vals[base + n + c]
        if not lu_factor(K, piv[j]):
            return False
        for d in range(n + 2):
            off = d if d < n else (m + 1) * n + d - n
            for r in range(q):
                col[r] = vals[(j * q + r) * width + off]
            lu_solve(K, piv[j], col)
            for r in range(q):
                if d < n:
                    W[j, r, d] = col[r]
                else:
                    V[j, r, d - n] = col[r]
        for a in range(n):
            for b in range(n):
                acc = 0.0
                for e in range(n):
                    acc -= W[j, q - n + a, e] * mono[e, b]
                tmp[a, b] = acc
        for a in range(n):
            for b in range(n):
                mono[a, b] = tmp[a, b]
    return True


@jit
def condensed_solve(lu, piv, W, V, b, D, bd, N, m, n, x):
    """Solve the bordered collocation system factored by :func:`condense`; returns False if singular.

    ``b``: right-hand side of the ``N m n`` collocation equations; ``D`` (2 rows
    over all unknowns) and ``bd``: the two linear conditions. Every mesh point is
    carried forward as an affine function ``x_j = A x_0 + B z + c`` of the first
    mesh point and ``z = (T, value)``, the two conditions accumulate along the way,
    and periodicity ``x_N = x_0`` closes an ``(n + 2)``-square system; then the
    points are recovered interval by interval. ``x`` receives all unknowns.
    """
    q = m * n
    k = 2
    pn = N * m * n
    A = np.zeros((n, n))
    B = np.zeros((n, k))
    c = np.zeros(n)
    for a in range(n):
        A[a, a] = 1.0
    Dx = np.zeros((k, n))
    Dz = np.zeros((k, k))
    Dc = np.zeros(k)
    for r in range(k):
        for e in range(k):
            Dz[r, e] = D[r, pn + e]
    wloc = np.empty((N, q))
    uA = np.empty((q, n))
    uB = np.empty((q, k))
    uc = np.empty(q)
    for j in range(N):
        w = wloc[j]
        for r in range(q):
            w[r] = b[j * q + r]
        lu_solve(lu[j], piv[j], w)
        left = j * m * n
        for r in range(k):
            for a in range(n):
                dc = D[r, left + a]
                if dc != 0.0:
                    for e in range(n):
                        Dx[r, e] += dc * A[a, e]
                    for e in range(k):
                        Dz[r, e] += dc * B[a, e]
                    Dc[r] += dc * c[a]
        for rr in range(q):
            acc = w[rr]
            for a in range(n):
                acc -= W[j, rr, a] * c[a]
            uc[rr] = acc
            for e in range(n):
                acc = 0.0
                for a in range(n):
                    acc -= W[j, rr, a] * A[a, e]
                uA[rr, e] = acc
            for e in range(k):
                acc = -V[j, rr, e]
                for a in range(n):
                    acc -= W[j, rr, a] * B[a, e]
                uB[rr, e] = acc
        for rr in range(q - n):
            idx = left + n + rr
            for r in range(k):
                dc = D[r, idx]
                if dc != 0.0:
                    for e in range(n):
                        Dx[r, e] += dc * uA[rr, e]
                    for e in range(k):
                        Dz[r, e] += dc * uB[rr, e]
                    Dc[r] += dc * uc[rr]
        for a in range(n):
            for e in range(n):
                A[a, e] = uA[q - n + a, e]
            for e in range(k):
                B[a, e] = uB[q - n + a, e]
            c[a] = uc[q - n + a]
    S = np.zeros((n + k, n + k))
    rhs = np.empty(n + k)
    for a in range(n):
        for e in range(n):
            S[a, e] = A[a, e] - (1.0 if a == e else 0.0)
        for e in range(k):
            S[a, n + e] = B[a, e]
        rhs[a] = -c[a]
    for r in range(k):
        for e in range(n):
            S[n + r, e] = Dx[r, e]
        for e in range(k):
            S[n + r, n + e] = Dz[r, e]
        rhs[n + r] = bd[r] - Dc[r]
    spiv = np.empty(n + k, np.int64)
    if not lu_factor(S, spiv):
        return False
    lu_solve(S, spiv, rhs)
    xj = np.empty(n)
    for a in range(n):
        xj[a] = rhs[a]
    for e in range(k):
        x[pn + e] = rhs[n + e]
    for j in range(N):
        left = j * m * n
        for a in range(n):
            x[left + a] = xj[a]
        w = wloc[j]
        for rr in range(q):
            acc = w[rr]
            for a in range(n):
                acc -= W[j, rr, a] * xj[a]
            for e in range(k):
                acc -= V[j, rr, e] * rhs[n + e]
            uc[rr] = acc
        for rr in range(q - n):
            x[left + n + rr] = uc[rr]
        for a in range(n):
            xj[a] = uc[q - n + a]
    return True
