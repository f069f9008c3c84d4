"""The sampled-data loop of an arm: a digital controller and observer per joint driving the arm alone
(the sampled arms of the project's arm contract; for one joint, the one-link loop's ``euler`` observer).

At every sample ``t_k = k h``, with every product per joint::

    y_k  = q rint(x1(t_k) / q) + noise n_k            (x1 itself when q = 0)
    xh_k = z_k + L y_k,                               z_0 = xh(0) - L y_0
    uc_k = -N1 (y_k - q_ref) - N2 xh_k
    u_k  = uc_k + fhat(xh_k) + gc(y_k)                (clipped per joint to u_max if set)
    fhat_i = r_i fc_i, fc_i = f_i(xh_i) (smooth) or rule (4.2) itself, Fs sgn(uc_i) only at xh_i = 0
    (for the switch treatment too: its band belongs to the continuous loop, as for one link)
    z_{k+1} = z_k + h (-L xh_k + M(y_k)^-1 (uc_k + gc(y_k) - c(y_k, xh_k) - g(y_k) - B_obs xh_k))

``uc_k + gc(y_k)`` is ``u_k - fhat(xh_k)`` before clipping: the observer is fed the controller's torque, as the
one-link loop's observer is fed ``uc``, so that for one joint this is its ``euler`` step exactly. The observer's
model is nonlinear (``M``, ``c`` and ``g`` depend on ``y``): there is no exact zero-order-hold discretization.
Between samples the arm alone (:func:`fricobs.model.arm.plant_field`) is integrated with ``u`` held (with
``delay: 1``, ``u_{k-1}``; 0 on the first interval), its torques written into the parameter array.

Kernels only: status codes, no config.
"""

from __future__ import annotations

import numpy as np

from .. import params as P
from .._jit import jit
from ..model import adaptive, arm, controller, rigid
from . import common as C
from . import dopri5, radau5
from .sampled import measure

# sample columns (per joint): row k, column, joint
S_X1, S_X2, S_XH, S_Y, S_U, S_UC, S_FC = 0, 1, 2, 3, 4, 5, 6
S_EH, S_THS, S_THC = 7, 8, 9  # an adaptive compensation's filtered error and factors at the sample
NSAMPLE_COLS = 10

DOPRI5 = 0
RADAU5 = 1


