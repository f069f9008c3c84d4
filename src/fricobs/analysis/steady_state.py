"""Steady-state classification of a run's tail: at rest (the origin or an equilibrium set), periodic, or
unresolved with the reason and, where one would, the tail that resolves it.

The tail is read block by block, twice (:func:`classify_blocks`), so memory holds one block whatever the
run's length (a streamed run's tail is read back from its result file): the first pass gathers the tail's
statistics (the extremes of the position, the largest speed, each state's scale, and the same per quarter of
the tail), the second finds the section. The section is the position's downward crossing of its mid-level
over the tail, counted once per swing: a crossing counts only after the position has been above the
mid-level by :data:`HYSTERESIS` of its half-range since the last counted one, so a cycle whose velocity
reverses many times per period (pre-sliding chatter, sticking at the turning points) still crosses its
section once per period. The mid-level is far from the turning points, where the friction's kink is (at
zero velocity), so the crossing's time is accurate on any row spacing (a cubic Hermite interpolant of the
position and its derivative, the velocity). The run is periodic when the full state at the crossings repeats,
every ``k`` crossings for the smallest ``k`` of 1 .. :data:`MAX_RETURNS`, and so do the return times (up to the
integration's jitter, :func:`_periodic`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from dataclasses import asdict, dataclass

import numpy as np

from ..model.layout import BLOCK_STATES, Layout
from ..model.loop import LAYOUT as LOOP_LAYOUT

REST_VELOCITY = 1e-6  # rad/s: max |x2| over the tail to count as at rest
REST_POSITION = 1e-6  # rad: |x1| at rest below this counts as the origin
PERIOD_RTOL = 1e-3  # relative spread of return times, and of the state at the section per state's scale
MAX_RETURNS = 8  # a periodic orbit may cross its section up to this many times per period
JITTER_RTOL = 0.02  # return times of a repeating state may differ by this much of the period: the switch
# model's stick phases end within a few ms (measured: up to 4.1e-3 of figure 4.7's 6.6 s cycle; 1e-3 of a
# 1 s cycle is one sample of a 1 kHz digital loop)
HYSTERESIS = 0.5  # the section's gate, as a fraction of the position's half-range over the tail
QUARTERS = 4  # the tail's statistics are also kept per quarter (the trend of a tail that does not repeat)
DECAY = 0.9  # a speed amplitude falling by this factor per quarter or faster is still coming to rest
SETTLED_PERIODS = 3.5  # periods a tail needs to show a cycle: three counted crossings from any phase

Blocks = Callable[[], Iterable[tuple]]
"""A re-iterable source of a run's rows: each call returns an iterable of ``(t, x, e)`` blocks in time order
(``x``: the states of the layout, ``e``: the observer error)."""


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
    reason: str | None = None  # unresolved: why (too few periods in the tail, still converging, aperiodic)
    tail_suggested: float | None = None  # unresolved for too few periods: the tail that would show them

    def as_dict(self) -> dict:
        return asdict(self)


def _hermite_root(t0, t1, a, b, v0, v1):
    """Where the cubic Hermite interpolant of ``x1 - level`` (``a``, ``b`` at ``t0``, ``t1``; derivative the
    velocity ``v0``, ``v1``) has its root in [0, 1] (as a fraction of the interval): Newton from the linear guess,
    the cubic being monotone enough near the root (error O(dt^4))."""
    dt = t1 - t0
    da, db = v0 * dt, v1 * dt
    th = a / (a - b)
    for _ in range(8):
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
    return th


class _Stats:
    """Pass one over the tail: the extremes of x1, the largest |x2|, each state's largest magnitude (its
    scale), the same per quarter of the tail, and the last row."""

    def __init__(self, t_from: float, t_to: float, layout: Layout):
        self.t_from, self.span, self.layout = t_from, max(t_to - t_from, 0.0), layout
        self.x1_min, self.x1_max, self.x1_abs, self.x2_abs = math.inf, -math.inf, 0.0, 0.0
        self.scale = None
        self.q_x2 = np.zeros(QUARTERS)
        self.last = None

    def add(self, t, x, e) -> None:
        sel = t >= self.t_from
        if not sel.any():
            return
        t, x, e = t[sel], x[sel], e[sel]
        x1, x2 = self.layout.columns(x, "x1", "x2")
        self.x1_min, self.x1_max = min(self.x1_min, float(np.min(x1))), max(self.x1_max, float(np.max(x1)))
        self.x1_abs = max(self.x1_abs, float(np.max(np.abs(x1))))
        a2 = np.abs(x2)
        self.x2_abs = max(self.x2_abs, float(np.max(a2)))
        scale = np.max(np.abs(x), axis=0)
        self.scale = scale if self.scale is None else np.maximum(self.scale, scale)
        if self.span > 0.0:
            q = np.minimum(((t - self.t_from) * (QUARTERS / self.span)).astype(np.int64), QUARTERS - 1)
            np.maximum.at(self.q_x2, q, a2)
        self.last = (float(x1[-1]), self.layout.final(x, "xh"), float(e[-1]))


class _Section:
    """Pass two: the gated downward crossings of x1 through ``level`` (times, and the state there from the
    cubic through the four rows around the crossing), block by block. Rows are carried
    between blocks so that every crossing sees the rows around it as in a single block."""

    def __init__(self, t_from: float, level: float, high: float, layout: Layout, held: tuple[str, ...] = ()):
        self.t_from, self.level, self.high, self.layout = t_from, level, high, layout
        self.held = [layout.index(name) for name in held if name in layout]
        self.carry = None  # the last rows of the previous block: (t, x1, x2, x), and their first row's index
        self.offset = 0
        self.next_pair = 0  # index (in the tail) of the next pair of rows to look at
        self.last_high = -1  # index of the last row above the gate
        self.last_count = -1  # index of the pair of the last counted crossing
        self.times: list[np.ndarray] = []
        self.points: list[np.ndarray] = []

    def add(self, t, x, final: bool = False) -> None:
        if t is not None:
            sel = t >= self.t_from
            t, x = t[sel], x[sel]
            x1, x2 = self.layout.columns(x, "x1", "x2")
            if self.carry is not None:
                ct, c1, c2, cx = self.carry
                t, x1, x2, x = (np.concatenate((ct, t)), np.concatenate((c1, x1)), np.concatenate((c2, x2)),
                                np.concatenate((cx, x)))
        elif self.carry is not None:
            t, x1, x2, x = self.carry
        else:
            return
        n = len(t)
        if n == 0:
            return
        if self.offset == 0 and self.last_high < 0 and self.next_pair == 0 and x1[0] > self.level:
            self.last_high = 0  # the tail starts above the mid-level: its first crossing counts
        last_pair = n - 2 if final else n - 3  # a pair needs the row after it for the velocity's cubic
        first = self.next_pair - self.offset
        if last_pair >= first and (n >= 4 or final):
            self._pairs(t, x1, x2, x, first, last_pair)
            self.next_pair = self.offset + last_pair + 1
        keep = min(n, 4)
        self.carry = (t[-keep:], x1[-keep:], x2[-keep:], x[-keep:])
        self.offset += n - keep

    def _pairs(self, t, x1, x2, x, first: int, last: int) -> None:
        hi = np.nonzero(x1[first:last + 1] >= self.high)[0] + first
        s = np.nonzero((x1[first:last + 1] > self.level) & (x1[first + 1:last + 2] <= self.level))[0] + first
        counted = []
        for i in s:
            k = np.searchsorted(hi, i, side="right")
            if k:
                self.last_high = max(self.last_high, self.offset + int(hi[k - 1]))
            if self.last_high > self.last_count:
                counted.append(i)
                self.last_count = self.offset + int(i)
        if len(hi):
            self.last_high = max(self.last_high, self.offset + int(hi[-1]))
        if not counted:
            return
        s = np.asarray(counted)
        th = _hermite_root(t[s], t[s + 1], x1[s] - self.level, x1[s + 1] - self.level, x2[s], x2[s + 1])
        tc = t[s] + th * (t[s + 1] - t[s])
        pts = x[s] + th[:, None] * (x[s + 1] - x[s])  # the state there: linear between the two rows, ...
        if len(t) >= 4:  # ... or the cubic through the four rows around the crossing where their times differ
            j = np.clip(s - 1, 0, len(t) - 4)
            rows = j[:, None] + np.arange(4)
            distinct = np.all(np.diff(t[rows], axis=1) > 0.0, axis=1)  # a sample instant has two rows
            if distinct.any():
                jd, td = j[distinct], tc[distinct]
                cubic = np.zeros((len(jd), x.shape[1]))
                for m in range(4):
                    w = np.ones(len(jd))
                    for q in range(4):
                        if q != m:
                            w *= (td - t[jd + q]) / (t[jd + m] - t[jd + q])
                    cubic += w[:, None] * x[jd + m]
                pts[distinct] = cubic
        if self.held:  # a state held between samples (the digital controller's): its value over the interval
            pts[:, self.held] = x[s][:, self.held]
        pts[:, self.layout.names.index("x1")] = self.level
        self.times.append(tc)
        self.points.append(pts)

    def result(self):
        if not self.times:
            return np.zeros(0), np.zeros((0, len(self.layout.names)))
        return np.concatenate(self.times), np.concatenate(self.points)


def _returns(tc, pts, scale, k: int):
    """The ``k``-th return times and the largest relative change of the state at the section over them."""
    periods = tc[k:] - tc[:-k]
    moved = np.max(np.abs(pts[k:] - pts[:-k]) / np.maximum(scale, 1e-300), axis=1)
    return periods, moved


def _periodic(tc, pts, scale):
    """``(k, mean period)`` for the smallest ``k`` of 1 .. :data:`MAX_RETURNS` after which the state at the
    section repeats (within :data:`PERIOD_RTOL` of its scale, at least two returns seen) and the return times
    agree within :data:`JITTER_RTOL` of their mean; else None.

    The period is the state's: in an autonomous loop the time to the next crossing follows from the state at
    this one, so once the state repeats every ``k`` crossings, return times that still differ are the
    integration's jitter (a stick phase whose end is located to the band's resolution), not a longer period.
    A larger ``k`` is then not tried: with a fixed jitter the spread of ``k`` returns falls below any relative
    tolerance as ``k`` grows, which gave one cycle periods of 1, 2, ... 5 times its own by chance."""
    for k in range(1, MAX_RETURNS + 1):
        if len(tc) < 2 * k + 1:
            break
        periods, moved = _returns(tc, pts, scale, k)
        if np.max(moved) > PERIOD_RTOL:
            continue
        T = float(np.mean(periods))
        return (k, T) if np.ptp(periods) <= JITTER_RTOL * T else None
    return None


def _fmt(v: float) -> str:
    return f"{v:.4g}"


def _unresolved(st: _Stats, tc, pts, t_to: float, t_start: float) -> tuple[str, float | None]:
    """Why a tail that is neither at rest nor periodic is unresolved, and the tail that would resolve it."""
    tail = st.span
    q = st.q_x2
    quarter = tail / QUARTERS
    if np.all(q > 0.0) and np.all(np.diff(q) <= 0.0):
        rate = (q[-1] / q[0]) ** (1.0 / (QUARTERS - 1))
        if rate <= DECAY:
            # until the speed is below REST_VELOCITY, then a whole tail of rest
            more = max(0.0, math.log(REST_VELOCITY / q[-1]) / math.log(rate) * quarter) + tail
            return (f"still converging to rest: the speed's amplitude falls by a factor {_fmt(rate)} every "
                    f"{_fmt(quarter)} s; about {_fmt(more)} s more (t_end >= {_fmt(t_to + more)}) would show a tail "
                    f"at rest (speed below {REST_VELOCITY:g} rad/s)"), None
    n = len(tc)
    if n < 3:
        if n == 2:
            T = float(tc[1] - tc[0])
            need = SETTLED_PERIODS * T
            text = (f"too few periods in the tail: {n} crossings of the mid-level of x1 in the last {_fmt(tail)} s "
                    f"(period about {_fmt(T)} s)")
        else:
            need = SETTLED_PERIODS * tail
            text = (f"too few periods in the tail: {n} crossing{'s' if n != 1 else ''} of the mid-level of x1 in "
                    f"the last {_fmt(tail)} s")
        longer = "" if need <= t_to - t_start else f" (and t_end >= {_fmt(t_start + need)})"
        return f"{text}; a tail of {'at least ' if n < 2 else ''}{_fmt(need)} s{longer} would show three", need
    scale = st.scale
    T = float(np.mean(np.diff(tc)))
    for k in range(1, MAX_RETURNS + 1):
        if n < k + 4:
            break
        periods, moved = _returns(tc, pts, scale, k)
        change = np.maximum(moved[1:], np.abs(np.diff(periods)) / np.mean(periods))
        if change[-1] <= 0.0 or not np.all(np.diff(change) < 0.0):  # a geometric approach shrinks every time
            continue
        rate = (change[-1] / change[0]) ** (1.0 / (len(change) - 1))
        if rate < 1.0:
            Tk = float(np.mean(periods))
            periods_more = max(0.0, math.log(0.5 * PERIOD_RTOL / change[-1]) / math.log(rate)) + 2 * k
            more = periods_more * Tk / k + tail  # until the returns repeat, then a whole tail of them
            return (f"still converging to a cycle: the section's state moves by {change[-1]:.2g} of its scale per "
                    f"{'return' if k == 1 else f'{k} returns'} (period about {_fmt(Tk)} s), shrinking by a factor "
                    f"{_fmt(rate)} each; about {_fmt(more)} s more (t_end >= {_fmt(t_to + more)}) would resolve "
                    "it"), None
    if np.all(q > 0.0) and np.all(np.diff(q) >= 0.0) and q[-1] >= q[0] / DECAY**(QUARTERS - 1):
        return (f"growing: the speed's amplitude grows by a factor {_fmt((q[-1] / q[0]) ** (1 / (QUARTERS - 1)))} "
                f"every {_fmt(quarter)} s"), None
    return (f"aperiodic: {n} crossings of the mid-level of x1 (about {_fmt(T)} s apart) with no return "
            f"repeating within {MAX_RETURNS} crossings"), None


def classify_blocks(blocks: Blocks, t_from: float, t_to: float, layout: Layout = LOOP_LAYOUT,
                    t_start: float = 0.0, held: tuple[str, ...] = ()) -> SteadyState:
    """Classify the rows of ``blocks`` from ``t_from`` on (the run ends at ``t_to``, started at ``t_start``),
    reading them twice, a block at a time (:data:`Blocks`). ``held``: the states a digital controller holds
    between its samples (:func:`held_states`); at the section each is the value held over the interval (the
    earlier of the two rows around the crossing: a row at a sample instant holds the value after the update),
    not an interpolant across the staircase."""
    st = _Stats(t_from, t_to, layout)
    for t, x, e in blocks():
        st.add(np.asarray(t), np.asarray(x), np.asarray(e))
    x1_end, xh_end, e_end = st.last
    common = dict(x1_final=x1_end, xh_final=xh_end, e_final=e_end, x1_max_abs=st.x1_abs, tail=t_to - t_from)
    if st.x2_abs <= REST_VELOCITY and st.x1_max - st.x1_min <= REST_POSITION:
        kind = "rest_origin" if abs(x1_end) <= REST_POSITION else "rest_set"
        return SteadyState(kind, steady_state_error=abs(x1_end), period=None, **common)
    level = 0.5 * (st.x1_max + st.x1_min)
    sec = _Section(t_from, level, level + HYSTERESIS * 0.5 * (st.x1_max - st.x1_min), layout, held)
    for t, x, _ in blocks():
        sec.add(np.asarray(t), np.asarray(x))
    sec.add(None, None, final=True)
    tc, pts = sec.result()
    found = _periodic(tc, pts, st.scale)
    if found is not None:
        return SteadyState("periodic", steady_state_error=None, period=found[1], **common)
    reason, need = _unresolved(st, tc, pts, t_to, t_start)
    return SteadyState("unresolved", steady_state_error=None, period=None, reason=reason, tail_suggested=need,
                       **common)


PLANT_STATES = tuple(s.name for block in ("plant", "friction.lugre", "actuator.lag") for s in BLOCK_STATES[block])
"""The states of the physical plant (position, velocity, LuGre's bristles, the actuator's torque): continuous in a
sampled-data loop, whose other states (observer, integral, adaptation) the digital controller holds."""


def held_states(layout: Layout) -> tuple[str, ...]:
    """The states of ``layout`` a digital controller holds between its samples: every state but the plant's
    (an arm's per joint: ``xh.elbow`` is held, ``x2.elbow`` is not)."""
    return tuple(n for n in layout.names if n.split(".")[0] not in PLANT_STATES)


def window(t_first: float, t_last: float, tail: float | None) -> float:
    """The classification's window: the last ``tail`` seconds (default: the second half) of a run."""
    return 0.5 * (t_last - t_first) if tail is None else min(float(tail), t_last - t_first)


def classify(t, x, e, tail: float | None = None, layout: Layout = LOOP_LAYOUT) -> SteadyState:
    """Classify the last ``tail`` seconds (default: the second half) of a run held in memory.

    ``x``: the states of ``layout`` (read by name: position ``x1``, velocity ``x2``, estimate ``xh``)."""
    t = np.asarray(t)
    t_end = float(t[-1])
    w = window(float(t[0]), t_end, tail)
    return classify_blocks(lambda: ((t, x, e),), t_end - w, t_end, layout, float(t[0]))


@dataclass
class ArmSteadyState(SteadyState):
    """The steady state of an arm: each joint's (:func:`classify_blocks` on the joint's position error
    ``x1 - q_ref``, velocity and estimate) and the arm's verdict. The arm is ``rest_origin`` if every joint rests
    at its set point, ``rest_set`` if every joint rests and one is off it, ``periodic`` if a joint moves
    periodically and no joint is unresolved, else ``unresolved`` (``reason``: the unresolved joint's with the
    largest amplitude, named; ``tail_suggested``: the longest a joint asks for). Its numbers are those of the joint
    with the largest position error over the tail (``x1_final``, ``xh_final``, ``e_final``, ``x1_max_abs``: that
    joint's position error and estimate), ``steady_state_error`` the largest joint's at rest, ``period`` the
    period of the moving joint with the largest amplitude."""

    joints: dict | None = None


def classify_arm_blocks(blocks: Blocks, t_from: float, t_to: float, layout: Layout, q_ref,
                        t_start: float = 0.0, held: tuple[str, ...] = ()) -> ArmSteadyState:
    """Classify an arm's rows from ``t_from`` on, joint by joint (:class:`ArmSteadyState`)."""
    from ..model.layout import joints_of

    joints = joints_of(layout)
    per = {}
    for i, j in enumerate(joints):
        def joint(i=i, j=j):
            for t, x, e in blocks():
                yield t, LOOP_LAYOUT.stack(x1=layout.column(x, f"x1.{j}") - q_ref[i], x2=layout.column(x, f"x2.{j}"),
                                           xh=layout.column(x, f"xh.{j}")), np.asarray(e)[:, i]
        per[j] = classify_blocks(joint, t_from, t_to, LOOP_LAYOUT, t_start,
                                 ("xh",) if f"xh.{j}" in held else ())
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
    reason = need = None
    if kind == "unresolved":
        name, first = max(((j, s) for j, s in per.items() if s.classification == "unresolved"),
                          key=lambda js: js[1].x1_max_abs)
        reason = f"joint {name}: {first.reason}"
        asks = [s.tail_suggested for s in per.values() if s.tail_suggested is not None]
        need = max(asks) if asks else None
    return ArmSteadyState(kind, x1_final=worst.x1_final, xh_final=worst.xh_final, e_final=worst.e_final,
                          x1_max_abs=worst.x1_max_abs, steady_state_error=sse, period=period, tail=worst.tail,
                          reason=reason, tail_suggested=need, joints={j: s.as_dict() for j, s in per.items()})


def classify_arm(t, x, e, layout: Layout, q_ref, tail: float | None = None) -> ArmSteadyState:
    """Classify the last ``tail`` seconds of an arm's run held in memory, joint by joint (:class:`ArmSteadyState`)."""
    t = np.asarray(t)
    t_end = float(t[-1])
    w = window(float(t[0]), t_end, tail)
    return classify_arm_blocks(lambda: ((t, x, e),), t_end - w, t_end, layout, q_ref, float(t[0]))
