"""Sampled-data loop: a digital controller and observer driving the plant alone
(docs/model.md, 'The sampled-data loop').

At every sample ``t_k = k h`` the controller measures ``y_k`` (quantized
position plus noise), updates the discrete observer and computes the torque
``u_k``; between samples the plant block alone (:mod:`fricobs.model.plant`) is
integrated with the torque held. Every interval runs in local time from 0 and
starts from the step size the previous one ended with, so 20,000 intervals
cost little more than one continuous run.

Friction between samples, by the plant model passed in (:mod:`fricobs.model.kernels`):

* smooth and switch: the plant's continuous field, ``plant_model(p[MODEL])``;
* event (exact stick/slip): the mode machine below. With ``u`` held, stick is
  exact and trivial: at ``x2 = 0`` with ``|u|`` at most the static level in
  the direction of ``u`` the plant stays at rest until the next sample; else
  it slips in the direction of ``u`` (family ``PLANT_SLIP``, pass ``PLANT_SLIP_POS``) until
  ``x2`` returns to zero (an event on the dense output), where the same test
  decides between stick and reversal.

Kernels only: status codes, no config, no Python objects.
"""

from __future__ import annotations

import math

import numpy as np

from .. import params as P
from .._jit import jit, kernel
from ..model import adaptive, controller, observer, plant
from ..model import friction as fr
from ..model.kernels import PLANT_SLIP, X2, plant_slip_model
from ..modes import KERNEL_CONTINUOUS, KERNEL_STICK
from ..modes import SAMPLED_SLIP_NEG as ROW_SLIP_NEG
from ..modes import SAMPLED_SLIP_POS as ROW_SLIP_POS
from . import common as C
from . import dopri5, radau5

# sample columns (one row per t_k)
S_X1 = 0  # plant position x1(t_k), rad
S_X2 = 1  # plant velocity x2(t_k), rad/s
S_XH = 2  # estimate xh_k, rad/s
S_Y = 3  # measured position y_k, rad
S_U = 4  # torque u_k computed at t_k (applied on [t_k, t_k+1), or one sample later with delay 1), Nm
S_UC = 5  # PD torque uc_k, Nm
S_FC = 6  # compensation fc_k, Nm
S_Z = 7  # LuGre bristle state z(t_k) (plant [x1, x2, z]), rad
S_XH1 = 8  # full-order observer's position estimate xh1_k, rad
S_Q = 9  # integral state q_k, rad s
S_EH = 10  # the adaptation's filtered observer error eh_k = a (y_k - ya_k), rad/s
S_THS = 11  # the adaptation's factor theta.Fs at t_k, -
S_THC = 12  # the adaptation's factor theta.Fc at t_k, -
NSAMPLE_COLS = 13

DOPRI5 = 0
RADAU5 = 1



@kernel
def measure(x1, q, noise):
    """``y = q rint(x1 / q) + noise`` (``x1`` itself when ``q = 0``), rad."""
    y = q * np.rint(x1 / q) if q > 0.0 else x1
    return y + noise


@kernel
def control(y, z, p):
    """Controller at one sample: ``(xh, uc, fc, u)`` from ``y`` and observer state ``z``.

    ``xh = z + L y``; ``uc = -n1 y - n2 xh``; compensation at ``xh`` (smooth:
    ``f(xh)``; non-smooth: rule (4.2), ``Fs sgn(uc)`` at ``xh = 0``);
    ``u = uc + r fc`` (not yet saturated).
    """
    xh = z + p[P.L] * y
    uc, fc, u = controller.digital_torque(y, xh, p)
    return xh, uc, fc, u


@kernel
def observer_update(z, y, xh, h, zoh, p):
    """``z_{k+1}``: exact zero-order-hold discretization of ``z' = -b4 z - (b1 + b4 L) y``
    (``zoh``) or explicit Euler on ``xh' = -b1 y - b4 xh`` (2.8) with ``y`` held."""
    b1 = p[P.N1] / p[P.J]
    b4 = observer.pole(p)
    if zoh:
        a = math.exp(-b4 * h)
        return a * z - (1.0 - a) * (b1 + b4 * p[P.L]) * y / b4
    return z + h * (-b1 * y - b4 * xh)


