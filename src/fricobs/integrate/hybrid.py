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

A drifting friction (``friction.drift``, warm-up or sine) moves the plant's levels with time
(:func:`fricobs.model.adaptive.drifted`): a slip phase integrates the field with the levels at each instant
(its record's time origin set to the phase's start), the tests at ``x2 = 0`` use the levels at that instant,
and a stick phase ends at the first instant ``|u(t)|`` exceeds the level ``Fs(t)`` in its direction, located
in time (:func:`stick_exit_drifting`: the level may fall while ``u`` stays, so the exit is not bracketed on
the path of ``xh`` alone). Without a drift every step is the fixed levels' own.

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
from ..model import adaptive, controller, loop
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
def _breaks_away_at(x1, xh, p, t):
    """:func:`_breaks_away` with the plant's levels at the global time ``t`` (a drifting friction)."""
    if p[P.DRIFT] != 0.0:  # u with the compensation's nominal levels, against the plant's level at t
        u = _u_stick(x1, xh, p)
        return abs(u) > fr.static_level(u, adaptive.drifted(t - p[P.T_ORIGIN], p))
    return _breaks_away(x1, xh, p)


@jit
def _first_break_in_time(x1, xh0, a, b, p, t0, include_a, include_b):
    """First local time in ``[a, b]`` (``a`` itself only if ``include_a``, ``b`` only if ``include_b``) at which
    the stick phase that started at the global time ``t0`` with ``xh0`` breaks away under a drifting friction;
    ``inf`` if it does not. Scanned on the union of two grids, :data:`STICK_SAMPLES` points equally spaced in
    ``xh`` along its closed-form path (where ``xh`` moves fast) and equally spaced in time at most 1/64 of the
    drift's time constant or period apart (where only the level moves), then bisected to the resolution of the
    time."""
    if include_a and _breaks_away_at(x1, _xh_stick(x1, xh0, a, p), p, t0 + a):
        return a
    xa, xb = _xh_stick(x1, xh0, a, p), _xh_stick(x1, xh0, b, p)
    n_time = int(min(max(STICK_SAMPLES, math.ceil(64.0 * (b - a) / p[P.DRIFT_TAU])), 100_000))
    grid = np.empty(STICK_SAMPLES + n_time)
    for k in range(STICK_SAMPLES):
        tau = _tau_of_xh(x1, xh0, xa + (xb - xa) * (k + 1) / STICK_SAMPLES, p) if xb != xa else b
        grid[k] = min(max(tau, a), b) if math.isfinite(tau) else b
    for k in range(n_time):
        grid[STICK_SAMPLES + k] = a + (b - a) * (k + 1) / n_time
    grid.sort()
    prev = a
    for k in range(grid.shape[0]):
        cur = grid[k]
        if cur <= prev:
            continue
        if cur >= b and not include_b:
            break  # (the zero of xh at b belongs to the next piece)
        if _breaks_away_at(x1, _xh_stick(x1, xh0, cur, p), p, t0 + cur):
            lo, hi = prev, cur  # no break at lo, break at hi
            for _ in range(200):
                mid = 0.5 * (lo + hi)
                if mid == lo or mid == hi:
                    break
                if _breaks_away_at(x1, _xh_stick(x1, xh0, mid, p), p, t0 + mid):
                    hi = mid
                else:
                    lo = mid
            return hi
        prev = cur
    return np.inf


@jit
def stick_exit_drifting(x1, xh0, tau_max, p, t0):
    """:func:`stick_exit` under a drifting friction, for a stick phase starting at the global time ``t0``:
    ``(duration, xh at its end)``, the duration ``inf`` beyond ``tau_max``. Where ``xh`` crosses zero the path
    has two pieces, as in :func:`stick_exit`: the zero itself (rule (4.2)'s jump) starts the second."""
    tau0 = _tau_of_xh(x1, xh0, 0.0, p) if xh0 != 0.0 else np.inf
    if tau0 < tau_max:
        tau = _first_break_in_time(x1, xh0, 0.0, tau0, p, t0, False, False)
        if tau >= tau0:  # none before the zero: from the zero on, xh = 0 exactly there
            if _breaks_away_at(x1, 0.0, p, t0 + tau0):
                return tau0, 0.0
            tau = _first_break_in_time(x1, xh0, tau0, tau_max, p, t0, False, True)
    else:
        tau = _first_break_in_time(x1, xh0, 0.0, tau_max, p, t0, False, True)
    if not math.isfinite(tau):
        return np.inf, _xh_stick(x1, xh0, tau_max, p)
    return tau, _xh_stick(x1, xh0, tau, p)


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


