"""Exact event-driven stick/slip for the non-smooth loop (4.1)/(4.2), (5.7).

A mode machine (stick, and slip phases labelled by the signs of ``x2`` and
``xh``), as in Modelica's friction element:

* **slip** ``(sx, sh)``: Dormand-Prince on :func:`fricobs.loop.slip_field`
  until ``x2`` or ``xh`` crosses zero (events on the dense output);
* ``x2 = 0`` reached: **stick** if ``|u| <=`` the static level in the
  direction of ``u``, else reversal into slip in the direction of ``u``;
* ``xh = 0`` reached: the compensation switches branch;
* **stick**: ``x2 = 0`` and ``x1`` frozen, ``xh' = -b1 x1 - b4 xh`` solved in
  closed form; stick ends at the first instant ``|u|`` exceeds the static
  level in its direction (located on the closed form; the compensation jump
  at ``xh = 0``, rule (4.2), is taken into account).

Every phase runs in local time from 0, so phases far shorter than the
resolution of the global time (the window between the ``xh`` and ``x2``
crossings is ``|e| / |x2'|`` long, 1e-100 s when ``|e|`` is) are still
integrated. At an ``xh = 0`` event the state is set on the surface exactly
(in error coordinates ``x2 := e``), at ``x2 = 0`` likewise ``x2 := 0``.
"""

from __future__ import annotations

import math

import numpy as np

from .. import params as P
from .._jit import jit
from ..model import controller, loop
from ..model import friction as fr
from ..model.kernels import slip_loop_model
from ..modes import KERNEL_STICK as STICK
from . import common as C
from . import dopri5
from .events import X2, XH

# counters of the mode machine
N_STICK = 0  # entries into stick
N_REVERSAL = 1  # direction reversals through x2 = 0 without sticking
N_COMP = 2  # compensation branch switches (xh = 0)
N_PHASES = 3
NCOUNT = 4

STICK_SAMPLES = 64  # grid in xh on which the break-away condition is bracketed


@jit
def _u_stick(x1, xh, p):
    """Input torque ``u`` in stick (x2 = 0): the controller block's, compensation rule (4.2)."""
    return controller.torque(x1, xh, p)[2]


@jit
def _breaks_away(x1, xh, p):
    u = _u_stick(x1, xh, p)
    return abs(u) > fr.static_level(u, p)


@jit
def _xh_stick(x1, xh0, tau, p):
    b4 = loop.observer_pole(p)
    xs = -p[P.N1] / p[P.J] * x1 / b4
    return xs + (xh0 - xs) * math.exp(-b4 * tau)


@jit
def _tau_of_xh(x1, xh0, xh, p):
    """Time in stick at which ``xh`` is reached (monotone closed form)."""
    b4 = loop.observer_pole(p)
    xs = -p[P.N1] / p[P.J] * x1 / b4
    q = (xh - xs) / (xh0 - xs)
    if q <= 0.0:
        return np.inf
    return -math.log(q) / b4


@jit
def _first_break(x1, a, b, p, include_a):
    """First ``xh`` on the monotone path ``a -> b`` (``b`` excluded if it is 0)
    where the loop breaks away; ``nan`` if it does not."""
    if include_a and _breaks_away(x1, a, p):
        return a
    prev = a
    for k in range(1, STICK_SAMPLES + 1):
        cur = a + (b - a) * k / STICK_SAMPLES
        if k == STICK_SAMPLES:
            cur = b
        if cur == 0.0 and a != 0.0:
            break  # the zero of xh belongs to the next piece (rule (4.2))
        if _breaks_away(x1, cur, p):
            lo, hi = prev, cur  # no break at lo, break at hi
            for _ in range(200):
                mid = 0.5 * (lo + hi)
                if mid == lo or mid == hi:
                    break
                if _breaks_away(x1, mid, p):
                    hi = mid
                else:
                    lo = mid
            return hi
        prev = cur
    return np.nan