@kernel
def control_blocks(y, w, q, p, full):
    """Controller of a loop with further blocks at one sample: ``(xh, uc, fc, u)`` from ``y``, the
    observer's state ``w`` (reduced: ``[z]`` with ``xh = z + L y``; full: ``[xh1, xh]``) and the integral
    state ``q``: ``uc = -n1 y - n2 xh - ni q``, the compensation at ``xh``, ``u = uc + r fc``."""
    xh = w[1] if full else w[0] + p[P.L] * y
    uc, fc, u = controller.digital_compensated(controller.pid(y, xh, q, p), xh, p)
    return xh, uc, fc, u


@kernel
def observer_update_blocks(w, y, q, disc):
    """``w_{k+1} = Ad w_k + Bd [y_k, q_k]``: the observer (reduced ``[z]`` or full ``[xh1, xh]``) with ``uc``
    substituted and ``y``, ``q`` held, discretized exactly (zoh) or by one Euler step, as the engine built
    ``disc`` = ``[Ad (n x n), Bd (n x 2)]`` row by row (:func:`observer_matrices`)."""
    n = w.shape[0]
    out = np.empty(n)
    for i in range(n):
        acc = disc[n * n + 2 * i] * y + disc[n * n + 2 * i + 1] * q
        for j in range(n):
            acc += disc[n * i + j] * w[j]
        out[i] = acc
    for i in range(n):
        w[i] = out[i]


def observer_matrices(p, h: float, full: bool, zoh: bool) -> np.ndarray:
    """``disc`` of :func:`observer_update_blocks` (docs/further.md): the observer's linear system with
    ``uc = -n1 y - n2 xh - ni q`` substituted, inputs ``[y, q]`` held over the interval ``h``::

        reduced, z = xh - L y:  z' = -b4 z - (b1 + b4 L) y - (ni/J) q
        full:                   xh1' = -l1 xh1 + xh + l1 y
                                xh'  = -l2 xh1 - (n2 + b_obs)/J xh + (l2 - n1/J) y - (ni/J) q

    ``zoh``: ``[Ad, Bd]`` from the matrix exponential of ``[[A, B], [0, 0]] h``; else ``[I + h A, h B]``."""
    from scipy.linalg import expm

    J, n1, n2, ni, bo = p[P.J], p[P.N1], p[P.N2], p[P.NI], p[P.B_OBS]
    if full:
        A = np.array([[-p[P.L1], 1.0], [-p[P.L2], -(n2 + bo) / J]])
        B = np.array([[p[P.L1], 0.0], [p[P.L2] - n1 / J, -ni / J]])
    else:
        b4 = (p[P.L] * J + bo + n2) / J
        A = np.array([[-b4]])
        B = np.array([[-(n1 / J + b4 * p[P.L]), -ni / J]])
    n = A.shape[0]
    if zoh:
        M = np.zeros((n + 2, n + 2))
        M[:n, :n], M[:n, n:] = A, B
        E = expm(M * h)
        Ad, Bd = E[:n, :n], E[:n, n:]
    else:
        Ad, Bd = np.eye(n) + h * A, h * B
    return np.concatenate([Ad.ravel(), Bd.ravel()])


@kernel
def _put(ts, ys, ks, nout, t, x1, x2, kmode):
    ts = C.grow(ts, nout + 1)
    ys = C.grow(ys, nout + 1)
    ks = C.grow(ks, nout + 1)
    ts[nout] = t
    ys[nout, 0] = x1
    ys[nout, 1] = x2
    ks[nout] = kmode
    return ts, ys, ks, nout + 1


@kernel
def _static_level_at(u, t, p):
    """The static level in the direction of ``u`` at the global time ``t`` (a drifting friction's then)."""
    if p[P.DRIFT] != 0.0:
        return fr.static_level(u, adaptive.drifted(t - p[P.T_ORIGIN], p))
    return fr.static_level(u, p)


