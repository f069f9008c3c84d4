"""Steady-state classification of a trajectory: at rest (origin or an
equilibrium set), periodic (Poincare section x2 = 0, downward), unresolved."""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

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


def classify(t, x, e, tail: float | None = None) -> SteadyState:
    """Classify the last ``tail`` seconds (default: the second half) of a run."""
    t_end = float(t[-1])
    tail = 0.5 * (t_end - float(t[0])) if tail is None else min(float(tail), t_end - float(t[0]))
    sel = t >= t_end - tail
    x1, x2 = x[sel, 0], x[sel, 1]
    x1_max = float(np.max(np.abs(x1))) if x1.size else float(abs(x[-1, 0]))
    common = dict(x1_final=float(x[-1, 0]), xh_final=float(x[-1, 2]), e_final=float(e[-1]), x1_max_abs=x1_max,
                  tail=tail)
    if x2.size and np.max(np.abs(x2)) <= REST_VELOCITY and np.ptp(x1) <= REST_POSITION:
        kind = "rest_origin" if abs(x[-1, 0]) <= REST_POSITION else "rest_set"
        return SteadyState(kind, steady_state_error=abs(float(x[-1, 0])), period=None, **common)
    tc, xc = _section(t[sel], x1, x2)
    for k in (1, 2, 3, 4):  # orbits that cross the section k times per period
        if len(tc) < 2 * k + 2:
            break
        periods = tc[k:] - tc[:-k]
        points = xc[k:] - xc[:-k]
        T = float(np.mean(periods))
        if np.ptp(periods) <= PERIOD_RTOL * T and np.max(np.abs(points)) <= PERIOD_RTOL * max(x1_max, 1e-300):
            return SteadyState("periodic", steady_state_error=None, period=T, **common)
    return SteadyState("unresolved", steady_state_error=None, period=None, **common)