@jit
def run(x, xh0, n_samples, h_s, pa, plant, loop, method, rtol, atol, max_steps, dt_out, q, noise, delay, u_max,
        samples, ts, ys, nout, stats, prog, max_rows, adapt=None):
    """Run the sampled loop of an arm over ``n_samples`` intervals of ``h_s`` seconds.

    ``x``: the arm's state ``[x1 (n), x2 (n)]`` at the start, updated in place; ``xh0``: the estimates at
    ``t_0``; ``pa``: the parameter array (:func:`fricobs.model.arm.pack`; the held torques are written into
    it); ``plant``: :func:`fricobs.model.arm.plant_model`; ``loop``: the loop's model (its law, its gravity
    compensation); ``noise``: ``(n_samples + 1, n)``; ``samples``: ``(n_samples + 1, NSAMPLE_COLS, n)``.
    ``adapt``: an adaptive compensation's start ``[eh (n), theta.Fs (n), theta.Fc (n)]`` (None: the fixed
    compensation, compiled without this code); each joint's factors are updated after its sample by
    :func:`fricobs.model.adaptive.digital_step`. A drifting friction reads the global time: every interval sets
    the records' time origin to its ``t_k``.
    Returns ``(status, k, nout, ts, ys)`` with ``k`` the last sample written.
    """
    n = plant[arm.N]
    work, coef, g_work = dopri5.workspace(2 * n, 1)
    desc = pa[loop[arm.DESC]:]
    qref = pa[loop[arm.QREF]:loop[arm.QREF] + n]
    w = rigid.workspace(desc)
    M = np.empty((n, n))
    Lf = np.empty((n, n))
    c = np.empty(n)
    c_unused = np.empty(n)
    g = np.empty(n)
    y = np.empty(n)
    xh = np.empty(n)
    z = np.empty(n)
    rhs = np.empty(n)
    step = np.empty(n)
    u_prev = np.zeros(n)
    u_now = np.empty(n)
    for i in range(n):
        y[i] = measure(x[i], q, noise[0, i])
        z[i] = xh0[i] - pa[loop[arm.REC] + i * P.NPAR + P.L] * y[i]
    if adapt is not None:
        ya = np.empty(n)
        th = adapt[n:].copy()  # theta.Fs (n), then theta.Fc (n)
        for i in range(n):
            ya[i] = y[i] - adapt[i] / pa[loop[arm.REC] + i * P.NPAR + P.ADAPT_LP]
        law = P.SMOOTH if loop[arm.LAW] == P.SMOOTH else P.EVENT  # the digital rule (4.2) itself
    h = 0.0
    for k in range(n_samples + 1):
        t_k = k * h_s
        for i in range(n):
            y[i] = measure(x[i], q, noise[k, i])
        for i in range(n):
            p = arm.record_of(pa, loop, i)
            xh[i] = z[i] + p[P.L] * y[i]
        rigid.arm_terms_work(desc, y, xh, xh, M, c_unused, c, g, w)
        rigid.cholesky(M, Lf)
        for i in range(n):
            p = arm.record_of(pa, loop, i)
            uc, fc, u_unused = controller.digital_compensated(controller.pd(y[i] - qref[i], xh[i], p), xh[i], p)
            if adapt is not None:
                fc = adaptive.compensation(uc, xh[i], th[i], th[n + i], p, law)
                samples[k, S_EH, i] = p[P.ADAPT_LP] * (y[i] - ya[i])
                samples[k, S_THS, i] = th[i]
                samples[k, S_THC, i] = th[n + i]
                ya[i], th[i], th[n + i] = adaptive.digital_step(y[i], xh[i], uc, ya[i], th[i], th[n + i], h_s, p,
                                                                law)
            gc = g[i] if loop[arm.GCOMP] == 1 else 0.0
            u = uc + p[P.R] * fc + gc
            if u > u_max:
                u = u_max
            elif u < -u_max:
                u = -u_max
            u_now[i] = u
            rhs[i] = uc + gc - c[i] - g[i] - p[P.B_OBS] * xh[i]
            samples[k, S_X1, i] = x[i]
            samples[k, S_X2, i] = x[n + i]
            samples[k, S_XH, i] = xh[i]
            samples[k, S_Y, i] = y[i]
            samples[k, S_U, i] = u
            samples[k, S_UC, i] = uc
            samples[k, S_FC, i] = fc
        prog[0] = t_k
        if k == n_samples:
            return C.DONE, k, nout, ts, ys
        for i in range(n):
            pa[plant[arm.UHELD] + i] = u_now[i] if delay == 0 else u_prev[i]
            u_prev[i] = u_now[i]
        budget = max_steps - stats[C.STEPS]
        if budget <= 0:
            return C.TOO_MANY_STEPS, k, nout, ts, ys
        if nout > max_rows:
            return C.OUTPUT_FULL, k, nout, ts, ys
        span = (k + 1) * h_s - t_k
        h0 = min(h, span) if h > 0.0 else 0.0
        n0 = nout
        for i in range(n):  # (read by a drifting friction only)
            pa[loop[arm.REC] + i * P.NPAR + P.T_ORIGIN] = t_k
        if method == RADAU5:
            status, tl, yend, h, nout, ts, ys, k_ev = radau5.integrate_in(
                x, 0.0, span, h0, pa, plant, 0.0, rtol, atol, budget, dt_out, -t_k, None, None, ts, ys, nout, stats,
                prog, t_k)
        else:
            status, tl, yend, h, nout, ts, ys, k_ev = dopri5.integrate_in(
                x, 0.0, span, h0, pa, plant, 0.0, rtol, atol, budget, dt_out, -t_k, None, None, ts, ys, nout, stats,
                prog, t_k, work, coef, g_work)
        if status < 0:
            return status, k, nout, ts, ys
        for r in range(n0, nout):
            ts[r] += t_k
        for i in range(2 * n):
            x[i] = yend[i]
        rigid.cholesky_solve(Lf, rhs, step)
        for i in range(n):
            z[i] = z[i] + h_s * (-pa[loop[arm.REC] + i * P.NPAR + P.L] * xh[i] + step[i])
    return C.DONE, n_samples, nout, ts, ys
