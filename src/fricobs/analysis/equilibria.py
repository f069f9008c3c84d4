"""Equilibrium sets of the non-smooth loop with scaled compensation (5.8)-(5.10), (4.38).

Equilibria have ``x2 = 0`` and ``x1 = -(b_obs + L J + n2)/n1 xh`` (5.9); with the
controller torque ``uc* = (b_obs + L J) xh`` they need (5.8)

    |uc* + r fc(uc*, xh)| <= Fs    (static level in the direction of u).

For ``xh > 0`` the torque ``u = (b_obs + L J) xh + r g+(xh)`` is positive, for
``xh < 0`` negative, so each side is one scalar condition

    m(xh) = (b_obs + L J) |xh| + r g(xh) - Fs(side) <= 0

on the side's own Stribeck curve and static level. ``m`` need not be monotone
(Stribeck dip, ``r > 1``, ``beta > 1``): every interval is found by a dense
scan plus root refinement, not assumed to touch the origin.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
from scipy.optimize import brentq

from ..model.friction import stribeck_curve
from ..model.layout import thesis_loop_only

SCAN = 4001  # grid points per side before refinement


@dataclass
class EquilibriumSet:
    empty: bool  # True if the set is only the origin
    intervals: list  # [xh_lo, xh_hi] (merged, including the origin where it touches)
    xh_min: float
    xh_max: float
    x1_min: float
    x1_max: float
    x1_per_xh: float  # x1 = -x1_per_xh ... see (5.9): x1 = -x1_per_xh * xh
    r: float
    L: float
    model: str
    note: str = ""

    def as_dict(self) -> dict:
        return asdict(self)

    @property
    def x1_max_abs(self) -> float:
        return max(abs(self.x1_min), abs(self.x1_max))


def side_margin(v, side, k, r):
    """``m(v)`` of one side at ``|v| = v > 0``; ``side`` is (Fs, Fc, vs, b, beta)."""
    Fs, Fc, vs, _, beta = side
    return k * v + r * stribeck_curve(v, Fs, Fc, vs, beta) - Fs


def side_intervals(side, k, r):
    """Intervals of ``|xh| > 0`` on one side where the equilibrium condition holds."""
    Fs, Fc, vs, _, beta = side
    # beyond v_hi the condition fails for sure: k v + r Fc > Fs
    v_hi = max((Fs - r * Fc) / k, 0.0) * 1.01 + 1e-12
    v = np.concatenate([np.geomspace(1e-12 * max(vs, v_hi), v_hi, SCAN // 2), np.linspace(0, v_hi, SCAN)[1:]])
    v = np.unique(v)
    m = side_margin(v, side, k, r)
    inside = m <= 0.0

    def root(a, b):
        return brentq(lambda x: side_margin(x, side, k, r), a, b, xtol=1e-15, rtol=1e-15)

    out = []
    i = 0
    n = len(v)
    while i < n:
        if not inside[i]:
            i += 1
            continue
        j = i
        while j + 1 < n and inside[j + 1]:
            j += 1
        lo = 0.0 if i == 0 else root(v[i - 1], v[i])
        hi = v[j] if j == n - 1 else root(v[j], v[j + 1])
        out.append([lo, hi])
        i = j + 1
    # the set touches the origin if m(0+) <= 0
    if out and out[0][0] == 0.0 and side_margin(0.0, side, k, r) > 0.0:
        out[0][0] = v[0]
    return out


def equilibrium_set(cfg) -> EquilibriumSet:
    """All equilibria of the non-smooth loop of ``cfg`` (5.8)-(5.10), both sides."""
    thesis_loop_only(cfg, "the equilibrium set (5.8)-(5.10)")
    pos, neg = cfg.friction.sides()
    J, L, n1, n2 = cfg.plant.J, cfg.observer.L, cfg.controller.n1, cfg.controller.n2
    bo = cfg.observer_b()
    r = cfg.compensation.r
    k = bo + L * J
    slope = (bo + L * J + n2) / n1
    if cfg.friction.model == "smooth":
        return EquilibriumSet(True, [[0.0, 0.0]], 0.0, 0.0, 0.0, 0.0, slope, r, L, cfg.friction.label,
                              note="smooth friction: the origin is the unique equilibrium (section 3.3, r > 0)")
    plus = side_intervals(pos.as_tuple(), k, r)
    minus = [[-b, -a] for a, b in reversed(side_intervals(neg.as_tuple(), k, r))]
    pieces = minus + [[0.0, 0.0]] + plus
    merged = []
    for lo, hi in sorted(pieces):
        if merged and lo <= merged[-1][1]:
            merged[-1][1] = max(merged[-1][1], hi)
        else:
            merged.append([lo, hi])
    xh_min = min((lo for lo, _ in minus), default=0.0)
    xh_max = max((hi for _, hi in plus), default=0.0)
    empty = not plus and not minus
    x1_a, x1_b = -slope * xh_min, -slope * xh_max
    worst = max(abs(x1_a), abs(x1_b))
    note = "the set is only the origin" if empty else f"steady-state position error up to {worst:.6g} rad"
    return EquilibriumSet(empty, merged, xh_min, xh_max, min(x1_a, x1_b), max(x1_a, x1_b), slope, r, L,
                          cfg.friction.label, note=note)


def max_abs_x1_grid(J, L, n1, n2, bo, r, pos, neg, n_scan: int = 2001, iters: int = 60) -> np.ndarray:
    """Vectorised max |x1*| over arrays of gains (broadcast), for gain maps (figure 5.6).

    Uses the outermost point of each side: the largest ``|xh|`` where ``m <= 0``
    (scan, then bisection), times ``(b_obs + L J + n2)/n1``.
    """
    J, L, n1, n2, bo, r = np.broadcast_arrays(*(np.asarray(a, float) for a in (J, L, n1, n2, bo, r)))
    shape = J.shape
    flat = [a.reshape(-1) for a in (J, L, n1, n2, bo, r)]
    out = np.empty(J.size)
    # blocks of grid points keep the scan's temporaries small (about 4 MB each), whatever the grid size
    for start in range(0, J.size, GRID_BLOCK):
        block = [a[start:start + GRID_BLOCK] for a in flat]
        out[start:start + GRID_BLOCK] = _max_abs_x1_block(*block, pos, neg, n_scan, iters)
    return out.reshape(shape)


GRID_BLOCK = 256  # grid points per block of max_abs_x1_grid


def _max_abs_x1_block(J, L, n1, n2, bo, r, pos, neg, n_scan, iters):
    k = bo + L * J
    best = np.zeros(k.shape)
    for side in (pos, neg):
        Fs, Fc, vs, _, beta = side
        v_hi = np.maximum((Fs - r * Fc) / k, 0.0) * 1.01 + 1e-12
        s = np.linspace(0.0, 1.0, n_scan)[1:]
        v = v_hi[..., None] * s
        m = k[..., None] * v + r[..., None] * stribeck_curve(v, Fs, Fc, vs, beta) - Fs
        inside = m <= 0.0
        has = inside.any(axis=-1)
        last = n_scan - 2 - np.argmax(inside[..., ::-1], axis=-1)
        lo = np.take_along_axis(v, last[..., None], axis=-1).squeeze(-1)
        hi = lo + v_hi / (n_scan - 1)
        for _ in range(iters):
            mid = 0.5 * (lo + hi)
            ok = k * mid + r * stribeck_curve(mid, Fs, Fc, vs, beta) - Fs <= 0.0
            lo = np.where(ok, mid, lo)
            hi = np.where(ok, hi, mid)
        best = np.maximum(best, np.where(has, lo, 0.0))
    return best * (bo + L * J + n2) / n1