@jit
def stick_exit(x1, xh0, tau_max, p):
    """Duration of a stick phase starting at ``xh0`` (``inf``: beyond ``tau_max``)
    and ``xh`` at its end."""
    xh_end = _xh_stick(x1, xh0, tau_max, p)
    if xh0 != 0.0 and xh0 * xh_end < 0.0 or xh_end == 0.0:
        # the path crosses xh = 0: two pieces, the zero itself starts the second
        hit = _first_break(x1, xh0, 0.0, p, False)
        if np.isnan(hit):
            hit = _first_break(x1, 0.0, xh_end, p, True)
    else:
        hit = _first_break(x1, xh0, xh_end, p, False)
    if np.isnan(hit):
        return np.inf, xh_end
    return _tau_of_xh(x1, xh0, hit, p), hit


@jit
def _put(ts, ys, ks, nout, t, y, kmode):
    ts = C.grow(ts, nout + 1)
    ys = C.grow(ys, nout + 1)
    ks = C.grow(ks, nout + 1)
    ts[nout] = t
    for i in range(y.shape[0]):
        ys[nout, i] = y[i]
    ks[nout] = kmode
    return ts, ys, ks, nout + 1


@jit
def _state(x1, x2, xh, e, coords, y):
    y[0] = x1
    y[1] = x2
    y[2] = e if coords == loop.ERROR else xh


