"""Drifting friction and adaptive compensation (docs/adaptive.md): the plant's friction levels at a time,
and the compensation whose levels are estimated on line.

**Drift** (``friction.drift``): the plant's levels are ``p0 (1 + (k - 1) s(t))`` with the shape
``s = 1 - exp(-t / tau)`` (warm-up) or ``s = sin(2 pi t / tau)`` (sine), a factor ``k`` each for ``Fs``,
``Fc`` and ``b`` of both sides. :func:`drifted` is the record with the plant's sets at a time; every friction
law reads it in place of the nominal record, and the compensation keeps its own (nominal) sets.

**Adaptation** (``compensation.adapt``): the compensation is linear in the factors ``theta = (theta_s,
theta_c)`` on its levels ``Fs`` and ``Fc``, ``fc = theta_s phi_s(uc, xh) + theta_c phi_c(xh)``
(:func:`regressor`), and they follow the gradient law::

    eh'      = a (x2 - xh - eh)                       the observer error e, filtered (bandwidth a)
    theta_s' = -gamma_s r phi_s dz(eh) - sigma (theta_s - 1)
    theta_c' = -gamma_c r phi_c dz(eh) - sigma (theta_c - 1)

projected onto ``[lower, upper]`` (a factor at a bound stops there while the law pushes it out). ``eh`` is
what the controller computes from the measurement alone: with a position filter ``ya' = xh + a (y - ya)``
its innovation ``a (y - ya)`` obeys the first line (``y' = x2``), so no state but ``y``, ``xh`` and ``uc`` is
read. ``dz`` is the dead zone, ``sigma`` the leakage. With ``eh = e`` the law makes ``V = J e^2 / 2 +
theta~' G^-1 theta~ / 2`` (``theta~`` the error of ``r theta`` against the true levels) decrease wherever the
observer error alone would (``L > L_c``): the cross term ``e r theta~' phi`` of ``J e'`` cancels.
"""

from __future__ import annotations

import math

import numpy as np
from numba.cpython.unsafe.tuple import tuple_setitem
from numba.extending import overload

from .._jit import kernel
from ..params import (
    ADAPT_DEAD,
    ADAPT_LEAK,
    ADAPT_LP,
    BETA,
    CNEG,
    CPOS,
    DRIFT,
    DRIFT_B,
    DRIFT_FC,
    DRIFT_FS,
    DRIFT_TAU,
    EPS,
    ETA,
    FC,
    FS,
    GAMMA_C,
    GAMMA_S,
    KA_B,
    KA_FC,
    KA_FS,
    NEG,
    NPAR,
    POS,
    SMOOTH,
    SWITCH,
    T_A,
    T_ORIGIN,
    THETA_HI,
    THETA_LO,
    VS,
    B,
    R,
)
from . import friction as fr
from .layout import BLOCK_STATES

STATES = BLOCK_STATES["compensation.adapt"]
"""The adaptation's states: the filtered observer error ``eh`` and the factors ``theta.Fs``, ``theta.Fc``."""


@kernel
def shape(t, p):
    """``s(t)`` of the drift at the integrator's local time ``t`` (the global time is ``t + p[T_ORIGIN]``); 0
    without drift."""
    code = p[DRIFT]
    tg = t + p[T_ORIGIN]
    if code == 1.0:
        return -math.expm1(-tg / p[DRIFT_TAU])
    if code == 2.0:
        return math.sin(2.0 * math.pi * tg / p[DRIFT_TAU])
    if code == 3.0:  # a table's linear piece, held at its ends
        return min(max((tg - p[T_A]) / p[DRIFT_TAU], 0.0), 1.0)
    return 0.0


@kernel
def factors(t, p):
    """``(k_Fs, k_Fc, k_b)`` at local time ``t``: ``1 + (k - 1) s(t)``, or along a table's piece from its
    start factors ``KA_*`` to its end factors."""
    s = shape(t, p)
    if p[DRIFT] == 3.0:
        return (p[KA_FS] + (p[DRIFT_FS] - p[KA_FS]) * s, p[KA_FC] + (p[DRIFT_FC] - p[KA_FC]) * s,
                p[KA_B] + (p[DRIFT_B] - p[KA_B]) * s)
    return 1.0 + (p[DRIFT_FS] - 1.0) * s, 1.0 + (p[DRIFT_FC] - 1.0) * s, 1.0 + (p[DRIFT_B] - 1.0) * s


@kernel
def drifted(t, p):
    """The record ``p`` as an array with the plant's sets (both sides) at local time ``t``: ``Fs``, ``Fc``
    and ``b`` times ``1 + (k - 1) s(t)``. The compensation's sets keep their nominal levels."""
    q = np.empty(NPAR)
    for i in range(NPAR):
        q[i] = p[i]
    q[DRIFT] = 0.0  # a record of fixed levels (read at this time)
    ks, kc, kb = factors(t, p)
    for off in (POS, NEG):
        q[off + FS] = p[off + FS] * ks
        q[off + FC] = p[off + FC] * kc
        q[off + B] = p[off + B] * kb
    return q


