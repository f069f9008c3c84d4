"""Explicit Dormand-Prince 5(4) with Hairer's 4th-order dense output,
fixed-grid output and event location on the dense output.

Coefficients: Dormand & Prince (1980); dense output: Hairer, Norsett &
Wanner, *Solving ODEs I*, section II.6 (the DOPRI5 continuous extension).
"""

from __future__ import annotations

import numpy as np

from .._jit import jit
from ..model.kernels import error_weights, rhs
from ..model.specialised import record_array, stage_rhs
from . import common as C
from .events import after_step

# Butcher tableau
C2, C3, C4, C5 = 1 / 5, 3 / 10, 4 / 5, 8 / 9
A21 = 1 / 5
A31, A32 = 3 / 40, 9 / 40
A41, A42, A43 = 44 / 45, -56 / 15, 32 / 9
A51, A52, A53, A54 = 19372 / 6561, -25360 / 2187, 64448 / 6561, -212 / 729
A61, A62, A63, A64, A65 = 9017 / 3168, -355 / 33, 46732 / 5247, 49 / 176, -5103 / 18656
B1, B3, B4, B5, B6 = 35 / 384, 500 / 1113, 125 / 192, -2187 / 6784, 11 / 84
# error coefficients b - b_hat
E1, E3, E4, E5, E6, E7 = 71 / 57600, -71 / 16695, 71 / 1920, -17253 / 339200, 22 / 525, -1 / 40
# dense output
D1 = -12715105075 / 11282082432
D3 = 87487479700 / 32700410799
D4 = -10690763975 / 1880347072
D5 = 701980252875 / 199316789632
D6 = -1453857185 / 822651844
D7 = 69997945 / 29380423

SAFETY, FAC_MIN, FAC_MAX = 0.9, 0.2, 10.0


@jit
def initial_step(t, y, f0, p, model, u, rtol, atol, order, hmax, stats):
    """Hairer's starting step-size heuristic (Solving ODEs I, II.4)."""
    n = y.shape[0]
    scale = np.empty(n)
    error_weights(y, y, rtol, atol, scale, model, p)
    d0 = C.rms_norm(y, scale)
    d1 = C.rms_norm(f0, scale)
    h0 = 1e-6 if (d0 < 1e-5 or d1 < 1e-5) else 0.01 * d0 / d1
    h0 = min(h0, hmax)
    y1 = np.empty(n)
    for i in range(n):  # loops, not array expressions (which compile numba's shape-error formatting)
        y1[i] = y[i] + h0 * f0[i]
    f1 = np.empty(n)
    rhs(t + h0, y1, p, model, u, f1)
    stats[C.RHS] += 1
    for i in range(n):
        f1[i] -= f0[i]
    d2 = C.rms_norm(f1, scale) / h0
    if max(d1, d2) <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** (1.0 / (order + 1))
    return min(100.0 * h0, h1, hmax)


NWORK = 13  # rows of the work array: k1..k7, yt, y_new, err, scale, ybuf, y
NCOEF = 5  # rows of the dense-output coefficients (degree 4)


@jit
def workspace(n, nev):
    """Work arrays for :func:`integrate_in` (stages; dense-output coefficients; event values):
    reuse them across many short runs, such as sample intervals."""
    return np.empty((NWORK, n)), np.empty((NCOEF, n)), np.empty(max(nev, 1))


def integrate(y0, t0, t1, h, p, model, u, rtol, atol, max_steps, dt_out, t_grid0,
              ev_kinds, ev_signs, ts, ys, nout, stats, prog, t_offset):
    """:func:`integrate_in` with work arrays of its own, for Python callers (compiled code calls
    :func:`integrate_in` with :func:`workspace`).

    A plain Python function on purpose: a compiled wrapper would be a second compiled library
    holding the whole integrator, and numba optimises and generates the machine code of every
    library's callees again (2 of the 7 CPU-s the integrator cost a cold start).
    """
    n = y0.shape[0]
    nev = 0 if ev_kinds is None else ev_kinds.shape[0]
    # the arrays of workspace(n, nev), made here (calling the compiled one would compile it too)
    return C.Outcome(*integrate_in(y0, t0, t1, h, p, model, u, rtol, atol, max_steps, dt_out, t_grid0, ev_kinds,
                                   ev_signs, ts, ys, nout, stats, prog, t_offset, np.empty((NWORK, n)),
                                   np.empty((NCOEF, n)), np.empty(max(nev, 1))))


