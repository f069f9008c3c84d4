"""Pieces shared by the compiled integrators: counters, status codes,
output buffers, error norms, small dense LU factorizations."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from .._jit import kernel

# counters, one int64 array per run
STEPS = 0  # accepted steps
REJECTED = 1  # rejected steps (error test or Newton failure)
RHS = 2  # right-hand-side evaluations
JACS = 3  # Jacobian evaluations
LUS = 4  # LU factorizations (a real and a complex one count as two)
EVENTS = 5  # located events
NSTATS = 6
STAT_NAMES = ("steps", "rejected_steps", "rhs_evals", "jacobian_evals", "lu_decompositions", "events")

# status codes
RUNNING = 0
DONE = 1  # reached the end time
EVENT = 2  # stopped at a located event
TOO_MANY_STEPS = -1
STEP_TOO_SMALL = -2
SINGULAR = -3
NOT_FINITE = -4
OUTPUT_FULL = -5

STATUS_MESSAGES = {
    DONE: "reached the end time",
    EVENT: "stopped at an event",
    TOO_MANY_STEPS: "too many steps (raise simulation.max_steps or loosen the tolerances)",
    STEP_TOO_SMALL: "step size fell below the floating-point resolution of t",
    SINGULAR: "singular iteration matrix",
    NOT_FINITE: "the solution became non-finite",
    OUTPUT_FULL: "the output grew past simulation.max_output_mb (every accepted step is kept: set "
                 "simulation.output_dt, or raise simulation.max_output_mb)",
}


class Outcome(NamedTuple):
    """What an integrator returns (:mod:`fricobs.integrate`, item 7 of the contract)."""

    status: int  # a status code above (DONE, EVENT, or a failure < 0)
    t: float  # time reached
    y: np.ndarray  # state reached
    h: float  # step size the controller wanted at t (before clipping to t1)
    nout: int  # output rows written to ts, ys
    ts: np.ndarray  # output times (possibly reallocated: use these, not the buffers passed in)
    ys: np.ndarray  # output states
    event: int  # index in ev_kinds of the event that stopped the run, -1 if none


def python_entry(integrate_in):
    """The Python ``integrate`` of a method whose compiled ``integrate_in`` takes the contract's arguments as
    they are (item 7 of :mod:`fricobs.integrate`: it returns an :class:`Outcome`)."""

    def integrate(y0, t0, t1, h, p, model, u, rtol, atol, max_steps, dt_out, t_grid0,
                  ev_kinds, ev_signs, ts, ys, nout, stats, prog, t_offset) -> Outcome:
        return Outcome(*integrate_in(y0, t0, t1, h, p, model, u, rtol, atol, max_steps, dt_out, t_grid0,
                                     ev_kinds, ev_signs, ts, ys, nout, stats, prog, t_offset))

    integrate.__doc__ = f":func:`{integrate_in.__module__}.integrate_in` for Python callers, as an Outcome."
    return integrate


@kernel
def rms_norm(err, scale):
    acc = 0.0
    n = err.shape[0]
    for i in range(n):
        q = err[i] / scale[i]
        acc += q * q
    return np.sqrt(acc / n)


@kernel
def grow(buf, n):
    """Return ``buf`` with room for at least ``n`` rows (doubling)."""
    if n <= buf.shape[0]:
        return buf
    cap = max(2 * buf.shape[0], n)
    new = np.empty((cap,) + buf.shape[1:], dtype=buf.dtype)
    # element by element over the flat buffers (both C-contiguous): a slice assignment would
    # compile numba's shape-mismatch error formatting into every kernel that grows a buffer
    old_flat, new_flat = buf.reshape(buf.size), new.reshape(new.size)
    for i in range(buf.size):
        new_flat[i] = old_flat[i]
    return new


@kernel
def step_guard(steps, max_steps, t, h, t1):
    """Checks at the top of a step: ``(status, h, last)``; status RUNNING to go on.

    Fails on the step budget or a step below the resolution of ``t``, and clips
    the last step to end exactly at ``t1``.
    """
    if steps >= max_steps:
        return TOO_MANY_STEPS, h, False
    if h <= 8.0 * np.spacing(max(abs(t), 1e-300)):
        return STEP_TOO_SMALL, h, False
    last = t + h >= t1
    if last:
        h = t1 - t
    return RUNNING, h, last


@kernel
def control_step(en, h, y_new, exponent, safety, fac_min, fac_max):
    """Step-size control of the explicit pairs after a step with error norm ``en``.

    Returns ``(accepted, h_next)``: a step whose error is not finite because ``y_new`` overflowed
    is retried at a quarter of ``h``; ``en > 1`` shrinks by ``safety en^-exponent`` (at least
    ``fac_min``); an accepted step grows by that factor, within ``[fac_min, fac_max]``
    (``fac_max`` is 1 right after a rejection).
    """
    if not np.isfinite(en) and not all_finite(y_new):
        return False, h * 0.25
    if en > 1.0:
        return False, h * max(fac_min, safety * en**-exponent)
    fac = safety * en**-exponent if en > 0.0 else fac_max
    return True, h * min(fac_max, max(fac_min, fac))


@kernel
def lu_factor(a, piv):
    """In-place LU with partial pivoting of a small square ``a`` (real or complex).

    Returns False if a pivot is exactly zero.
    """
    n = a.shape[0]
    for k in range(n):
        m = k
        big = abs(a[k, k])
        for i in range(k + 1, n):
            if abs(a[i, k]) > big:
                big = abs(a[i, k])
                m = i
        piv[k] = m
        if big == 0.0:
            return False
        if m != k:
            for j in range(n):
                tmp = a[k, j]
                a[k, j] = a[m, j]
                a[m, j] = tmp
        inv = 1.0 / a[k, k]
        for i in range(k + 1, n):
            a[i, k] *= inv
            f = a[i, k]
            if f != 0.0:
                for j in range(k + 1, n):
                    a[i, j] -= f * a[k, j]
    return True


@kernel
def lu_solve(lu, piv, b):
    """Solve in place ``A x = b`` with the factors of :func:`lu_factor`."""
    n = lu.shape[0]
    for k in range(n):
        m = piv[k]
        if m != k:
            tmp = b[k]
            b[k] = b[m]
            b[m] = tmp
    for i in range(1, n):
        acc = b[i]
        for j in range(i):
            acc -= lu[i, j] * b[j]
        b[i] = acc
    for i in range(n - 1, -1, -1):
        acc = b[i]
        for j in range(i + 1, n):
            acc -= lu[i, j] * b[j]
        b[i] = acc / lu[i, i]


@kernel
def all_finite(y):
    for i in range(y.shape[0]):
        if not np.isfinite(y[i]):
            return False
    return True
