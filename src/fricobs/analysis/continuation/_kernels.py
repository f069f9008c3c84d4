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