@kernel
def _interval(x, span, h, u, p, model, slip, method, rtol, atol, budget, dt_out, t_k, ts, ys, ks, nout, stats,
              prog, ev_kinds, ev_signs, work, coef, g_work):
    """Integrate the plant over ``[t_k, t_k + span)`` with ``u`` held; ``x`` updated in place.

    Output rows (global time) go to ``ts, ys`` (x1, x2) with kernel modes in
    ``ks``. The event and work arrays are the caller's, reused for every
    interval (allocating them per interval cost more than the integration).
    ``slip``: the exact treatment (``model`` of family ``PLANT_SLIP``; a compile-time constant,
    so only one of the two paths is compiled). Returns ``(status, h, nout, ts, ys, ks)``.
    """
    if not slip:
        n0 = nout
        pk = adaptive.at_time(p, t_k)  # (read by a drifting friction only)
        if method == RADAU5:
            status, tl, y, h, nout, ts, ys, k_ev = radau5.integrate_in(
                x, 0.0, span, h, pk, model, u, rtol, atol, budget, dt_out, -t_k,
                None, None, ts, ys, nout, stats, prog, t_k)
        else:
            status, tl, y, h, nout, ts, ys, k_ev = dopri5.integrate_in(
                x, 0.0, span, h, pk, model, u, rtol, atol, budget, dt_out, -t_k,
                None, None, ts, ys, nout, stats, prog, t_k, work, coef, g_work)
        ks = C.grow(ks, ts.shape[0])
        for i in range(n0, nout):
            ts[i] += t_k
            ks[i] = KERNEL_CONTINUOUS
        for i in range(x.shape[0]):
            x[i] = y[i]
        return status, h, nout, ts, ys, ks
    # exact stick/slip with u held
    tau = 0.0
    steps0 = stats[C.STEPS]
    while tau < span:
        if x[1] == 0.0:
            if abs(u) <= _static_level_at(u, t_k + tau, p):
                # stuck until the next sample: x1 frozen, x2 = 0
                if dt_out > 0.0:
                    kk = math.floor((t_k + tau) / dt_out) + 1.0
                    while kk * dt_out < t_k + span:
                        ts, ys, ks, nout = _put(ts, ys, ks, nout, kk * dt_out, x[0], 0.0, KERNEL_STICK)
                        kk += 1.0
                else:  # the interval's end (its start is the row before)
                    ts, ys, ks, nout = _put(ts, ys, ks, nout, t_k + span, x[0], 0.0, KERNEL_STICK)
                return C.DONE, h, nout, ts, ys, ks
            s = 1.0 if u > 0.0 else -1.0
        else:
            s = 1.0 if x[1] > 0.0 else -1.0
        side = plant_slip_model(1 if s > 0.0 else -1)
        row_mode = ROW_SLIP_POS if s > 0.0 else ROW_SLIP_NEG
        ev_signs[0] = s
        remaining = budget - (stats[C.STEPS] - steps0)
        if remaining <= 0:
            return C.TOO_MANY_STEPS, h, nout, ts, ys, ks
        n0 = nout
        status, tl, y, h, nout, ts, ys, k_ev = dopri5.integrate_in(
            x, 0.0, span - tau, h, adaptive.at_time(p, t_k + tau), side, u, rtol, atol, remaining, dt_out,
            -(t_k + tau),
            ev_kinds, ev_signs, ts, ys, nout, stats, prog, t_k + tau, work, coef, g_work)
        ks = C.grow(ks, ts.shape[0])
        for i in range(n0, nout):
            ts[i] += t_k + tau
            ks[i] = row_mode
        if status < 0:
            return status, h, nout, ts, ys, ks
        x[0] = y[0]
        if status == C.EVENT:
            x[1] = 0.0  # on the surface exactly
            tau += tl
            h = 0.0  # fresh start after the switch (the field jumps)
            if dt_out <= 0.0:
                ts, ys, ks, nout = _put(ts, ys, ks, nout, t_k + tau, x[0], 0.0, row_mode)
        else:
            x[1] = y[1]
            tau = span
    return C.DONE, h, nout, ts, ys, ks


PAUSED = 3
"""Status of :func:`run` only: the chunk ended at a sample (``k_stop`` or ``chunk_rows`` reached); call it
again with the same ``x`` and ``carry`` to go on. Never a status of a finished run."""

# the carry of a chunked run (``carry``, floats): where the loop stands at the sample it paused at
C_K = 0  # the sample k to start from (0: the run's start)
C_Z = 1  # reduced observer state z_k (the thesis's controller)
C_Q = 2  # integral state q_k
C_UPREV = 3  # u_{k-1} (delay 1)
C_H = 4  # the step size the next interval starts with
C_W = 5  # the observer state w_k of a loop with further blocks (1 or 2 entries)
C_A = 7  # the adaptation's state at sample k: ya_k, theta_s, theta_c (3 entries)
NCARRY = 10