# where a run stands between two calls of :func:`run` (``icarry[I_WHERE]``)
START = -1  # at t = 0, ``ystate[0]`` the start: the initial mode follows from it (``carry`` all 0)
AT_BOUNDARY = 0  # between two phases: ``ystate[0]`` is the state at ``carry[F_T]``, ``icarry[I_MODE]`` the next mode
IN_SLIP = 1  # inside a slip phase that started at ``carry[F_T]``: ``ystate[1]`` at local time ``carry[F_TL]``
IN_STICK = 2  # inside a stick phase's grid output: the next grid point ``carry[F_KK]`` is still to be written

# the float carry (``carry``)
F_T = 0  # start of the current phase (at a boundary: the time reached)
F_H = 1  # the step size the next slip call starts with
F_TL = 2  # IN_SLIP: local time reached in the phase
F_LEFT = 3  # IN_SLIP: attempted steps left of the phase's budget
F_TAU = 4  # IN_STICK: the phase's duration (inf: beyond the end)
F_XH_EXIT = 5  # IN_STICK: xh at its exit
F_KK = 6  # IN_STICK: the next grid index
NF = 7
# the integer carry (``icarry``)
I_MODE = 0
I_WHERE = 1
NI = 2

PAUSED = 3
"""Status of :func:`run` only: the chunk ended (``t_pause`` or ``chunk_rows`` reached); call it again with
the same carry to go on. Never a status of a finished run."""


