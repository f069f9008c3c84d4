"""Friction models and compensation rules, as scalar compiled kernels.

Every function takes the parameter record ``p`` of :mod:`fricobs.params`.
Side selection: a positive velocity uses the ``positive`` set, a negative one
the ``negative`` set (Table 2.1); symmetric friction has equal sets. The
compensation rules (``comp_*``, :func:`model_compensation`) read the
compensation's own sets (``CPOS``/``CNEG``, ``compensation.model``; the plant's
sets when that key is absent), the friction laws the plant's.

The *mean slopes* ``(f(c) - f(c - e)) / e`` are evaluated without
cancellation, so that the observer-error dynamics in error coordinates keep
``e = 0`` exactly invariant and stay accurate for ``|e|`` down to the
smallest floating-point numbers (docs/numerics.md, 'Error and log-error coordinates').
"""

from __future__ import annotations

import math

import numpy as np

from .._jit import jit, kernel
from ..params import BETA, CNEG, CPOS, EPS, ETA, FC, FS, NEG, POS, SIGMA0, SIGMA1, VS

STATES = ()  # = layout.BLOCK_STATES["friction.static"]
"""Static friction laws have no state (the dynamic law, LuGre, adds its bristle state ``z``)."""

TWO_OVER_PI = 2.0 / math.pi


@kernel
def side_of(v, pos, neg):
    """Offset of the set of the pair ``(pos, neg)`` for velocity ``v`` (``v = 0``: positive)."""
    return neg if v < 0.0 else pos


@kernel
def side(v):
    """Offset of the plant's parameter set for velocity ``v`` (``v = 0``: positive)."""
    return side_of(v, POS, NEG)


@kernel
def sgn(x):
    if x > 0.0:
        return 1.0
    if x < 0.0:
        return -1.0
    return 0.0


@kernel
def _atan_ratio(z):
    """``atan(z) / z``, equal to 1 at ``z = 0``."""
    if abs(z) < 1e-4:
        z2 = z * z
        return 1.0 - z2 / 3.0 + z2 * z2 / 5.0
    return math.atan(z) / z


@kernel
def _pow_ratio(t, beta):
    """``((1 + t)^beta - 1) / t``, equal to ``beta`` at ``t = 0``."""
    if abs(t) < 1e-8:
        return beta * (1.0 + 0.5 * (beta - 1.0) * t)
    return math.expm1(beta * math.log1p(t)) / t


# ---------------------------------------------------------------- Stribeck (2.2)


def stribeck_curve(v, Fs, Fc, vs, beta):
    """The Stribeck curve (2.2) on arrays (numpy; the analyses' vectorised form of :func:`stribeck`), Nm."""
    return Fc + (Fs - Fc) * np.exp(-((np.abs(v) / vs) ** beta))


@kernel
def stribeck(v, p, off):
    """Stribeck curve (2.2), ``g(v) = Fc + (Fs - Fc) exp(-(|v|/vs)^beta)``, Nm."""
    s = abs(v) / p[off + VS]
    beta = p[off + BETA]
    if beta != 1.0:
        s = s**beta
    return p[off + FC] + (p[off + FS] - p[off + FC]) * math.exp(-s)


@jit
def stribeck_slope(v, p, off):
    """``dg/dv`` of (2.2) as printed in (A.1), Nms/rad; 0 at ``v = 0``.

    ``-sgn(v) (beta/vs) (|v|/vs)^(beta-1) (Fs - Fc) exp(-(|v|/vs)^beta)``.
    """
    if v == 0.0:
        return 0.0
    beta = p[off + BETA]
    s = abs(v) / p[off + VS]
    dF = p[off + FS] - p[off + FC]
    if beta == 1.0:
        mag = dF / p[off + VS] * math.exp(-s)
    else:
        mag = beta / p[off + VS] * s ** (beta - 1.0) * dF * math.exp(-(s**beta))
    return -mag if v > 0.0 else mag