@jit
def run(x, xh0, n_samples, h_s, p, model, method, rtol, atol, max_steps, dt_out, zoh, q, noise, delay, u_max,
        samples, ts, ys, ks, nout, stats, prog, max_rows, blocks=None, carry=None, k_stop=-1, chunk_rows=0,
        adapt=None):
    """Run the sampled loop over ``n_samples`` intervals of length ``h_s`` (s), in chunks of samples.

    ``model``: the plant between samples, ``plant_model(p[MODEL])`` for the smooth and switch
    models or ``PLANT_SLIP_POS`` for the exact stick/slip treatment
    (:mod:`fricobs.model.kernels`).

    ``x``: plant state ``[x1, x2]`` (``[x1, x2, z]`` for LuGre) at the start, updated in place;
    ``xh0``: the estimate at ``t_0``;
    ``noise``: the measurement noise ``n_k`` (rad) for ``k = 0 .. n_samples`` (indexed by the global k);
    ``delay``: 0 or 1 sample; ``u_max``: saturation (``inf``: none).

    Chunks: ``carry`` (:data:`NCARRY` floats, all 0 at the start; None: one call, from the start) holds
    the sample ``k`` to start from and the controller's state there (``z`` or ``w``, ``q``, ``u_{k-1}``,
    the step size). The call ends with :data:`PAUSED` at the first sample ``k`` after its start with
    ``k >= k_stop`` (``k_stop < 0``: none) or with ``chunk_rows`` dense rows in the buffer
    (``chunk_rows <= 0``: no limit), having written sample row ``k`` (computed again, to the same values,
    by the next call, which starts there) and not yet integrated its interval; ``carry`` then holds that
    sample's state. A chunked run computes every sample, step and row as one call does.
    ``samples``: ``(rows, NSAMPLE_COLS)``, row ``k - k_start`` for sample ``k``; it must hold the chunk's
    samples (``n_samples + 1`` rows for one call).
    ``adapt``: an adaptive compensation's start ``[eh_0, theta_s, theta_c]`` (None: the fixed compensation,
    compiled without this code): the compensation at each sample uses the factors, which
    :func:`fricobs.model.adaptive.digital_step` updates after it, with the position filter ``ya`` (started
    at ``y_0 - eh_0 / a``).
    Returns ``(status, k, nout, ts, ys, ks)``: ``k`` is the last sample written.
    """
    ev_kinds = np.array([X2], dtype=np.int64)
    ev_signs = np.empty(1)
    slip = len(model) == PLANT_SLIP  # a constant: numba prunes the other path of _interval
    work, coef, g_work = dopri5.workspace(x.shape[0], 1)
    k_start = 0
    if carry is not None:
        k_start = int(carry[C_K])
    y0 = measure(x[0], q, noise[0])
    z = xh0 - p[P.L] * y0
    u_prev = 0.0
    h = 0.0
    # further blocks (None: the thesis's controller, compiled without this code): (w0, q0, full, disc), w the
    # observer's state ([z] or [xh1, xh]), q0 the integral state, disc its discretization
    if blocks is not None:
        w, qi, full, disc = blocks[0].copy(), blocks[1], blocks[2], blocks[3]
        if not full:
            w[0] = xh0 - p[P.L] * y0
    if adapt is not None:
        ya, th_s, th_c = y0 - adapt[0] / p[P.ADAPT_LP], adapt[1], adapt[2]
        law = P.SMOOTH if p[P.MODEL] == P.SMOOTH else P.EVENT  # the digital rule: (4.2) itself, no band
    if k_start > 0:  # resume where the previous chunk paused
        if adapt is not None:
            ya, th_s, th_c = carry[C_A], carry[C_A + 1], carry[C_A + 2]
        z = carry[C_Z]
        u_prev = carry[C_UPREV]
        h = carry[C_H]
        if blocks is not None:
            qi = carry[C_Q]
            for i in range(w.shape[0]):
                w[i] = carry[C_W + i]
    for k in range(k_start, n_samples + 1):
        t_k = k * h_s
        y = measure(x[0], q, noise[k])
        j = k - k_start  # the row of this sample in the chunk's samples
        if blocks is None:
            xh, uc, fc, u = control(y, z, p)
        else:
            xh, uc, fc, u = control_blocks(y, w, qi, p, full)
            samples[j, S_XH1] = w[0] if full else 0.0
            samples[j, S_Q] = qi
        if adapt is not None:  # the compensation with the factors estimated so far
            fc = adaptive.compensation(uc, xh, th_s, th_c, p, law)
            u = uc + p[P.R] * fc
            samples[j, S_EH] = p[P.ADAPT_LP] * (y - ya)
            samples[j, S_THS] = th_s
            samples[j, S_THC] = th_c
        if x.shape[0] > 2:
            samples[j, S_Z] = x[2]
        if u > u_max:
            u = u_max
        elif u < -u_max:
            u = -u_max
        samples[j, S_X1] = x[0]
        samples[j, S_X2] = x[1]
        samples[j, S_XH] = xh
        samples[j, S_Y] = y
        samples[j, S_U] = u
        samples[j, S_UC] = uc
        samples[j, S_FC] = fc
        prog[0] = t_k
        if k == n_samples:
            return C.DONE, k, nout, ts, ys, ks
        if carry is not None and k > k_start and ((k_stop >= 0 and k >= k_stop) or
                                                  (chunk_rows > 0 and nout >= chunk_rows)):
            carry[C_K] = k
            carry[C_Z] = z
            carry[C_UPREV] = u_prev
            carry[C_H] = h
            if blocks is not None:
                carry[C_Q] = qi
                for i in range(w.shape[0]):
                    carry[C_W + i] = w[i]
            if adapt is not None:
                carry[C_A], carry[C_A + 1], carry[C_A + 2] = ya, th_s, th_c
            return PAUSED, k, nout, ts, ys, ks
        u_applied = u if delay == 0 else u_prev
        u_prev = u
        budget = max_steps - stats[C.STEPS]
        if budget <= 0:
            return C.TOO_MANY_STEPS, k, nout, ts, ys, ks
        if nout > max_rows:
            return C.OUTPUT_FULL, k, nout, ts, ys, ks
        span = (k + 1) * h_s - t_k
        status, h, nout, ts, ys, ks = _interval(x, span, min(h, span) if h > 0.0 else 0.0, u_applied, p, model,
                                                slip, method, rtol, atol, budget, dt_out, t_k, ts, ys, ks, nout,
                                                stats, prog, ev_kinds, ev_signs, work, coef, g_work)
        if status < 0:
            return status, k, nout, ts, ys, ks
        if blocks is None:
            z = observer_update(z, y, xh, h_s, zoh, p)
        else:
            observer_update_blocks(w, y, qi, disc)
            qi = qi + h_s * y  # q_{k+1} = q_k + h y_k
        if adapt is not None:
            ya, th_s, th_c = adaptive.digital_step(y, xh, uc, ya, th_s, th_c, h_s, p, law)
    return C.DONE, n_samples, nout, ts, ys, ks


