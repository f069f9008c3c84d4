"""Steady-state classification of a trajectory: at rest (origin or an
equilibrium set), periodic (Poincare section x2 = 0 downward, or x1 at its mid-level), unresolved."""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from ..model.layout import Layout
from ..model.loop import LAYOUT as LOOP_LAYOUT

REST_VELOCITY = 1e-6  # rad/s: max |x2| over the tail to count as at rest
REST_POSITION = 1e-6  # rad: |x1| at rest below this counts as the origin
PERIOD_RTOL = 1e-3  # relative spread of return times and section points


@dataclass
class SteadyState:
    classification: str  # rest_origin | rest_set | periodic | unresolved
    x1_final: float
    xh_final: float
    e_final: float
    x1_max_abs: float  # over the tail
    steady_state_error: float | None  # |x1| at rest
    period: float | None
    tail: float

    def as_dict(self) -> dict:
        return asdict(self)


def _section(t, x1, x2):
    """Downward crossings of x2 = 0: times and x1 there (linear interpolation)."""
    s = np.nonzero((x2[:-1] > 0.0) & (x2[1:] <= 0.0))[0]
    w = x2[s] / (x2[s] - x2[s + 1])
    return t[s] + w * (t[s + 1] - t[s]), x1[s] + w * (x1[s + 1] - x1[s])


def _level_section(t, x1, x2, level):
    """Downward crossings of x1 = ``level``: times and x2 there.

    Between two rows, x1 is the cubic Hermite interpolant of x1 and its
    derivative x2 at both ends (error O(dt^4)), so a coarse output grid
    (``simulation.output_dt``) still gives return times to a small fraction of
    the grid step, and x2 there is the cubic through the four rows around the
    crossing. Both are smooth there: the friction kink is at x2 = 0, where x1
    turns, not where it passes its mid-level.
    """
    s = np.nonzero((x1[:-1] > level) & (x1[1:] <= level))[0]
    dt = t[s + 1] - t[s]
    a, b = x1[s] - level, x1[s + 1] - level
    da, db = x2[s] * dt, x2[s + 1] * dt
    # Hermite basis in theta on [0, 1]: value p(theta) and slope p'(theta) (per unit theta)
    th = a / (a - b)
    for _ in range(8):  # Newton from the linear guess; the cubic is monotone enough near the root
        h00 = (1 + 2 * th) * (1 - th) ** 2
        h10 = th * (1 - th) ** 2
        h01 = th**2 * (3 - 2 * th)
        h11 = th**2 * (th - 1)
        val = h00 * a + h10 * da + h01 * b + h11 * db
        slope = (6 * th**2 - 6 * th) * a + (3 * th**2 - 4 * th + 1) * da + (6 * th - 6 * th**2) * b \
            + (3 * th**2 - 2 * th) * db
        with np.errstate(divide="ignore", invalid="ignore"):
            step = np.where(slope != 0.0, val / slope, 0.0)
        th = np.clip(th - step, 0.0, 1.0)
    tc = t[s] + th * dt
    # x2 there: the cubic through the four rows around the crossing (x2 is smooth there too)
    j = np.clip(s - 1, 0, max(len(t) - 4, 0))
    vc = np.zeros(len(s))
    if len(t) >= 4:
        for m in range(4):
            w = np.ones(len(s))
            for q in range(4):
                if q != m:
                    w *= (tc - t[j + q]) / (t[j + m] - t[j + q])
            vc += w * x2[j + m]
    return tc, vc


def _periodic(tc, xc, scale):
    """``(k, mean period)`` if the section returns ``(tc, xc)`` repeat every k crossings (the
    smallest k of 1..4), else ``(5, None)``."""
    for k in (1, 2, 3, 4):  # orbits that cross the section k times per period
        if len(tc) < 2 * k + 2:
            break
        periods = tc[k:] - tc[:-k]
        points = xc[k:] - xc[:-k]
        T = float(np.mean(periods))
        if np.ptp(periods) <= PERIOD_RTOL * T and np.max(np.abs(points)) <= PERIOD_RTOL * max(scale, 1e-300):
            return k, T
    return 5, None


