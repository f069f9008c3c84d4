"""Implicit Radau IIA of order 5 (three stages, L-stable, stiffly accurate)
with simplified Newton iterations on the analytic Jacobian.

Algorithm after Hairer & Wanner, *Solving ODEs II*, section IV.8: the
collocation system is decoupled by the eigen-decomposition of ``A^-1`` into
one real and one complex linear system; the embedded error estimate is
filtered through the real iteration matrix; Gustafsson's predictive step
control. The constants below are derived from the Butcher matrix at import,
not copied.
"""

from __future__ import annotations

import numpy as np

from .._jit import jit
from ..model.kernels import error_weights, jacobian, rhs
from ..model.specialised import record_array, stage_rhs
from . import common as C
from .events import after_step, count

# ----------------------------------------------------------------- constants
_S6 = np.sqrt(6.0)
NODES = np.array([(4.0 - _S6) / 10.0, (4.0 + _S6) / 10.0, 1.0])
BUTCHER = np.array(
    [
        [(88 - 7 * _S6) / 360, (296 - 169 * _S6) / 1800, (-2 + 3 * _S6) / 225],
        [(296 + 169 * _S6) / 1800, (88 + 7 * _S6) / 360, (-2 - 3 * _S6) / 225],
        [(16 - _S6) / 36, (16 + _S6) / 36, 1 / 9],
    ]
)


def _derive():
    a_inv = np.linalg.inv(BUTCHER)
    w, v = np.linalg.eig(a_inv)
    ir = int(np.argmin(np.abs(w.imag)))
    ic = [i for i in range(3) if w[i].imag < 0][0]
    T = np.column_stack([v[:, ir].real, v[:, ic].real, v[:, ic].imag])
    TI = np.linalg.inv(T)
    lam = TI @ a_inv @ T  # [[gamma, 0, 0], [0, alpha, -beta], [0, beta, alpha]]
    gamma, alpha, beta = lam[0, 0], lam[1, 1], lam[2, 1]
    assert abs(lam[1, 2] + beta) < 1e-12 and abs(lam[0, 1]) < 1e-12
    # embedded order-3 formula with b_hat_0 = 1/gamma: sum b_hat_i c_i^(k-1) = 1/k - delta_k1/gamma
    vander = np.vstack([NODES**0, NODES, NODES**2])
    b_hat = np.linalg.solve(vander, np.array([1.0 - 1.0 / gamma, 0.5, 1.0 / 3.0]))
    E = gamma * (b_hat - BUTCHER[2]) @ a_inv
    # collocation polynomial: Z_i = sum_k Q_k c_i^k, k = 1..3
    P = np.linalg.inv(np.column_stack([NODES, NODES**2, NODES**3]))
    return T, TI, gamma, alpha, beta, E, P


T, TI, GAMMA, ALPHA, BETA, E, P = _derive()
NEWTON_MAXITER = 6
MIN_FACTOR, MAX_FACTOR = 0.2, 10.0


@jit
def _factor(jac, h, lu_r, piv_r, lu_c, piv_c, stats):
    n = jac.shape[0]
    mr = GAMMA / h
    mc = complex(ALPHA, BETA) / h
    for i in range(n):
        for j in range(n):
            lu_r[i, j] = -jac[i, j]
            lu_c[i, j] = -jac[i, j]
        lu_r[i, i] += mr
        lu_c[i, i] += mc
    stats[C.LUS] += 2
    return C.lu_factor(lu_r, piv_r) and C.lu_factor(lu_c, piv_c)


@jit
def _collocation_coef(y, Z, coef):
    """Monomial coefficients of the collocation polynomial over the step."""
    n = y.shape[0]
    for i in range(n):
        coef[0, i] = y[i]
        for k in range(3):
            coef[k + 1, i] = P[k, 0] * Z[0, i] + P[k, 1] * Z[1, i] + P[k, 2] * Z[2, i]


