"""The steady-state classifier: one verdict per attractor, whatever the tail's phase, the row spacing or the
number of velocity reversals per period; the reason of an unresolved tail; the same verdict read in blocks.

Oracles: signals whose truth is known in closed form (a period, a decay rate, a convergence rate per
period), and for the two loops of issue 32 (a LuGre plant with integral action that chatters eleven times per
period, and a thesis loop whose tail holds 3.47 periods) the verdict from several initial states, with the
period measured by a second method on the same rows (the times of the maxima of x1 per period)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import fricobs
from fricobs.analysis import steady_state as ss
from fricobs.analysis.steady_state import classify, classify_blocks
from fricobs.model.loop import LAYOUT


def signal(t, x1, x2):
    """A loop's rows from a position and its derivative (xh = x2, e = 0)."""
    return LAYOUT.stack(x1=x1, x2=x2, xh=x2), np.zeros(len(t))


def chattering_cycle(t, T=7.0, A=0.2, reversals=5):
    """A cycle of period T whose velocity reverses ``2 * reversals`` extra times near each turning point
    (a small fast wiggle that only acts where |sin| is near 1, as pre-sliding does)."""
    w = 2 * math.pi / T
    wig = 0.02 * A
    env = np.sin(w * t) ** 8  # near the turning points of sin(w t) only
    x1 = A * np.sin(w * t) + wig * env * np.sin(8 * reversals * w * t)
    denv = 8 * w * np.sin(w * t) ** 7 * np.cos(w * t)
    x2 = A * w * np.cos(w * t) + wig * (denv * np.sin(8 * reversals * w * t)
                                         + env * 8 * reversals * w * np.cos(8 * reversals * w * t))
    return x1, x2


@pytest.mark.parametrize("phase", np.linspace(0.0, 1.0, 9)[:-1])
@pytest.mark.parametrize("dt", [1e-3, 0.02])
def test_a_chattering_cycle_is_periodic_from_every_phase_and_row_spacing(phase, dt):
    """Tail 3.47 periods long (the thesis case that got two verdicts), the cycle's velocity reversing many
    times per period: periodic with the closed-form period, from every phase. Tolerance: the Hermite crossing
    is O(dt^4); 1e-6 T at dt = 0.02 s of a 7 s period is 1e3 x that error."""
    T = 7.0
    t = np.arange(0.0, 3.47 * T, dt) + phase * T
    x1, x2 = chattering_cycle(t, T)
    reversals = np.count_nonzero(np.diff(np.sign(x2)))
    assert reversals > 6 * 3  # more than three times the two of a plain oscillation, per period
    x, e = signal(t, x1, x2)
    s = classify(t, x, e, tail=t[-1] - t[0])
    assert s.classification == "periodic" and s.reason is None
    assert s.period == pytest.approx(T, rel=1e-6)


def test_a_period_two_cycle_repeats_every_second_crossing():
    """Alternating swings (peaks 0.2 and 0.17, each T/2 long; both pass the gate at 0.15) cross the section
    twice per period with different velocities: periodic with the pair's period T, not one swing's."""
    T = 4.0
    t = np.arange(0.0, 40.0, 2e-3)
    w = 4 * math.pi / T
    amp = np.where(np.sin(2 * math.pi * t / T) >= 0.0, 0.2, 0.17)  # switches where the swings touch 0
    x1 = amp * 0.5 * (1 - np.cos(w * t))
    x2 = amp * 0.5 * w * np.sin(w * t)
    x, e = signal(t, x1, x2)
    s = classify(t, x, e)
    assert s.classification == "periodic"
    assert s.period == pytest.approx(T, rel=1e-6)


def test_too_few_periods_says_so_and_asks_for_the_tail_that_shows_three():
    T = 7.0
    t = np.arange(0.0, 2.4 * T, 1e-3)
    x1, x2 = 0.2 * np.sin(2 * math.pi * t / T), 0.2 * 2 * math.pi / T * np.cos(2 * math.pi * t / T)
    x, e = signal(t, x1, x2)
    s = classify(t, x, e, tail=t[-1])
    assert s.classification == "unresolved"
    assert s.reason.startswith("too few periods in the tail")
    assert s.tail_suggested == pytest.approx(ss.SETTLED_PERIODS * T, rel=1e-6)
    # and that tail resolves it
    t2 = np.arange(0.0, s.tail_suggested, 1e-3)
    x1, x2 = 0.2 * np.sin(2 * math.pi * t2 / T), 0.2 * 2 * math.pi / T * np.cos(2 * math.pi * t2 / T)
    assert classify(t2, *signal(t2, x1, x2), tail=t2[-1]).classification == "periodic"