def classify(t, x, e, tail: float | None = None, grid: bool = False, layout: Layout = LOOP_LAYOUT) -> SteadyState:
    """Classify the last ``tail`` seconds (default: the second half) of a run.

    ``x``: the states of ``layout`` (read by name: position ``x1``, velocity ``x2``, estimate ``xh``).
    ``grid``: the rows are an output grid (``simulation.output_dt``), not every accepted step;
    periodicity is then also tested on the mid-level section of x1, which a coarse grid resolves.
    """
    t_end = float(t[-1])
    tail = 0.5 * (t_end - float(t[0])) if tail is None else min(float(tail), t_end - float(t[0]))
    sel = t >= t_end - tail
    x1_all, x2_all = layout.columns(x, "x1", "x2")
    x1, x2 = x1_all[sel], x2_all[sel]
    x1_end = float(x1_all[-1])
    x1_max = float(np.max(np.abs(x1))) if x1.size else abs(x1_end)
    common = dict(x1_final=x1_end, xh_final=layout.final(x, "xh"), e_final=float(e[-1]), x1_max_abs=x1_max,
                  tail=tail)
    if x2.size and np.max(np.abs(x2)) <= REST_VELOCITY and np.ptp(x1) <= REST_POSITION:
        kind = "rest_origin" if abs(x1_end) <= REST_POSITION else "rest_set"
        return SteadyState(kind, steady_state_error=abs(x1_end), period=None, **common)
    # the section x2 = 0 (downward), accurate where every step is kept (steps are small at the
    # stick/slip kink); on an output grid also the mid-level of x1 (downward): the kink spoils
    # interpolation at x2 = 0 and grid aliasing can fake a multiple of the period there. The one
    # that repeats after fewer crossings wins, x2 = 0 on a tie
    k, T = _periodic(*_section(t[sel], x1, x2), x1_max)
    if grid and k > 1 and x1.size:
        tc, vc = _level_section(t[sel], x1, x2, 0.5 * (np.max(x1) + np.min(x1)))
        k_level, T_level = _periodic(tc, vc, float(np.max(np.abs(x2))))
        if k_level < k:
            T = T_level
    if T is not None:
        return SteadyState("periodic", steady_state_error=None, period=T, **common)
    return SteadyState("unresolved", steady_state_error=None, period=None, **common)


@dataclass
class ArmSteadyState(SteadyState):
    """The steady state of an arm: each joint's (:func:`classify` on the joint's position error ``x1 - q_ref``,
    velocity and estimate) and the arm's verdict. The arm is ``rest_origin`` if every joint rests at its set
    point, ``rest_set`` if every joint rests and one is off it, ``periodic`` if a joint moves periodically and
    no joint is unresolved, else ``unresolved``. Its numbers are those of the joint with the largest position
    error over the tail (``x1_final``, ``xh_final``, ``e_final``, ``x1_max_abs``: that joint's position error and
    estimate), ``steady_state_error`` the largest joint's at rest, ``period`` the period of the moving joint with
    the largest amplitude."""

    joints: dict | None = None


def classify_arm(t, x, e, layout: Layout, q_ref, tail: float | None = None, grid: bool = False) -> ArmSteadyState:
    """Classify the last ``tail`` seconds of an arm's run, joint by joint (:class:`ArmSteadyState`)."""
    from ..model.layout import joints_of

    joints = joints_of(layout)
    per = {}
    for i, j in enumerate(joints):
        xj = LOOP_LAYOUT.stack(x1=layout.column(x, f"x1.{j}") - q_ref[i], x2=layout.column(x, f"x2.{j}"),
                               xh=layout.column(x, f"xh.{j}"))
        per[j] = classify(t, xj, np.asarray(e)[:, i], tail=tail, grid=grid)
    kinds = [s.classification for s in per.values()]
    if all(k.startswith("rest") for k in kinds):
        kind = "rest_origin" if all(k == "rest_origin" for k in kinds) else "rest_set"
    elif "unresolved" in kinds:
        kind = "unresolved"
    else:
        kind = "periodic"
    worst = max(per.values(), key=lambda s: s.x1_max_abs)
    moving = [s for s in per.values() if s.classification == "periodic"]
    period = max(moving, key=lambda s: s.x1_max_abs).period if kind == "periodic" else None
    sse = max(s.steady_state_error for s in per.values()) if kind.startswith("rest") else None
    return ArmSteadyState(kind, x1_final=worst.x1_final, xh_final=worst.xh_final, e_final=worst.e_final,
                          x1_max_abs=worst.x1_max_abs, steady_state_error=sse, period=period, tail=worst.tail,
                          joints={j: s.as_dict() for j, s in per.items()})