@jit
def integrate_in(y0, t0, t1, h, p, model, u, rtol, atol, max_steps, dt_out, t_grid0,
                 ev_kinds, ev_signs, ts, ys, nout, stats, prog, t_offset, work, coef, g_work):
    """Integrate from ``(t0, y0)`` to ``t1`` or to the first event.

    Output: with ``dt_out > 0`` the grid points ``t_grid0 + k dt_out`` in
    ``(t0, t_end]``, else (``0.0``, or ``None``: the grid code is not compiled) every accepted
    step. Events: for each kind in ``ev_kinds`` the event function must keep the sign ``ev_signs``; the first
    zero crossing, located on the dense output, stops the run. ``ev_kinds = ev_signs = None``:
    no events, and the event code is not compiled into this specialisation (numba prunes
    branches on ``None`` arguments; :func:`fricobs.integrate.events.after_step`).

    ``prog[0]`` is set to ``t_offset + t`` after every accepted step, so that
    another thread can show progress.

    ``work``, ``coef``, ``g_work``: from :func:`workspace` (their contents on entry do not matter).

    Returns ``(status, t, y, h, nout, ts, ys, event_index)``; on ``DONE``, ``h`` is
    the step size the controller wanted before the last step was clipped to
    ``t1``, so that a run continued from there (the next sample interval)
    starts with it.
    """
    n = y0.shape[0]
    y = work[12]  # the state; returned, so callers that reuse ``work`` must copy it out first
    for i in range(n):
        y[i] = y0[i]
    t = t0
    k1, k2, k3, k4, k5, k6, k7 = work[0], work[1], work[2], work[3], work[4], work[5], work[6]
    yt, y_new, err, scale, ybuf = work[7], work[8], work[9], work[10], work[11]
    p_array = record_array(p)
    rhs(t, y, p, model, u, k1)
    stats[C.RHS] += 1
    span = t1 - t0
    if h <= 0.0:
        h = initial_step(t, y, k1, p, model, u, rtol, atol, 4, span, stats)
    h = min(h, span)
    facmax = FAC_MAX
    steps = 0
    while True:
        h_wanted = h  # before clipping to t1: what a following run should start with
        status, h, last = C.step_guard(steps, max_steps, t, h, t1)
        if status != C.RUNNING:
            return status, t, y, h, nout, ts, ys, -1
        for i in range(n):
            yt[i] = y[i] + h * A21 * k1[i]
        stage_rhs(t + C2 * h, yt, p, p_array, model, u, k2)
        for i in range(n):
            yt[i] = y[i] + h * (A31 * k1[i] + A32 * k2[i])
        stage_rhs(t + C3 * h, yt, p, p_array, model, u, k3)
        for i in range(n):
            yt[i] = y[i] + h * (A41 * k1[i] + A42 * k2[i] + A43 * k3[i])
        stage_rhs(t + C4 * h, yt, p, p_array, model, u, k4)
        for i in range(n):
            yt[i] = y[i] + h * (A51 * k1[i] + A52 * k2[i] + A53 * k3[i] + A54 * k4[i])
        stage_rhs(t + C5 * h, yt, p, p_array, model, u, k5)
        for i in range(n):
            yt[i] = y[i] + h * (A61 * k1[i] + A62 * k2[i] + A63 * k3[i] + A64 * k4[i] + A65 * k5[i])
        stage_rhs(t + h, yt, p, p_array, model, u, k6)
        for i in range(n):
            y_new[i] = y[i] + h * (B1 * k1[i] + B3 * k3[i] + B4 * k4[i] + B5 * k5[i] + B6 * k6[i])
        stage_rhs(t + h, y_new, p, p_array, model, u, k7)
        stats[C.RHS] += 6
        steps += 1
        for i in range(n):
            err[i] = h * (E1 * k1[i] + E3 * k3[i] + E4 * k4[i] + E5 * k5[i] + E6 * k6[i] + E7 * k7[i])
        error_weights(y, y_new, rtol, atol, scale, model, p)
        en = C.rms_norm(err, scale)
        accepted, h_next = C.control_step(en, h, y_new, 0.2, SAFETY, FAC_MIN, facmax)
        if not accepted:
            stats[C.REJECTED] += 1
            h = h_next
            facmax = 1.0
            continue
        # accepted: dense output y(theta) = r0 + theta (r1 + (1-theta) (r2 + theta (r3 + (1-theta) r4)))
        # as monomial coefficients
        for i in range(n):
            dy = y_new[i] - y[i]
            r2 = h * k1[i] - dy
            r3 = dy - h * k7[i] - r2
            r4 = h * (D1 * k1[i] + D3 * k3[i] + D4 * k4[i] + D5 * k5[i] + D6 * k6[i] + D7 * k7[i])
            coef[0, i] = y[i]
            coef[1, i] = dy + r2
            coef[2, i] = -r2 + r3 + r4
            coef[3, i] = -r3 - 2.0 * r4
            coef[4, i] = r4
        stats[C.STEPS] += 1
        t_new = t1 if last else t + h
        k_ev, t_stop, ts, ys, nout = after_step(t, h, t_new, coef, y_new, p, model, ev_kinds, ev_signs, g_work,
                                                ybuf, dt_out, t_grid0, ts, ys, nout)
        if k_ev >= 0:
            stats[C.EVENTS] += 1
            return C.EVENT, t_stop, ybuf.copy(), h, nout, ts, ys, k_ev
        for i in range(n):
            y[i] = y_new[i]
            k1[i] = k7[i]
        t = t_new
        prog[0] = t_offset + t
        if not C.all_finite(y):
            return C.NOT_FINITE, t, y, h, nout, ts, ys, -1
        if last:
            return C.DONE, t, y, max(h, h_wanted), nout, ts, ys, -1
        h = h_next
        facmax = FAC_MAX