def at_time(p, origin):
    """The record tuple ``p`` with its :data:`~fricobs.params.T_ORIGIN` set to ``origin`` (the global time of
    an integrator call's local t = 0), in compiled code too (:func:`_at_time`)."""
    return p[:T_ORIGIN] + (origin,) + p[T_ORIGIN + 1:]


@overload(at_time)
def _at_time(p, origin):
    def impl(p, origin):
        return tuple_setitem(p, T_ORIGIN, origin)

    return impl


@kernel
def clip(theta, p):
    """A factor inside the bounds ``[lower, upper]``."""
    return min(max(theta, p[THETA_LO]), p[THETA_HI])


@kernel
def regressor(uc, xh, p, law):
    """``(phi_s, phi_c)``, Nm: the compensation of ``law`` at the estimate ``xh`` split by its two levels, so
    that ``theta_s phi_s + theta_c phi_c`` is the compensation with the levels ``theta_s Fs`` and ``theta_c
    Fc`` of the compensation's sets (and ``theta = 1`` the nominal one). Smooth (3.1): the atan factor times
    ``Fs E`` and ``Fc (1 - E)``, ``E = exp(-(|xh|/vs)^beta)``; rule (4.2): ``sgn(xh)`` in place of the atan
    factor, and ``(Fs sgn(uc), 0)`` at ``xh = 0`` (the switch treatment: on its band ``|xh| <= eta``)."""
    if law == SMOOTH:
        sig = fr.TWO_OVER_PI * math.atan(p[EPS] * xh)
    elif xh == 0.0 or (law == SWITCH and abs(xh) <= p[ETA]):
        return p[fr.side_of(uc, CPOS, CNEG) + FS] * fr.sgn(uc), 0.0
    else:
        sig = fr.sgn(xh)
    off = fr.side_of(xh, CPOS, CNEG)
    s = abs(xh) / p[off + VS]
    if p[off + BETA] != 1.0:
        s = s ** p[off + BETA]
    e = math.exp(-s)
    return p[off + FS] * e * sig, -p[off + FC] * math.expm1(-s) * sig


@kernel
def compensation(uc, xh, theta_s, theta_c, p, law):
    """The compensation with the estimated factors (clipped to their bounds), Nm."""
    phi_s, phi_c = regressor(uc, xh, p, law)
    return clip(theta_s, p) * phi_s + clip(theta_c, p) * phi_c


@kernel
def dead_zone(v, p):
    """``v`` with the dead zone ``|v| <= d`` removed (continuous: ``v - d sgn(v)`` outside it)."""
    d = p[ADAPT_DEAD]
    if v > d:
        return v - d
    if v < -d:
        return v + d
    return 0.0


@kernel
def projected(theta, rate, p):
    """``rate`` of a factor, stopped at a bound it would leave."""
    if (theta >= p[THETA_HI] and rate > 0.0) or (theta <= p[THETA_LO] and rate < 0.0):
        return 0.0
    return rate


@kernel
def rates(uc, xh, eh, theta_s, theta_c, p, law):
    """``(theta_s', theta_c')`` of the adaptation law (the module notes) given the filtered error ``eh``."""
    phi_s, phi_c = regressor(uc, xh, p, law)
    drive = p[R] * dead_zone(eh, p)
    leak = p[ADAPT_LEAK]
    ds = -p[GAMMA_S] * phi_s * drive - leak * (theta_s - 1.0)
    dc = -p[GAMMA_C] * phi_c * drive - leak * (theta_c - 1.0)
    return projected(theta_s, ds, p), projected(theta_c, dc, p)


@kernel
def filter_rate(x2, xh, eh, p):
    """``eh' = a (x2 - xh - eh)``: the innovation of the position filter ``ya' = xh + a (y - ya)``, 1/s^2 rad."""
    return p[ADAPT_LP] * (x2 - xh - eh)


@kernel
def digital_step(y, xh, uc, ya, theta_s, theta_c, h, p, law):
    """One sample of the adaptation in a digital controller (sample interval ``h``, ``y`` and ``xh`` held over
    it): ``(ya, theta_s, theta_c)`` at the next sample. The position filter is discretized exactly
    (``ya' = xh + a (y - ya)`` with ``y``, ``xh`` held), the factors by one Euler step of their law at this
    sample's ``eh = a (y - ya)``, then clipped to their bounds."""
    a = p[ADAPT_LP]
    eh = a * (y - ya)
    ds, dc = rates(uc, xh, eh, theta_s, theta_c, p, law)
    target = y + xh / a
    ya_next = target - (target - ya) * math.exp(-a * h)
    return ya_next, clip(theta_s + h * ds, p), clip(theta_c + h * dc, p)