@jit
def _newton(t, y, h, Z, p, p_array, model, u, lu_r, piv_r, lu_c, piv_c, scale, tol, stats):
    """Simplified Newton iterations for the stage increments ``Z`` (in place).

    Returns ``(converged, iterations, rate)``.
    """
    n = y.shape[0]
    W = np.empty((3, n))
    for i in range(n):
        for k in range(3):
            W[k, i] = TI[k, 0] * Z[0, i] + TI[k, 1] * Z[1, i] + TI[k, 2] * Z[2, i]
    F = np.empty((3, n))
    ys = np.empty(n)
    fr_ = np.empty(n)
    fc_ = np.empty(n, dtype=np.complex128)
    dW = np.empty((3, n))
    mr = GAMMA / h
    mc = complex(ALPHA, BETA) / h
    dw_old = -1.0
    rate = -1.0
    for it in range(NEWTON_MAXITER):
        for k in range(3):
            for i in range(n):
                ys[i] = y[i] + Z[k, i]
            stage_rhs(t + NODES[k] * h, ys, p, p_array, model, u, F[k])
        stats[C.RHS] += 3
        for i in range(n):
            fr_[i] = TI[0, 0] * F[0, i] + TI[0, 1] * F[1, i] + TI[0, 2] * F[2, i] - mr * W[0, i]
            f1 = TI[1, 0] * F[0, i] + TI[1, 1] * F[1, i] + TI[1, 2] * F[2, i]
            f2 = TI[2, 0] * F[0, i] + TI[2, 1] * F[1, i] + TI[2, 2] * F[2, i]
            fc_[i] = complex(f1, f2) - mc * complex(W[1, i], W[2, i])
        if not (C.all_finite(fr_)):
            return False, it + 1, rate
        C.lu_solve(lu_r, piv_r, fr_)
        C.lu_solve(lu_c, piv_c, fc_)
        acc = 0.0
        for i in range(n):
            dW[0, i] = fr_[i]
            dW[1, i] = fc_[i].real
            dW[2, i] = fc_[i].imag
            for k in range(3):
                q = dW[k, i] / scale[i]
                acc += q * q
        dw = np.sqrt(acc / (3 * n))
        if dw_old > 0.0:
            rate = dw / dw_old
            if rate >= 1.0 or rate ** (NEWTON_MAXITER - it) / (1.0 - rate) * dw > tol:
                return False, it + 1, rate
        for i in range(n):
            for k in range(3):
                W[k, i] += dW[k, i]
        for i in range(n):
            for k in range(3):
                Z[k, i] = T[k, 0] * W[0, i] + T[k, 1] * W[1, i] + T[k, 2] * W[2, i]
        if dw == 0.0 or (rate > 0.0 and rate / (1.0 - rate) * dw < tol):
            return True, it + 1, rate
        dw_old = dw
    return False, NEWTON_MAXITER, rate


