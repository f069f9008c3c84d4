"""Quantities the checks read off stored runs: signs and growth of e, Poincare returns, attractors.

Display-free numerics on the arrays of a :class:`fricobs.thesis.runner.Sim` or a sweep table; the
friction-difference bounds of Tables 3.1 and 4.1 use the compiled friction laws of
:mod:`fricobs.model.friction` on a grid.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .. import config, experiment
from .. import params as P
from ..model import friction as fr
from ..model import loop
from ..model.layout import Layout
from ..model.loop import LAYOUT as LOOP

OSCILLATING = ("periodic", "unresolved")


def sign_changes(e, t=None, after: float | None = None) -> int:
    """Sign changes of ``e`` (exact zeros skipped), over ``t >= after`` if given."""
    e = np.asarray(e, float)
    if after is not None:
        e = e[np.asarray(t) >= after]
    s = np.sign(e[e != 0.0])
    return int(np.count_nonzero(s[1:] != s[:-1]))


def side(e, t=None, after: float | None = None) -> str:
    """Where ``e`` stays: ``e > 0``, ``e < 0``, ``e = 0`` or ``both signs``."""
    e = np.asarray(e, float)
    if after is not None:
        e = e[np.asarray(t) >= after]
    if np.all(e == 0.0):
        return "e = 0"
    if np.all(e >= 0.0):
        return "e > 0"
    if np.all(e <= 0.0):
        return "e < 0"
    return "both signs"


def min_log10(w) -> float:
    """The smallest finite log10|e| (``-inf`` if e is exactly 0 somewhere and never finite)."""
    w = np.asarray(w, float)
    finite = w[np.isfinite(w)]
    return float(finite.min()) if finite.size else -math.inf


def max_rise(w) -> float:
    """The largest increase of log10|e| after a running minimum, decades (growth of the observer error)."""
    w = np.asarray(w, float)
    w = np.where(np.isfinite(w), w, np.nan)
    if np.all(np.isnan(w)):
        return 0.0
    low = np.fmin.accumulate(np.where(np.isnan(w), np.inf, w))
    return float(np.nanmax(w - low))


def rises_after_min(w, t, below: float = -15.0) -> float:
    """Once log10|e| fell below ``below``: the largest value it reaches again afterwards (-inf if never below)."""
    w = np.asarray(w, float)
    idx = np.nonzero(np.isfinite(w) & (w < below))[0]
    if not idx.size:
        return -math.inf
    rest = w[idx[0]:]
    rest = rest[np.isfinite(rest)]
    return float(rest.max()) if rest.size else -math.inf


def section(t, x, layout: Layout = LOOP):
    """Downward crossings of x2 = 0: times and x1 there (linear interpolation); ``x`` in ``layout``."""
    t = np.asarray(t)
    x1, x2 = layout.columns(x, "x1", "x2")
    s = np.nonzero((x2[:-1] > 0.0) & (x2[1:] <= 0.0))[0]
    w = x2[s] / (x2[s] - x2[s + 1])
    return t[s] + w * (t[s + 1] - t[s]), x1[s] + w * (x1[s + 1] - x1[s])


@dataclass
class Returns:
    crossings: int
    return_times: list  # the distinct return times (rounded to 1e-3 s)
    loops: int | None  # smallest k <= kmax with period-k returns within rtol, else None
    spread: float  # spread of the period-k return times, relative to the mean return time, for the best k


def returns(t, x, after: float, rtol: float = 1e-3, kmax: int = 12, layout: Layout = LOOP) -> Returns:
    """Poincare returns on x2 = 0 after ``after``: is the orbit periodic with k crossings per period?"""
    tc, xc = section(t, x, layout)
    keep = tc >= after
    tc, xc = tc[keep], xc[keep]
    dt = np.diff(tc)
    best, loops = math.inf, None
    for k in range(1, kmax + 1):
        if len(tc) < 2 * k + 2:
            break
        per = tc[k:] - tc[:-k]
        spread = float(np.ptp(per) / np.mean(dt))  # against one return, not the k-loop period
        amp = max(float(np.max(np.abs(xc))), 1e-300)
        if spread < best:
            best = spread
        if spread <= rtol and np.max(np.abs(xc[k:] - xc[:-k])) <= rtol * amp:
            loops = k
            best = spread
            break
    distinct = sorted({round(float(d), 3) for d in dt})
    return Returns(len(tc), distinct, loops, best)


def first_sign_change_of_xh_alone(t, x, layout: Layout = LOOP) -> float | None:
    """The first time xh changes sign while x2 keeps its sign (figure 3.5, t = t2); None if never."""
    x2, xh = layout.columns(x, "x2", "xh")
    for i in range(1, len(t)):
        if xh[i - 1] * xh[i] < 0 and x2[i - 1] * x2[i] > 0 and np.sign(x2[i]) != np.sign(xh[i]):
            return float(t[i])
    return None


# ------------------------------------------------------------------ Tables 3.1 and 4.1


def friction_difference(cfg, n: int = 241, width: float = 0.3):
    """``(x2, xh, f(xh) - f(x2))`` on a grid without the axes: smooth (3.1) or slip laws (4.1)/(4.2)."""
    p = P.from_config(cfg)
    v = np.linspace(-width, width, n)
    v = v[v != 0.0]
    law = fr.smooth if cfg.friction.model == "smooth" else fr.slip
    f = np.array([law(float(a), p) for a in v])
    X2, XH = np.meshgrid(v, v)
    F2, FH = np.meshgrid(f, f)
    return X2, XH, FH - F2


# ------------------------------------------------------------------ attractors from a sweep


@dataclass
class Attractor:
    kind: str  # "equilibrium set", "origin" or "oscillation"
    side: str = ""  # of e over the tail (oscillations)
    amplitude: float = 0.0  # max |x1| over the tail
    period: float | None = None
    ics: list = field(default_factory=list)
    periodic: int = 0  # how many of the states were periodic over the tail

    def describe(self) -> str:
        if self.kind != "oscillation":
            return f"{self.kind} ({len(self.ics)} states)"
        n = len(self.ics)
        if not self.period:
            per = ", not periodic"
        elif self.periodic < n:
            per = f", T = {self.period:.4g} s in {self.periodic} of {n} states, the others not periodic"
        else:
            per = f", T = {self.period:.4g} s"
        return f"oscillation {self.side}, max|x1| = {self.amplitude:.3g}{per} ({n} states)"


def attractors(sweep: dict, values: tuple | None = None, rtol: float = 0.02, known: dict | None = None
               ) -> list[Attractor]:
    """Distinct attractors of one combination of swept ``values`` (default: the first), from the sweep table.

    Rest states form one attractor, the equilibrium set (5.8)-(5.10) (just "the origin" if no point rests
    elsewhere). Oscillating points are re-simulated to find the side of e = 0 they stay on (mirror-image
    cycles of symmetric friction share amplitude and period and differ only there), then grouped by side and
    amplitude within ``rtol``, and by period where both orbits have one (:func:`same_oscillation`). ``known``
    caches what the re-simulations found, by row index (``{index: [side, crossings]}``), and is filled in.
    """
    known = {} if known is None else known
    data, axes, base, tail = sweep["data"], sweep["axes"], sweep["base"], sweep["tail"]
    n = len(data["index"])
    rows = [i for i in range(n) if values is None or tuple(_plain(data[a][i]) for a in axes) == tuple(values)]
    if values is None and axes:
        first = tuple(_plain(data[a][rows[0]]) for a in axes)
        rows = [i for i in rows if tuple(_plain(data[a][i]) for a in axes) == first]
    rest = [i for i in rows if _plain(data["classification"][i]) in ("rest_origin", "rest_set")]
    found: list[Attractor] = []
    if rest:
        kind = "equilibrium set" if any(_plain(data["classification"][i]) == "rest_set" for i in rest) else "origin"
        found.append(Attractor(kind, ics=[int(data["ic"][i]) for i in rest]))
    for i in rows:
        cls = _plain(data["classification"][i])
        if cls not in OSCILLATING:
            continue
        key = str(int(data["index"][i]))
        if key not in known:
            point = {a: _plain(data[a][i]) for a in axes}
            point["simulation.x0"] = [float(data[f"x0_{k + 1}"][i]) for k in range(len(loop.layout(base)))]
            run = experiment.run(config.override(base, point), tail=tail)
            traj, st = run.trajectory, run.steady
            late = traj.t >= traj.t[-1] - st.tail
            known[key] = [side(traj.e[late]), len(section(traj.t[late], traj.x[late], traj.layout)[0])]
        where, crossings = known[key]
        amp = float(data["x1_max_abs"][i])
        period = None if cls != "periodic" or math.isnan(float(data["period"][i])) else float(data["period"][i])
        if crossings < 2:
            drift = next((a for a in found if a.kind == "slow drift, not yet at rest"), None)
            if drift is None:
                drift = Attractor("slow drift, not yet at rest")
                found.append(drift)
            drift.ics.append(int(data["ic"][i]))
            continue
        match = next((a for a in found if same_oscillation(a, where, amp, period, rtol)), None)
        if match is None:
            match = Attractor("oscillation", where, amp, period)
            found.append(match)
        elif match.period is None:
            match.period = period  # the group's period: its first periodic member's
        match.ics.append(int(data["ic"][i]))
        match.periodic += period is not None
    others = [i for i in rows if _plain(data["classification"][i]) == "failed"]
    if others:
        found.append(Attractor("failed", ics=[int(data["ic"][i]) for i in others]))
    return found


def same_oscillation(a: Attractor, side: str, amplitude: float, period: float | None, rtol: float) -> bool:
    """Whether an oscillation on ``side`` of e = 0 with ``amplitude`` (max |x1|) and ``period`` (None: not
    periodic over the tail) belongs to the attractor ``a``: the same side, amplitudes within ``rtol``, and
    periods within ``rtol`` where both have one. An irregular orbit (figure 4.7's "multiple different
    encirclements") may pass the periodicity test over one tail and fail it over another, depending on
    the integrator's rounding (DOPRI5 and DOP853 disagree on 3 of its 24 states); side and amplitude
    are what tell its attractor apart. Two periodic orbits with different periods stay apart."""
    return (a.kind == "oscillation" and a.side == side
            and abs(a.amplitude - amplitude) <= rtol * max(a.amplitude, amplitude)
            and (a.period is None or period is None or abs(a.period - period) <= rtol * period))


def oscillations(atts: list[Attractor]) -> list[Attractor]:
    return [a for a in atts if a.kind == "oscillation"]


def describe(atts: list[Attractor]) -> str:
    return "; ".join(a.describe() for a in atts)


def combinations(sweep: dict) -> list[tuple]:
    data, axes = sweep["data"], sweep["axes"]
    return list(dict.fromkeys(tuple(_plain(data[a][i]) for a in axes) for i in range(len(data["index"]))))


def per_value(sweep: dict, key: str) -> dict:
    """Per value of the swept ``key``: classifications, x1 at rest and the largest cycle amplitude."""
    data = sweep["data"]
    out: dict = {}
    for i in range(len(data["index"])):
        v = _plain(data[key][i])
        d = out.setdefault(v, {"classes": [], "x1_rest": [], "amp": 0.0})
        cls = _plain(data["classification"][i])
        d["classes"].append(cls)
        if cls in ("rest_origin", "rest_set"):
            d["x1_rest"].append(float(data["x1_final"][i]))
        elif cls in OSCILLATING:
            d["amp"] = max(d["amp"], float(data["x1_max_abs"][i]))
    return dict(sorted(out.items()))


def _plain(value):
    if isinstance(value, np.bytes_):
        value = bytes(value)
    if isinstance(value, bytes):
        return value.decode()
    return value.item() if hasattr(value, "item") else value


# ------------------------------------------------------------------ sampled-data runs (chapter 6)


@dataclass
class Sampled:
    """What the virtual experiment 'measures' over the last ``tail`` seconds of its samples."""

    y_min: float  # measured (quantized) position, rad
    y_max: float
    moving: bool  # the measured position changes by more than one count over the tail
    rough: float  # rms of the second differences of xh_k (the sample-to-sample jaggedness), rad/s
    step: float  # rms of the first differences of xh_k, rad/s
    y_final: float
    xh_final: float
    x1_final: float
    count: float  # the encoder's count, rad

    @property
    def amplitude(self) -> float:
        return max(abs(self.y_min), abs(self.y_max))


def sampled(samples: dict, tail: float, count: float) -> Sampled:
    """:class:`Sampled` of a run's ``samples`` group (:meth:`fricobs.thesis.runner.Outputs.samples`: ``data``
    with t, x at t_k, y; ``layout``)."""
    data, layout = samples["data"], samples["layout"]
    t, x, y = np.asarray(data["t"]), np.asarray(data["x"]), np.asarray(data["y"])
    late = t >= t[-1] - tail
    xh = layout.column(x, "xh")[late]
    d1, d2 = np.diff(xh), np.diff(xh, 2)
    yl = y[late]
    rms = lambda d: float(np.sqrt(np.mean(d**2))) if d.size else 0.0  # noqa: E731
    return Sampled(float(yl.min()), float(yl.max()), bool(np.ptp(yl) > 1.5 * max(count, 1e-300)), rms(d2), rms(d1),
                   float(y[-1]), layout.final(x, "xh"), layout.final(x, "x1"), count)