@kernel
def stribeck_pair(c, e, p, off):
    """``(g(c), g(c - e), (g(c) - g(c - e)) / e)`` on one side, sharing the exponentials.

    Requires ``c != 0`` and ``c - e`` of the sign of ``c``; the mean slope is
    formed without cancellation and is ``g'(c)`` for ``e = 0``.
    """
    beta = p[off + BETA]
    vs = p[off + VS]
    sig = 1.0 if c > 0.0 else -1.0
    ac = abs(c)
    if beta == 1.0:
        sc = ac / vs
        ds_de = -sig / vs
    else:
        sc = (ac / vs) ** beta
        t = -sig * e / ac  # |c - e| = |c| (1 + t)
        ds_de = sc * _pow_ratio(t, beta) * (-sig / ac)
    ds = ds_de * e  # (|c-e|/vs)^beta - (|c|/vs)^beta
    dF = p[off + FS] - p[off + FC]
    ec = math.exp(-sc)
    # exp(-ds) - 1, and its ratio to -ds, from one expm1 (series for tiny ds)
    if abs(ds) < 1e-5:
        ratio = 1.0 - ds * (0.5 - ds / 6.0)  # expm1(-ds)/(-ds)
        em = -ds * ratio
    else:
        em = math.expm1(-ds)
        ratio = em / -ds
    Fc = p[off + FC]
    # g(c) - g(c-e) = dF exp(-sc) (1 - exp(-ds)) = dF exp(-sc) ds ratio
    return Fc + dF * ec, Fc + dF * ec * (1.0 + em), dF * ec * ratio * ds_de


@jit
def stribeck_mean_slope(c, e, p, off):
    """``(g(c) - g(c - e)) / e`` for ``c`` and ``c - e`` on one side, no cancellation.

    Requires ``c != 0`` and ``c - e`` of the sign of ``c``; ``e = 0`` gives
    ``g'(c)``.
    """
    return stribeck_pair(c, e, p, off)[2]


@kernel
def stribeck_branch(v, p, off, sign):
    """Stribeck curve of the branch ``sign`` continued smoothly across ``v = 0``.

    On the branch, ``g`` uses ``s = sign v / vs``; for ``beta = 1`` the
    exponential is continued analytically (``exp(-s)``), so the field stays
    smooth while a step overshoots the switching surface before the event is
    located.
    """
    s = sign * v / p[off + VS]
    beta = p[off + BETA]
    ex = -s if beta == 1.0 else -(abs(s) ** beta)
    return p[off + FC] + (p[off + FS] - p[off + FC]) * np.exp(ex)


@kernel
def same_side(c, a):
    """True if ``c`` and ``a`` are both nonzero and of one sign."""
    return (c > 0.0 and a > 0.0) or (c < 0.0 and a < 0.0)


# ------------------------------------------------------------ smooth model (3.1)


@jit
def smooth_of(v, p, pos, neg):
    """Smooth friction (3.1), ``f(v) = (2/pi) g(v) atan(eps v)``, with the sets ``(pos, neg)``, Nm."""
    return TWO_OVER_PI * stribeck(v, p, side_of(v, pos, neg)) * math.atan(p[EPS] * v)


@jit
def smooth(v, p):
    """Smooth friction (3.1) with the plant's sets, Nm."""
    return smooth_of(v, p, POS, NEG)


@jit
def smooth_slope(v, p):
    """``f'(v)`` of (3.1), see (3.11), Nms/rad."""
    off = side(v)
    eps = p[EPS]
    ev = eps * v
    return TWO_OVER_PI * (
        stribeck_slope(v, p, off) * math.atan(ev) + eps * stribeck(v, p, off) / (1.0 + ev * ev)
    )


@kernel
def smooth_mean_slope_and_value(c, e, p):
    """``((f(c) - f(c - e)) / e, f(c))`` of (3.1) without cancellation.

    ``e = 0`` gives ``f'(c)``; the limit is continuous, so ``e`` may underflow.
    """
    if e == 0.0:
        return smooth_slope(c, p), smooth(c, p)
    a = c - e
    if not same_side(c, a):
        fc_ = smooth(c, p)
        return (fc_ - smooth(a, p)) / e, fc_  # no cancellation across zero
    off = side(c)
    eps = p[EPS]
    den = 1.0 + eps * eps * a * c  # > 0 on one side
    # atan(eps c) - atan(eps a) = atan(eps e / den)
    datan_de = _atan_ratio(eps * e / den) * eps / den
    g_c, g_a, dg_de = stribeck_pair(c, e, p, off)
    at = math.atan(eps * c)
    return TWO_OVER_PI * (dg_de * at + g_a * datan_de), TWO_OVER_PI * g_c * at


@jit
def smooth_mean_slope(c, e, p):
    """``(f(c) - f(c - e)) / e`` of (3.1) without cancellation, Nms/rad.

    ``e = 0`` gives ``f'(c)``; the limit is continuous, so ``e`` may underflow.
    """
    return smooth_mean_slope_and_value(c, e, p)[0]