@jit
def plant_friction(ts, ys, modes, us, p, out):
    """Friction along the dense plant output at the (global) times ``ts``: balancing ``u`` in stick, the slip
    branch in slip, LuGre's ``sigma0 z + sigma1 z'`` for a plant ``[x1, x2, z]``, else the smooth or
    switch law at ``(x2, u)``, Nm (a drifting friction's levels at each row's time)."""
    if p[P.DRIFT] != 0.0:
        for i in range(ys.shape[0]):
            _row_friction(ys[i], modes[i], us[i], adaptive.drifted(ts[i], p), out, i)
    else:
        for i in range(ys.shape[0]):
            _row_friction(ys[i], modes[i], us[i], p, out, i)


@kernel
def _row_friction(row, mode, u, p, out, i):
    """``out[i]``: the friction of one dense row (:func:`plant_friction`) with the record ``p``."""
    x2 = row[1]
    if row.shape[0] == 3:
        out[i] = fr.lugre(x2, row[2], p)[1]
    elif mode == KERNEL_STICK:
        out[i] = u
    elif mode == ROW_SLIP_POS or mode == ROW_SLIP_NEG:
        s = 1.0 if mode == ROW_SLIP_POS else -1.0
        out[i] = s * fr.stribeck_branch(x2, p, P.POS if s > 0.0 else P.NEG, s)
    else:
        out[i] = plant.friction(x2, u, p, p[P.MODEL])