@jit
def integrate_in(y0, t0, t1, h, p, model, u, rtol, atol, max_steps, dt_out, t_grid0,
                 ev_kinds, ev_signs, ts, ys, nout, stats, prog, t_offset):
    """Integrate from ``(t0, y0)`` to ``t1`` or the first event (Radau IIA, order 5, with the analytic
    Jacobian; the contract of :mod:`fricobs.integrate`)."""
    n = y0.shape[0]
    y = y0.copy()
    t = t0
    f0 = np.empty(n)
    jac = np.empty((n, n))
    lu_r = np.empty((n, n))
    lu_c = np.empty((n, n), dtype=np.complex128)
    piv_r = np.empty(n, dtype=np.int64)
    piv_c = np.empty(n, dtype=np.int64)
    Z = np.zeros((3, n))
    y_new = np.empty(n)
    err = np.empty(n)
    ytmp = np.empty(n)
    scale = np.empty(n)
    coef = np.empty((4, n))
    coef_prev = np.empty((4, n))
    have_prev = False
    ybuf = np.empty(n)
    g_new = np.empty(max(count(ev_kinds), 1))
    eps_mach = np.finfo(np.float64).eps
    tol = max(10.0 * eps_mach / rtol, min(0.03, rtol**0.5))
    p_array = record_array(p)
    rhs(t, y, p, model, u, f0)
    stats[C.RHS] += 1
    span = t1 - t0
    if h <= 0.0:
        # Hairer's heuristic with the order of the method
        error_weights(y, y, rtol, atol, scale, model, p)
        d0 = C.rms_norm(y, scale)
        d1 = C.rms_norm(f0, scale)
        h0 = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1
        h = min(h0, span)
    h = min(h, span)
    jacobian(t, y, p, model, u, jac)
    stats[C.JACS] += 1
    jac_current = True
    lu_valid = False
    h_lu = 0.0
    h_old = -1.0
    err_old = -1.0
    rejected = False
    steps = 0
    while True:
        h_wanted = h  # before clipping to t1: what a following run should start with
        status, h, last = C.step_guard(steps, max_steps, t, h, t1)
        if status != C.RUNNING:
            return status, t, y, h, nout, ts, ys, -1
        if not lu_valid or h != h_lu:
            if not _factor(jac, h, lu_r, piv_r, lu_c, piv_c, stats):
                return C.SINGULAR, t, y, h, nout, ts, ys, -1
            lu_valid = True
            h_lu = h
        # starting guess: extrapolate the previous collocation polynomial
        if have_prev:
            for k in range(3):
                th = 1.0 + NODES[k] * h / h_old
                for i in range(n):
                    acc = coef_prev[3, i]
                    for m in range(2, 0, -1):
                        acc = acc * th + coef_prev[m, i]
                    Z[k, i] = acc * th - (coef_prev[1, i] + coef_prev[2, i] + coef_prev[3, i])
        else:
            Z[:, :] = 0.0
        error_weights(y, y, rtol, atol, scale, model, p)
        steps += 1
        ok, n_iter, rate = _newton(t, y, h, Z, p, p_array, model, u, lu_r, piv_r, lu_c, piv_c, scale, tol, stats)
        if not ok:
            stats[C.REJECTED] += 1
            if not jac_current:
                jacobian(t, y, p, model, u, jac)
                stats[C.JACS] += 1
                jac_current = True
            else:
                h *= 0.5
            lu_valid = False
            rejected = True
            continue
        for i in range(n):
            y_new[i] = y[i] + Z[2, i]
        # error estimate (Hairer's filtered estimate)
        for i in range(n):
            ze = (E[0] * Z[0, i] + E[1] * Z[1, i] + E[2] * Z[2, i]) / h
            err[i] = f0[i] + ze
        C.lu_solve(lu_r, piv_r, err)
        error_weights(y, y_new, rtol, atol, scale, model, p)
        en = C.rms_norm(err, scale)
        if en > 1.0 and (rejected or not have_prev):
            for i in range(n):
                ytmp[i] = y[i] + err[i]
            rhs(t, ytmp, p, model, u, err)
            stats[C.RHS] += 1
            for i in range(n):
                err[i] += (E[0] * Z[0, i] + E[1] * Z[1, i] + E[2] * Z[2, i]) / h
            C.lu_solve(lu_r, piv_r, err)
            en = C.rms_norm(err, scale)
        safety = 0.9 * (2 * NEWTON_MAXITER + 1) / (2 * NEWTON_MAXITER + n_iter)
        if not np.isfinite(en) or en > 1.0:
            stats[C.REJECTED] += 1
            fac = MIN_FACTOR if not np.isfinite(en) else max(MIN_FACTOR, safety * en**-0.25)
            h *= fac
            lu_valid = False
            rejected = True
            continue
        # accepted
        stats[C.STEPS] += 1
        _collocation_coef(y, Z, coef)
        t_new = t1 if last else t + h
        k_ev, t_stop, ts, ys, nout = after_step(t, h, t_new, coef, y_new, p, model, ev_kinds, ev_signs, g_new,
                                                ybuf, dt_out, t_grid0, ts, ys, nout)
        if k_ev >= 0:
            stats[C.EVENTS] += 1
            return C.EVENT, t_stop, ybuf.copy(), h, nout, ts, ys, k_ev
        # predictive step-size control (Gustafsson)
        if err_old > 0.0 and h_old > 0.0 and en > 0.0:
            multiplier = h / h_old * (err_old / en) ** 0.25
        else:
            multiplier = 1.0
        factor = MAX_FACTOR if en == 0.0 else min(1.0, multiplier) * en**-0.25
        factor = min(MAX_FACTOR, safety * factor)
        recompute_jac = n_iter > 2 and rate > 1e-3
        if rejected:
            factor = min(1.0, factor)
        if not recompute_jac and 1.0 <= factor < 1.2:
            factor = 1.0
        for i in range(n):
            y[i] = y_new[i]
        t = t_new
        prog[0] = t_offset + t
        if not C.all_finite(y):
            return C.NOT_FINITE, t, y, h, nout, ts, ys, -1
        if last:
            return C.DONE, t, y, max(h, h_wanted), nout, ts, ys, -1
        rhs(t, y, p, model, u, f0)
        stats[C.RHS] += 1
        for k in range(4):
            for i in range(n):
                coef_prev[k, i] = coef[k, i]
        have_prev = True
        h_old = h
        err_old = en
        rejected = False
        if recompute_jac:
            jacobian(t, y, p, model, u, jac)
            stats[C.JACS] += 1
            jac_current = True
            lu_valid = False
        else:
            jac_current = False
        h *= max(MIN_FACTOR, factor)


integrate = C.python_entry(integrate_in)
