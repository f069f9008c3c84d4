"""Friction models and compensation rules, as scalar compiled kernels.

Every function takes the parameter record ``p`` of :mod:`fricobs.params`.
Side selection: a positive velocity uses the ``positive`` set, a negative one
the ``negative`` set (Table 2.1); symmetric friction has equal sets.

The *mean slopes* ``(f(c) - f(c - e)) / e`` are evaluated without
cancellation, so that the observer-error dynamics in error coordinates keep
``e = 0`` exactly invariant and stay accurate for ``|e|`` down to the
smallest floating-point numbers (DESIGN.md section 2).
"""

from __future__ import annotations

import math

from ._jit import jit
from .params import BETA, EPS, ETA, FC, FS, NEG, POS, VS

TWO_OVER_PI = 2.0 / math.pi


@jit
def side(v):
    """Offset of the parameter set for velocity ``v`` (``v = 0``: positive)."""
    return NEG if v < 0.0 else POS


@jit
def sgn(x):
    if x > 0.0:
        return 1.0
    if x < 0.0:
        return -1.0
    return 0.0


@jit
def _expm1_ratio(x):
    """``expm1(x) / x``, equal to 1 at ``x = 0``."""
    if abs(x) < 1e-5:
        return 1.0 + x * (0.5 + x / 6.0)
    return math.expm1(x) / x


@jit
def _atan_ratio(z):
    """``atan(z) / z``, equal to 1 at ``z = 0``."""
    if abs(z) < 1e-4:
        z2 = z * z
        return 1.0 - z2 / 3.0 + z2 * z2 / 5.0
    return math.atan(z) / z


@jit
def _pow_ratio(t, beta):
    """``((1 + t)^beta - 1) / t``, equal to ``beta`` at ``t = 0``."""
    if abs(t) < 1e-8:
        return beta * (1.0 + 0.5 * (beta - 1.0) * t)
    return math.expm1(beta * math.log1p(t)) / t


# ---------------------------------------------------------------- Stribeck (2.2)


@jit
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


@jit
def stribeck_mean_slope(c, e, p, off):
    """``(g(c) - g(c - e)) / e`` for ``c`` and ``c - e`` on one side, no cancellation.

    Requires ``c != 0`` and ``c - e`` of the sign of ``c``; ``e = 0`` gives
    ``g'(c)``.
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
    # g(c) - g(c-e) = dF exp(-sc) (1 - exp(-ds)) = dF exp(-sc) ds * (-expm1(-ds)/ds)
    return dF * math.exp(-sc) * _expm1_ratio(-ds) * ds_de


@jit
def same_side(c, a):
    """True if ``c`` and ``a`` are both nonzero and of one sign."""
    return (c > 0.0 and a > 0.0) or (c < 0.0 and a < 0.0)


# ------------------------------------------------------------ smooth model (3.1)


@jit
def smooth(v, p):
    """Smooth friction (3.1), ``f(v) = (2/pi) g(v) atan(eps v)``, Nm."""
    return TWO_OVER_PI * stribeck(v, p, side(v)) * math.atan(p[EPS] * v)


@jit
def smooth_slope(v, p):
    """``f'(v)`` of (3.1), see (3.11), Nms/rad."""
    off = side(v)
    eps = p[EPS]
    ev = eps * v
    return TWO_OVER_PI * (
        stribeck_slope(v, p, off) * math.atan(ev) + eps * stribeck(v, p, off) / (1.0 + ev * ev)
    )


@jit
def smooth_mean_slope(c, e, p):
    """``(f(c) - f(c - e)) / e`` of (3.1) without cancellation, Nms/rad.

    ``e = 0`` gives ``f'(c)``; the limit is continuous, so ``e`` may underflow.
    """
    if e == 0.0:
        return smooth_slope(c, p)
    a = c - e
    if not same_side(c, a):
        return (smooth(c, p) - smooth(a, p)) / e  # no cancellation across zero
    off = side(c)
    eps = p[EPS]
    den = 1.0 + eps * eps * a * c  # > 0 on one side
    # atan(eps c) - atan(eps a) = atan(eps e / den)
    datan_de = _atan_ratio(eps * e / den) * eps / den
    dg_de = stribeck_mean_slope(c, e, p, off)
    return TWO_OVER_PI * (dg_de * math.atan(eps * c) + stribeck(a, p, off) * datan_de)


# ------------------------------------------------- non-smooth model (4.1)/(4.2)


@jit
def slip(v, p):
    """Slip friction ``g(v) sgn(v)`` of (4.1) for ``v != 0``, Nm."""
    return stribeck(v, p, side(v)) * sgn(v)


@jit
def slip_slope(v, p):
    """``d/dv [g(v) sgn(v)]`` for ``v != 0``, Nms/rad (negative: Stribeck)."""
    return stribeck_slope(v, p, side(v)) * sgn(v)


@jit
def static_level(direction, p):
    """Static level ``Fs`` in the direction ``sgn(direction)``, Nm."""
    return p[side(direction) + FS]


@jit
def nonsmooth(u, v, p):
    """Actual friction (4.1): ``sat(u)`` at ``Fs`` in stick, ``g(v) sgn(v)`` in slip."""
    if v == 0.0:
        level = static_level(u, p)
        return min(abs(u), level) * sgn(u)
    return slip(v, p)


@jit
def compensation(uc, v, p):
    """Compensation rule (4.2): ``Fs sgn(uc)`` at ``v = 0``, else ``g(v) sgn(v)``."""
    if v == 0.0:
        return static_level(uc, p) * sgn(uc)
    return slip(v, p)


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
def switch_compensation(uc, v, p):
    """Compensation for the switch model (4.52)."""
    if abs(v) > p[ETA]:
        return slip(v, p)
    return static_level(uc, p) * sgn(uc)
