"""Event functions and their location on a step's dense output.

Event kinds: zero crossings of ``x2`` (slip ends), ``xh`` (the compensation
switches branch) and ``e`` (observer error, for the thesis's restart
strategy in estimate coordinates, section 3.6).
"""

from __future__ import annotations

import numpy as np

from .._jit import jit, kernel
from ..model.kernels import ERR, X2, XH, event_value
from .common import grow

__all__ = ["ERR", "X2", "XH", "after_step", "count", "locate", "poly_eval"]


@kernel
def count(kinds):
    """Number of event functions; ``kinds = None``: none (an integrator compiled without events)."""
    if kinds is None:
        return 0
    return kinds.shape[0]


@jit
def event_values(y, p, model, kinds, out):
    for k in range(kinds.shape[0]):
        out[k] = event_value(y, p, model, kinds[k])


@kernel
def poly_eval(theta, coef, out):
    """Dense output ``y(theta) = sum_k coef[k] theta^k`` of one step (Horner)."""
    deg = coef.shape[0] - 1
    for i in range(out.shape[0]):
        acc = coef[deg, i]
        for k in range(deg - 1, -1, -1):
            acc = acc * theta + coef[k, i]
        out[i] = acc


@jit
def locate(coef, p, model, kind, sign, ybuf):
    """Bracket ``(lo, hi)`` of the first ``theta`` where the event function leaves ``sign``.

    Illinois (modified regula falsi) on the dense output, started from the
    step's ends, to the *relative* resolution of ``theta`` (crossings a
    1e-100 fraction into a step are resolved): at ``lo`` the old sign still
    holds, at ``hi`` the function is zero or of the new sign.
    """
    lo, hi = 0.0, 1.0
    poly_eval(lo, coef, ybuf)
    g_lo = sign * event_value(ybuf, p, model, kind)
    poly_eval(hi, coef, ybuf)
    g_hi = sign * event_value(ybuf, p, model, kind)
    if g_lo < 0.0:
        return 0.0, 0.0  # already past the surface at the step's start
    # a phase that starts on its surface (g_lo == 0) leaves it first: bisect
    # until the old sign is seen, then Illinois
    bisect = g_lo == 0.0
    side = 0
    for _ in range(1200):
        if hi - lo <= 2.0 * np.spacing(hi):
            break
        if bisect:
            mid = 0.5 * (lo + hi)
        else:
            mid = (lo * g_hi - hi * g_lo) / (g_hi - g_lo)
            if not (lo < mid < hi):
                mid = 0.5 * (lo + hi)
        poly_eval(mid, coef, ybuf)
        g = sign * event_value(ybuf, p, model, kind)
        if g > 0.0:
            lo, g_lo = mid, g
            bisect = False
            if side == 1:
                g_hi *= 0.5
            side = 1
        else:
            hi, g_hi = mid, g
            if g == 0.0 and not bisect:
                break
            if side == -1:
                g_lo *= 0.5
            side = -1
    return lo, hi


@kernel
def after_step(t, h, t_new, coef, y_new, p, model, ev_kinds, ev_signs, g_new, ybuf,
               dt_out, t_grid0, ts, ys, nout):
    """Shared end of an accepted step: locate events, write output.

    Returns ``(k_ev, t_stop, ts, ys, nout)``; ``k_ev >= 0`` names the first
    event, whose state is then in ``ybuf``. ``ev_kinds = None`` (no events): the event part is
    pruned from the compiled code, which saves a cold start compiling it and the root finder
    (about 2 CPU-s per integrator); ``g_new`` holds at least ``len(ev_kinds)`` values.
    ``dt_out = None`` (every accepted step, as ``0.0``) prunes the grid output the same way.
    """
    theta_ev = 2.0
    k_ev = -1
    if ev_kinds is not None:  # pruned at compile time when the integrator is called without events
        event_values(y_new, p, model, ev_kinds, g_new)
        for k in range(ev_kinds.shape[0]):
            if g_new[k] * ev_signs[k] <= 0.0:
                lo, hi = locate(coef, p, model, ev_kinds[k], ev_signs[k], ybuf)
                # a switching surface is passed (hi); the e = 0 restart of
                # section 3.6 restarts before the crossing (lo)
                th = lo if ev_kinds[k] == ERR else hi
                if th < theta_ev:
                    theta_ev = th
                    k_ev = k
    t_stop = t_new if k_ev < 0 else t + theta_ev * h
    if dt_out is not None and dt_out > 0.0:  # (None: every step, and the grid code is not compiled)
        kk = np.floor((t - t_grid0) / dt_out) + 1.0
        while True:
            tg = t_grid0 + kk * dt_out
            if tg > t_stop or tg <= t:
                break
            ts = grow(ts, nout + 1)
            ys = grow(ys, nout + 1)
            poly_eval((tg - t) / h, coef, ybuf)
            ts[nout] = tg
            for i in range(ybuf.shape[0]):
                ys[nout, i] = ybuf[i]
            nout += 1
            kk += 1.0
    elif k_ev < 0:
        ts = grow(ts, nout + 1)
        ys = grow(ys, nout + 1)
        ts[nout] = t_new
        for i in range(y_new.shape[0]):
            ys[nout, i] = y_new[i]
        nout += 1
    if k_ev >= 0:
        poly_eval(theta_ev, coef, ybuf)
    return k_ev, t_stop, ts, ys, nout