def test_a_decaying_oscillation_is_still_converging_to_rest_at_its_rate():
    """x1 = A e^{-lam t} sin(w t): the speed's amplitude falls by e^{-lam tail/4} per quarter of the tail."""
    lam, w = 0.05, 2.0
    t = np.arange(0.0, 100.0, 1e-3)
    x1 = 0.2 * np.exp(-lam * t) * np.sin(w * t)
    x2 = 0.2 * np.exp(-lam * t) * (w * np.cos(w * t) - lam * np.sin(w * t))
    s = classify(t, *signal(t, x1, x2))
    assert s.classification == "unresolved" and s.reason.startswith("still converging to rest")
    rate = float(s.reason.split("factor ")[1].split()[0])
    # each quarter's largest speed sits within half a period (pi / w) of the quarter's start, so the
    # measured rate is exp(-lam (12.5 + d)) with |d| <= (pi / w) / 3 over three quarters: 2.6 % at most
    assert rate == pytest.approx(math.exp(-lam * 12.5), rel=0.026)
    assert s.tail_suggested is None


def test_a_cycle_still_converging_reports_its_rate_per_period():
    """The amplitude A (1 + c rho^(t/T)) approaches its cycle by rho per period; the state at the section (its
    velocity) moves by a geometric sequence of ratio rho: the reason names it (to 1e-3: the section's velocity
    is interpolated to O(dt^4))."""
    T, rho = 5.0, 0.7
    t = np.arange(0.0, 100.0, 1e-3)
    lam = -math.log(rho) / T
    amp = 0.2 * (1 + 0.3 * np.exp(-lam * t))
    damp = -lam * 0.2 * 0.3 * np.exp(-lam * t)
    w = 2 * math.pi / T
    x1 = amp * np.sin(w * t)
    x2 = damp * np.sin(w * t) + amp * w * np.cos(w * t)
    s = classify(t, *signal(t, x1, x2))
    assert s.classification == "unresolved" and s.reason.startswith("still converging to a cycle"), s.reason
    rate = float(s.reason.split("factor ")[1].split()[0])
    assert rate == pytest.approx(rho, rel=1e-3)
    # the time it names: a tail that long later resolves it
    more = float(s.reason.split("about ")[2].split(" s more")[0])
    t2 = np.arange(0.0, 100.0 + more, 1e-3)
    amp2 = 0.2 * (1 + 0.3 * np.exp(-lam * t2))
    x1 = amp2 * np.sin(w * t2)
    x2 = -lam * 0.2 * 0.3 * np.exp(-lam * t2) * np.sin(w * t2) + amp2 * w * np.cos(w * t2)
    assert classify(t2, *signal(t2, x1, x2), tail=50.0).classification == "periodic"


def test_a_quasi_periodic_signal_is_aperiodic():
    t = np.arange(0.0, 200.0, 2e-3)
    w1, w2 = 1.0, math.sqrt(2.0)
    x1 = 0.2 * np.sin(w1 * t) + 0.05 * np.sin(w2 * t)
    x2 = 0.2 * w1 * np.cos(w1 * t) + 0.05 * w2 * np.cos(w2 * t)
    s = classify(t, *signal(t, x1, x2))
    assert s.classification == "unresolved" and s.reason.startswith("aperiodic"), s.reason


def test_rest_is_unchanged_and_has_no_reason():
    t = np.linspace(0.0, 10.0, 101)
    x = LAYOUT.stack(x1=np.full(101, 0.01), x2=np.zeros(101), xh=np.zeros(101))
    s = classify(t, x, np.zeros(101))
    assert s.classification == "rest_set" and s.steady_state_error == 0.01 and s.reason is None


@settings(max_examples=40, deadline=None)
@given(st.lists(st.integers(min_value=1, max_value=3000), min_size=1, max_size=12))
def test_the_verdict_read_in_blocks_is_the_one_read_at_once(cuts):
    """The classification of a streamed run reads its tail back block by block: any split of the rows gives
    the same verdict, period and reason to the last bit."""
    T = 3.3
    t = np.arange(0.0, 30.0, 3e-3)
    x1, x2 = chattering_cycle(t, T)
    x, e = signal(t, x1, x2)
    whole = classify(t, x, e)
    edges = np.unique(np.clip(np.cumsum(cuts), 0, len(t)))
    edges = [0, *[int(c) for c in edges if 0 < c < len(t)], len(t)]

    def blocks():
        return ((t[a:b], x[a:b], e[a:b]) for a, b in zip(edges[:-1], edges[1:], strict=True))
    w = 0.5 * t[-1]
    split = classify_blocks(blocks, t[-1] - w, t[-1], LAYOUT, 0.0)
    assert split == whole