# ------------------------------------------------- non-smooth model (4.1)/(4.2)


@jit
def slip_of(v, p, pos, neg):
    """Slip friction ``g(v) sgn(v)`` of (4.1) for ``v != 0`` with the sets ``(pos, neg)``, Nm."""
    return stribeck(v, p, side_of(v, pos, neg)) * sgn(v)


@jit
def slip(v, p):
    """Slip friction ``g(v) sgn(v)`` of (4.1) for ``v != 0``, Nm."""
    return slip_of(v, p, POS, NEG)


@jit
def slip_slope(v, p):
    """``d/dv [g(v) sgn(v)]`` for ``v != 0``, Nms/rad (negative: Stribeck)."""
    return stribeck_slope(v, p, side(v)) * sgn(v)


@jit
def static_level_of(direction, p, pos, neg):
    """Static level ``Fs`` of the sets ``(pos, neg)`` in the direction ``sgn(direction)``, Nm."""
    return p[side_of(direction, pos, neg) + FS]


@jit
def static_level(direction, p):
    """Static level ``Fs`` in the direction ``sgn(direction)``, Nm."""
    return static_level_of(direction, p, POS, NEG)


@jit
def nonsmooth(u, v, p):
    """Actual friction (4.1): ``sat(u)`` at ``Fs`` in stick, ``g(v) sgn(v)`` in slip."""
    if v == 0.0:
        level = static_level(u, p)
        return min(abs(u), level) * sgn(u)
    return slip(v, p)


@jit
def compensation_of(uc, v, p, pos, neg):
    """Compensation rule (4.2) with the sets ``(pos, neg)``: ``Fs sgn(uc)`` at ``v = 0``, else ``g(v) sgn(v)``."""
    if v == 0.0:
        return static_level_of(uc, p, pos, neg) * sgn(uc)
    return slip_of(v, p, pos, neg)


@jit
def compensation(uc, v, p):
    """Compensation rule (4.2) with the plant's sets."""
    return compensation_of(uc, v, p, POS, NEG)


@jit
def switch(u, v, p):
    """Switch model (4.50) with band half-width ``eta``; stick means ``|u| <= Fs``."""
    if abs(v) > p[ETA]:
        return slip(v, p)
    level = static_level(u, p)
    if abs(u) <= level:
        return u
    return level * sgn(u)


@jit
def switch_compensation_of(uc, v, p, pos, neg):
    """Compensation for the switch model (4.52) with the sets ``(pos, neg)``."""
    if abs(v) > p[ETA]:
        return slip_of(v, p, pos, neg)
    return static_level_of(uc, p, pos, neg) * sgn(uc)


@jit
def switch_compensation(uc, v, p):
    """Compensation for the switch model (4.52) with the plant's sets."""
    return switch_compensation_of(uc, v, p, POS, NEG)


# ------------------------------------ compensation by the compensation's own model (compensation.model)


@jit
def comp_smooth(v, p):
    """Smooth compensation (3.1) with the compensation's sets, ``(2/pi) g_c(v) atan(eps v)``, Nm."""
    return smooth_of(v, p, CPOS, CNEG)


@jit
def model_compensation(uc, v, p):
    """Rule (4.2) with the compensation's sets: ``Fs sgn(uc)`` at ``v = 0``, else ``g_c(v) sgn(v)``, Nm."""
    return compensation_of(uc, v, p, CPOS, CNEG)


@jit
def model_switch_compensation(uc, v, p):
    """Rule (4.52) with the compensation's sets (band half width ``eta``), Nm."""
    return switch_compensation_of(uc, v, p, CPOS, CNEG)


# ------------------------------------------------------------ LuGre (docs/further.md)


@kernel
def lugre(x2, z, p):
    """``(z', f)`` of the LuGre model (Canudas de Wit et al., IEEE TAC 1995) with the Stribeck curve (2.2)
    of the side ``x2`` is on: ``z' = x2 - sigma0 |x2| z / g(x2)``, ``f = sigma0 z + sigma1 z'`` (rad/s, Nm;
    the viscous part ``b x2`` is the plant's, as for the static laws). At constant velocity ``z`` settles
    at ``g(v) sgn(v) / sigma0`` and ``f`` at the static law ``g(v) sgn(v)``."""
    g = stribeck(x2, p, side(x2))
    dz = x2 - p[SIGMA0] * abs(x2) * z / g
    return dz, p[SIGMA0] * z + p[SIGMA1] * dz