@jit
def run(t_end, p, coords, rtol, atol, max_steps, dt_out, ts, ys, ks, nout, stats, counts, prog, max_rows,
        carry, icarry, ystate, t_pause, chunk_rows):
    """Integrate the event treatment towards ``t_end``, from where ``carry``, ``icarry`` and ``ystate``
    stand (from ``(0, y0)``: ``carry`` all 0, ``icarry = [0, START]``, ``ystate[0] = y0``), in chunks.

    Output rows go to ``ts, ys`` from row ``nout`` on, with the kernel mode (``-1`` stick, ``1..4``
    slip) in ``ks``; beyond ``max_rows`` rows the run stops (``OUTPUT_FULL``; checked between phases).
    A chunk ends (status :data:`PAUSED`, the carry updated) at the first phase boundary at or after
    ``t_pause``, or once it holds ``chunk_rows`` rows: between two phases, inside a stick phase's grid
    output, or inside a slip phase after ``chunk_rows`` attempted steps (at an accepted step). A paused
    slip phase goes on exactly as if it had not stopped: the integrator starts again from the accepted
    step's state with the step size its controller chose there, and the growth limit after an accepted
    step is the one it starts with (a chunk whose last attempt was rejected, or whose next step would be
    clipped to the end, is integrated again one attempt further); only the first stage is evaluated once
    more (``rhs_evals`` + 1). Chunks change no step and no row.

    Returns ``(status, t, y, nout, ts, ys, ks)``; on ``PAUSED`` ``t`` is the time reached.
    """
    y = ystate[0].copy()
    t = carry[F_T]
    h = carry[F_H]
    mode = icarry[I_MODE]
    where = icarry[I_WHERE]
    if where == START:  # the initial mode
        x1, x2, xh, e = loop.split(y, coords, p)
        if x2 == 0.0:
            if _breaks_away_at(x1, xh, p, t):
                u = _u_stick(x1, xh, p)
                sx = 1.0 if u > 0.0 else -1.0
                mode = loop.slip_mode(sx, 1.0 if xh > 0.0 or (xh == 0.0 and x1 < 0.0) else -1.0)
            else:
                mode = STICK
        else:
            sh = 1.0 if xh > 0.0 or (xh == 0.0 and x1 < 0.0) else -1.0
            mode = loop.slip_mode(1.0 if x2 > 0.0 else -1.0, sh)
        where = AT_BOUNDARY
    n_chunk = nout  # rows before this chunk
    ev_kinds = np.array([X2, XH], dtype=np.int64)
    ev_signs = np.empty(2)
    ybuf = np.empty(3)
    saved = np.empty(stats.shape[0], np.int64)
    while t < t_end:
        if where == AT_BOUNDARY:
            if t >= t_pause or nout - n_chunk >= chunk_rows:
                icarry[I_WHERE] = AT_BOUNDARY
                icarry[I_MODE] = mode
                carry[F_T] = t
                carry[F_H] = h
                for i in range(y.shape[0]):
                    ystate[0, i] = y[i]
                return PAUSED, t, y, nout, ts, ys, ks
            counts[N_PHASES] += 1
            if counts[N_PHASES] > max_steps:
                return C.TOO_MANY_STEPS, t, y, nout, ts, ys, ks
            if nout > max_rows:
                return C.OUTPUT_FULL, t, y, nout, ts, ys, ks
        x1, x2, xh, e = loop.split(y, coords, p)
        if mode == STICK:
            tau_max = t_end - t
            if where == IN_STICK:
                tau, xh_exit, kk = carry[F_TAU], carry[F_XH_EXIT], carry[F_KK]
            else:
                if p[P.DRIFT] != 0.0:
                    tau, xh_exit = stick_exit_drifting(x1, xh, tau_max, p, t)
                else:
                    tau, xh_exit = stick_exit(x1, xh, tau_max, p)
                kk = math.floor(t / dt_out) + 1.0 if dt_out > 0.0 else 0.0
            where = AT_BOUNDARY
            tau_stop = min(tau, tau_max)
            # output inside the stick phase (closed form)
            if dt_out > 0.0:
                while kk * dt_out <= t + tau_stop:
                    if nout - n_chunk >= chunk_rows:
                        carry[F_TAU], carry[F_XH_EXIT], carry[F_KK] = tau, xh_exit, kk
                        icarry[I_WHERE] = IN_STICK
                        icarry[I_MODE] = mode
                        carry[F_T] = t
                        carry[F_H] = h
                        for i in range(y.shape[0]):
                            ystate[0, i] = y[i]
                        return PAUSED, t, y, nout, ts, ys, ks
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
        if where == IN_SLIP:
            tl0 = carry[F_TL]
            left = int(carry[F_LEFT])
            y_from = ystate[1].copy()
        else:
            left = max_steps - stats[C.STEPS]  # one budget for the whole run, not per phase
            if left <= 0:
                return C.TOO_MANY_STEPS, t, y, nout, ts, ys, ks
            tl0 = 0.0
            y_from = y.copy()
        where = AT_BOUNDARY
        n_before = nout
        work, coef, g_work = dopri5.workspace(3, 2)  # fresh: y_new is a row of work
        share = chunk_rows  # attempts before the chunk may end inside the phase (a chunk: up to 2 chunk_rows rows)
        while True:
            budget = min(left, share)
            for i in range(stats.shape[0]):
                saved[i] = stats[i]
            status, tl, y_new, h_new, nout, ts, ys, k_ev = dopri5.integrate_in(
                y_from, tl0, t_end - t, h, adaptive.at_time(p, t) if p[P.DRIFT] != 0.0 else p,
                slip_loop_model(coords, mode), 0.0, rtol, atol, budget, dt_out, -t,
                ev_kinds, ev_signs, ts, ys, nout, stats, prog, t, work, coef, g_work)
            if status != C.TOO_MANY_STEPS or budget == left:
                break  # (the phase's whole budget spent: a failure, as without chunks)
            # the last attempt was accepted if it copied y_new (row 8 of the work array) into y (row 12) and
            # its last stage k7 (row 6) into k1 (row 0); a rejected one leaves its trial y_new and k7 beside
            # them (a trial equal to the state to the bit cannot fail the error test at an rtol above the
            # precision)
            accepted = True
            for i in range(work.shape[1]):
                if work[8, i] != work[12, i] or work[6, i] != work[0, i]:
                    accepted = False
            if accepted and tl + h_new < t_end - t:
                break  # a clean end of the chunk inside the phase
            for i in range(stats.shape[0]):  # again from the same start, one attempt further
                stats[i] = saved[i]
            nout = n_before
            share += 1
        h = h_new
        ks = C.grow(ks, ts.shape[0])
        for i in range(n_before, nout):
            ts[i] += t
            ks[i] = mode
        if status == C.TOO_MANY_STEPS and budget < left:
            carry[F_TL] = tl
            carry[F_LEFT] = left - budget
            for i in range(y_new.shape[0]):
                ystate[1, i] = y_new[i]
            icarry[I_WHERE] = IN_SLIP
            icarry[I_MODE] = mode
            carry[F_T] = t
            carry[F_H] = h
            for i in range(y.shape[0]):
                ystate[0, i] = y[i]
            return PAUSED, t + tl, y_new.copy(), nout, ts, ys, ks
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
            if _breaks_away_at(x1, xh, p, t_new):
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
    icarry[I_WHERE] = AT_BOUNDARY
    return C.DONE, t, y, nout, ts, ys, ks