@jit
def run(y0, t_end, p, coords, rtol, atol, max_steps, dt_out, ts, ys, ks, nout, stats, counts, prog, max_rows):
    """Integrate the event treatment from ``(0, y0)`` to ``t_end``.

    Output rows go to ``ts, ys`` with the kernel mode (``-1`` stick, ``1..4``
    slip) in ``ks``; beyond ``max_rows`` rows the run stops (``OUTPUT_FULL``).
    Returns ``(status, t, y, nout, ts, ys, ks)``.
    """
    y = y0.copy()
    t = 0.0
    ev_kinds = np.array([X2, XH], dtype=np.int64)
    ev_signs = np.empty(2)
    ybuf = np.empty(3)
    x1, x2, xh, e = loop.split(y, coords, p)
    # initial mode
    if x2 == 0.0:
        if _breaks_away(x1, xh, p):
            u = _u_stick(x1, xh, p)
            sx = 1.0 if u > 0.0 else -1.0
            mode = loop.slip_mode(sx, 1.0 if xh > 0.0 or (xh == 0.0 and x1 < 0.0) else -1.0)
        else:
            mode = STICK
    else:
        sh = 1.0 if xh > 0.0 or (xh == 0.0 and x1 < 0.0) else -1.0
        mode = loop.slip_mode(1.0 if x2 > 0.0 else -1.0, sh)
    h = 0.0
    while t < t_end:
        counts[N_PHASES] += 1
        if counts[N_PHASES] > max_steps:
            return C.TOO_MANY_STEPS, t, y, nout, ts, ys, ks
        if nout > max_rows:
            return C.OUTPUT_FULL, t, y, nout, ts, ys, ks
        x1, x2, xh, e = loop.split(y, coords, p)
        if mode == STICK:
            tau_max = t_end - t
            tau, xh_exit = stick_exit(x1, xh, tau_max, p)
            tau_stop = min(tau, tau_max)
            # output inside the stick phase (closed form)
            if dt_out > 0.0:
                kk = math.floor(t / dt_out) + 1.0
                while kk * dt_out <= t + tau_stop:
                    xh_k = _xh_stick(x1, xh, kk * dt_out - t, p)
                    _state(x1, 0.0, xh_k, -xh_k, coords, ybuf)
                    ts, ys, ks, nout = _put(ts, ys, ks, nout, kk * dt_out, ybuf, STICK)
                    kk += 1.0
            else:
                for k in range(1, 9):
                    tk = tau_stop * k / 8.0
                    xh_k = xh_exit if (k == 8 and tau < tau_max) else _xh_stick(x1, xh, tk, p)
                    _state(x1, 0.0, xh_k, -xh_k, coords, ybuf)
                    ts, ys, ks, nout = _put(ts, ys, ks, nout, t + tk, ybuf, STICK)
            if tau >= tau_max:
                xh_k = _xh_stick(x1, xh, tau_max, p)
                _state(x1, 0.0, xh_k, -xh_k, coords, y)
                t = t_end
                break
            t += tau
            prog[0] = t
            _state(x1, 0.0, xh_exit, -xh_exit, coords, y)
            u = _u_stick(x1, xh_exit, p)
            sx = 1.0 if u > 0.0 else -1.0
            if xh_exit != 0.0:
                sh = 1.0 if xh_exit > 0.0 else -1.0
            else:  # leaving on xh = 0: xh moves towards its stick limit, sign of -x1
                sh = 1.0 if x1 < 0.0 else -1.0
            mode = loop.slip_mode(sx, sh)
            h = 0.0
            continue
        # slip phase in local time
        sx, sh = loop.mode_signs(mode)
        ev_signs[0] = sx
        ev_signs[1] = sh
        n_before = nout
        budget = max_steps - stats[C.STEPS]  # one budget for the whole run, not per phase
        if budget <= 0:
            return C.TOO_MANY_STEPS, t, y, nout, ts, ys, ks
        work, coef, g_work = dopri5.workspace(3, 2)  # fresh: y_new is a row of work
        status, tl, y_new, h, nout, ts, ys, k_ev = dopri5.integrate_in(
            y, 0.0, t_end - t, h, p, slip_loop_model(coords, mode), 0.0, rtol, atol, budget, dt_out, -t,
            ev_kinds, ev_signs, ts, ys, nout, stats, prog, t, work, coef, g_work)
        ks = C.grow(ks, ts.shape[0])
        for i in range(n_before, nout):
            ts[i] += t
            ks[i] = mode
        if status < 0:
            return status, t + tl, y_new, nout, ts, ys, ks
        t_new = t + tl
        if status == C.DONE or t_new >= t_end:
            y = y_new
            t = t_end
            break
        x1, x2, xh, e = loop.split(y_new, coords, p)
        # both surfaces passed within the time resolution (|e| tiny): the one
        # reached first follows from e, since xh = x2 - e (the other is then
        # reached in a phase of its own, in local time)
        if k_ev == 0 and xh * sh <= 0.0 and sx * e > 0.0:
            k_ev = 1
        elif k_ev == 1 and x2 * sx <= 0.0 and sx * e < 0.0:
            k_ev = 0
        if k_ev == 1:  # xh = 0: the compensation changes branch; put the state on the surface
            if coords == loop.ERROR:
                _state(x1, e, 0.0, e, coords, y)
            else:
                _state(x1, x2, 0.0, x2, coords, y)
            counts[N_COMP] += 1
            mode = loop.slip_mode(sx, -sh)
        else:  # x2 = 0: stick or reversal; keep e as integrated (xh = -e on the surface)
            if coords == loop.ERROR:
                xh = -e
            _state(x1, 0.0, xh, -xh, coords, y)
            if _breaks_away(x1, xh, p):
                # slip on in the direction of u: a reversal, or (tangency) back to the side it came from
                u = _u_stick(x1, xh, p)
                sx_new = 1.0 if u > 0.0 else -1.0
                counts[N_REVERSAL] += 1
                sh_new = sh if xh != 0.0 else (1.0 if x1 < 0.0 else -1.0)
                mode = loop.slip_mode(sx_new, sh_new)
            else:
                counts[N_STICK] += 1
                mode = STICK
        t = t_new
        if dt_out <= 0.0:
            ts, ys, ks, nout = _put(ts, ys, ks, nout, t, y, mode)
        h = 0.0 if k_ev == 0 else h
    return C.DONE, t, y, nout, ts, ys, ks