def maxima_period(t, x1, t_from):
    """The second method: the mean spacing of the times of x1's maximum in each swing above its mid-level
    (the largest row of each run of rows above it), over the rows from ``t_from`` on."""
    sel = t >= t_from
    t, x1 = t[sel], x1[sel]
    above = x1 > 0.5 * (x1.max() + x1.min())
    edges = np.flatnonzero(np.diff(above.astype(int)))
    runs = [(a + 1, b + 1) for a, b in zip(edges[:-1], edges[1:], strict=True) if above[a + 1]]
    peaks = [t[a + np.argmax(x1[a:b])] for a, b in runs]
    return float(np.mean(np.diff(peaks))), len(peaks)


def test_a_thesis_cycle_gets_one_verdict_from_every_initial_state():
    """Switch model, L = 73.5, r = 1.03, t_end = 60 s, tail 25 s (3.47 periods): the same cycle from seven
    initial states; before, four got `unresolved` as their tails held three x2 = 0 crossings, not four. Every
    one is periodic with the same period (to 1e-8 s: the Hermite crossing of every-step rows), and the period
    agrees with the spacing of the maxima of x1 (rows 1e-3 s apart or closer there: to 2e-3 s)."""
    periods = []
    for x0 in ([1.0, 0, 0], [0.5, 0, 0], [0.3, 0, 0], [0.2, 0, 0], [0.8, 0, 0], [-0.5, 0, 0], [0.1, 0, 0]):
        cfg = fricobs.load_config(None, {"observer.L": 73.5, "compensation.r": 1.03, "simulation.t_end": 60,
                                         "simulation.x0": x0})
        run = fricobs.run(cfg, tail=25)
        assert run.steady.classification == "periodic", (x0, run.steady.reason)
        periods.append(run.steady.period)
    assert np.ptp(periods) < 1e-8
    tr = run.trajectory
    T2, n = maxima_period(tr.t, tr.state("x1"), 20.0)
    assert n >= 5 and abs(T2 - periods[0]) < 2e-3


def test_a_lugre_cycle_chattering_eleven_times_a_period_is_periodic():
    """LuGre plant (sigma0 = 1e3, sigma1 = 5) with integral action (ni = 0.2), r = 0.8, L = 74: a cycle of
    16.33 s whose velocity crosses zero about eleven times per period, from two initial states; the period
    agrees with the spacing of the maxima of x1 over the tail (to 1e-3 s: rows are every accepted step)."""
    for x0 in ([0.3, 0, 0, 0, 0], [-0.2, 0, 0, 0, 0]):
        cfg = fricobs.load_config(None, {
            "friction.model": "lugre", "friction.treatment": None, "friction.eta": None,
            "friction.sigma0": 1e3, "friction.sigma1": 5.0,
            "controller.ni": 0.2, "compensation.r": 0.8, "compensation.law": "nonsmooth",
            "simulation.t_end": 300, "simulation.x0": x0})
        run = fricobs.run(cfg)
        s = run.steady
        assert s.classification == "periodic", (x0, s.reason)
        assert s.period == pytest.approx(16.33, abs=0.01)
        tr = run.trajectory
        x2 = tr.state("x2")[tr.t >= 150.0]
        reversals = np.count_nonzero(np.diff(np.sign(x2)) != 0) / ((300 - 150) / s.period)
        assert reversals > 8
        T2, n = maxima_period(tr.t, tr.state("x1"), 150.0)
        assert n >= 8 and abs(T2 - s.period) < 1e-3


def test_a_cycle_with_jittering_stick_phases_has_its_own_period_from_every_state():
    """Figure 4.7's loop (switch model, L = 35, r = 1, 150 s, tail 90 s): the cycle sticks at its turning
    points, and the end of each stick phase is located to the band's resolution, so its return times jitter by
    up to 4e-3 of the period while the state at the section repeats to 1e-6. The period is the state's: from the
    second state the classifier once gave 13.2 s (the spread of k returns falls below any relative tolerance
    as k grows; 24 random states gave 6.6, 13.2, 19.8, 26.4 and 33.0 s); now each is the one cycle, and
    agrees with the spacing of x1's maxima over the tail (a second method, to 3e-3 s: the jitter averaged over
    about 13 swings)."""
    periods = []
    for x0 in ([0.1966, -0.0545, 0.0298], [-0.0279, -0.2196, -0.0581], [-0.2835, 0.1521, 0.0229]):
        cfg = fricobs.load_config(None, {"observer.L": 35.0, "simulation.t_end": 150, "simulation.x0": x0})
        run = fricobs.run(cfg, tail=90)
        s = run.steady
        assert s.classification == "periodic", (x0, s.reason)
        tr = run.trajectory
        T2, n = maxima_period(tr.t, tr.state("x1"), 60.0)
        assert n >= 12 and abs(T2 - s.period) < 3e-3, (x0, s.period, T2)
        periods.append(s.period)
    assert np.ptp(periods) < 0.02 * np.mean(periods)  # measured 6.5973-6.6015 s over 15 states
