"""The steady-state classifier on every loop kind beyond the thesis's (issue 32, item 1): the full-order
observer, integral action (PID) on static friction, the sampled-data loop and an arm, each against a truth
from outside the code under test.

* A limit cycle per kind: its period and amplitude from an independent integration of the equations as the
  docs state them (tests/oracles.py: exact stick/slip under a linear controller-observer by DOP853 with events,
  the digital controller stepped sample by sample with the plant between samples by DOP853, the two-link arm
  from its closed-form equations of motion by LSODA), against fricobs's ``period`` and ``x1_max_abs``.
* A rest per kind whose state is known: the origin where the equilibria are the origin alone (exact
  compensation above L_c, with integral action; the arm's PD with exact compensation), or a rest inside the
  equilibrium set at the oracle's rest point, with the rest of the state from the equilibrium conditions.
* A tail too short for the period: ``unresolved`` with the reason ``too few periods in the tail``, the
  ``tail_suggested`` of 3.5 of the oracle's periods, and that tail resolving it on a second run.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import numpy as np
import pytest

import fricobs
import oracles
from fricobs import config

# fricobs.load_config(None, ...) starts from the thesis's loop (configs/default.yaml: the switch model,
# eta = 1e-9, rtol 1e-10, L = 74, r = 1, the average friction of Table 2.1: oracles.THESIS)
FULL = {"observer.kind": "full", "observer.L": None, "observer.l1": 148.0, "observer.l2": 10952.0}  # l2/l1 = 74
EVENT = {"friction.treatment": "event", "friction.eta": None}
J, B, N1, N2, FS = (oracles.THESIS[k] for k in ("J", "b", "n1", "n2", "Fs"))
L_C = ((oracles.THESIS["Fs"] - oracles.THESIS["Fc"]) / oracles.THESIS["vs"] - B) / J  # (3.13): 73.0 1/s

LINKS = [dict(name="shoulder", m=0.5, l=0.30, lc=0.15, I=0.004), dict(name="elbow", m=0.3, l=0.25, lc=0.12, I=0.0015)]
SMOOTH = dict(Fs=0.5429, Fc=0.3939, vs=0.0753, b=0.0809, beta=1.0, eps=100.0)
ARM = f"""
plant:
  kind: chain
  links:
    - {{name: shoulder, m: 0.5, l: 0.30, lc: 0.15, I: 0.004}}
    - {{name: elbow, m: 0.3, l: 0.25, lc: 0.12, I: 0.0015}}
friction: {{model: smooth, eps: {SMOOTH['eps']}, Fs: 0.5429, Fc: 0.3939, vs: 0.0753, b: 0.0809, beta: 1}}
controller: {{n1: 2.0, n2: 0.3, q_ref: [0.5, -0.3], joints: {{elbow: {{n1: 0.4, n2: 0.04}}}}}}
observer: {{L: 1200}}
compensation: {{r: 1.0, joints: {{elbow: {{r: 1.1}}}}}}
simulation: {{t_end: 20, x0: [1.0, 0.4, 0.0, 0.0, 0.0, 0.0], rtol: 1.0e-10, atol: 1.0e-12}}
"""
ARM_JOINTS = [dict(SMOOTH, n1=2.0, n2=0.3, L=1200.0, r=1.0), dict(SMOOTH, n1=0.4, n2=0.04, L=1200.0, r=1.1)]
Q_REF = [0.5, -0.3]


def arm_config(values=None):
    return config.override(config.loads(ARM, "<two-link>"), values or {})


@dataclass
class Case:
    """A loop that settles on a cycle: its config, the oracle that integrates it independently, and how closely
    fricobs must agree with the oracle: ``period_tol`` (s) on the period over a long tail, ``return_tol`` (s) on a
    single return time (a short tail's), ``x1_tol`` (rad) on the amplitude."""
    cfg: object
    oracle: object  # () -> oracles.Orbit, from the same initial state to the same t_end
    period_tol: float
    return_tol: float
    x1_tol: float
    tail: float | None = None
    extra: dict = field(default_factory=dict)


CASES = {
    # Full-order observer (docs/further.md: l1 = 148, l2 = 10952, l2/l1 = 74 > L_c), switch model, r = 1.05 from
    # x1 = 1: the thesis's over-compensation cycle (T = 6.91 s) against the exact stick/slip loop. Tolerance: the
    # switch model's band (eta = 1e-9) is the only difference between the models; it moves the cycle by
    # 2 eta / |xh'| per band crossing of xh, as for the reduced observer (oracles.BAND_PERIOD, BAND_X1: allowed
    # 2e-6 s and 5e-8 rad); measured 2.0e-7 s and 5.4e-9 rad here, on every single return alike (the rows are
    # 0.033 s apart at the section, where the Hermite crossing's error is below 1e-8 s).
    "full-order": Case(
        cfg=fricobs.load_config(None, {**FULL, "compensation.r": 1.05, "simulation.t_end": 60,
                                       "simulation.x0": [1.0, 0, 0, 0]}),
        oracle=lambda: oracles.stick_slip_loop(1.05, [1.0, 0, 0, 0], 60.0, controller=dict(l1=148.0, l2=10952.0)),
        period_tol=oracles.BAND_PERIOD, return_tol=oracles.BAND_PERIOD, x1_tol=oracles.BAND_X1),
    # PID on static friction: integral action ni = 0.2 with the reduced observer (L = 74), under-compensated
    # (r = 0.9), the switch model: the hunting cycle of docs/further.md question 4 (T = 12.51 s: the link sticks
    # at +-0.144 rad while q winds the torque up to the static level). It settles by a factor 0.47 per period, so
    # 500 s (the oracle's return times then agree to 1e-10 s), tail 100 s. Tolerances: the band as above, and
    # here the section's interpolation: DOP853 steps 0.074 s across the section, where |x2| = 0.536 rad/s and
    # |d4 x1/dt4| <= 28 rad/s^4, so the cubic Hermite crossing is off by up to 28 * 0.074^4 / 384 / 0.536 =
    # 4.1e-6 s; a return (two crossings) by 8.2e-6 s, allowed 1e-5 s (measured 3.0e-6); the mean over the
    # tail's seven returns by 1.2e-6 s, within BAND_PERIOD (measured 1.1e-7 s, and 1.8e-9 rad).
    "pid": Case(
        cfg=fricobs.load_config(None, {"controller.ni": 0.2, "compensation.r": 0.9, "simulation.t_end": 500,
                                       "simulation.x0": [1.0, 0, 0, 0]}),
        oracle=lambda: oracles.stick_slip_loop(0.9, [1.0, 0, 0, 0], 500.0, controller=dict(L=74.0, ni=0.2)),
        period_tol=oracles.BAND_PERIOD, return_tol=1e-5, x1_tol=oracles.BAND_X1, tail=100.0),
    # The digital loop: 400 Hz, the zoh observer, exact stick and slip between samples (treatment event),
    # L = 73.5, r = 1.05. Its cycle is a periodic orbit of the sampled map, locked to the samples: the return
    # time is a whole number of samples (3000 h = 7.5 s). Both integrate the same map (fricobs's plant at rtol
    # 1e-10 with located events, the oracle's at 1e-12) and fricobs's rows are at most h = 2.5 ms apart: the
    # period agrees to the events' accuracy, allowed 1e-9 s (one sample off would be 2.5e-3 s; measured
    # 1.3e-13 s); x1's turning points are held in stick, so the rows' largest |x1| is the turning point itself,
    # allowed 1e-9 rad (measured 7e-12).
    "sampled": Case(
        cfg=fricobs.load_config(None, {**EVENT, "sampling.rate": 400.0, "observer.L": 73.5, "compensation.r": 1.05,
                                       "simulation.t_end": 60, "simulation.x0": [1.0, 0, 0]}),
        oracle=lambda: oracles.sampled_loop(1.05, 73.5, 400.0, [1.0, 0, 0], 60.0),
        period_tol=1e-9, return_tol=1e-9, x1_tol=1e-9, extra={"h": 1 / 400}),
    # An arm: the two-link horizontal chain with smooth friction (eps = 100) at both joints, L = 1200 (above the
    # arm's L_c = 1083), exact compensation at the shoulder and r = 1.1 at the elbow, above the Hopf value of the
    # common r (fricobs stability: 1.0136): a cycle of 1.565 s in which the elbow swings by 0.097 rad and drags the
    # shoulder. Tolerances: the oracle (LSODA, rtol 1e-10) is itself off by 9e-10 s (against rtol 1e-11;
    # fricobs's Radau IIA at rtol 1e-10 is 1.4e-10 s from that), allowed 1e-8 s on the period and on a return
    # (measured 1.0e-9 s); the amplitude: near the elbow's turning points the atan layer keeps the steps at
    # 1.5e-6 s, so fricobs's largest row is the turning point to 1e-12 rad, and the two integrations differ by
    # 6e-11 rad: allowed 1e-9 rad.
    "arm": Case(
        cfg=arm_config(),
        oracle=lambda: oracles.two_link_smooth(LINKS, ARM_JOINTS, Q_REF, [1.0, 0.4, 0, 0, 0, 0], 20.0, watch=1,
                                               method="LSODA"),
        period_tol=1e-8, return_tol=1e-8, x1_tol=1e-9),
}


@functools.cache
def oracle_run(kind):
    orbit = CASES[kind].oracle()
    cyc = oracles.orbit_cycle(orbit)
    # the oracle has settled: its last two returns agree to far below the tolerance, and so does the state
    assert cyc.drift < 0.02 * CASES[kind].period_tol and cyc.moved < 1e-8, (kind, cyc)
    return orbit, cyc


def oracle(kind):
    return oracle_run(kind)[1]


@functools.cache
def fricobs_run(kind, tail=None):
    return fricobs.run(CASES[kind].cfg, tail=tail)


@pytest.mark.parametrize("kind", list(CASES))
def test_a_cycle_has_the_period_and_amplitude_of_an_independent_integration(kind):
    """Periodic, with the oracle's period and max |x1| over the tail (tolerances per case, in CASES)."""
    case = CASES[kind]
    cyc = oracle(kind)
    s = fricobs_run(kind, case.tail).steady
    assert s.classification == "periodic" and s.reason is None and s.tail_suggested is None, (kind, s.reason)
    assert abs(s.period - cyc.period) <= case.period_tol, (kind, s.period, cyc.period)
    assert abs(s.x1_max_abs - cyc.x1_max) <= case.x1_tol, (kind, s.x1_max_abs, cyc.x1_max)
    if "h" in case.extra:  # locked to the samples: a whole number of them (to the events' accuracy, 1e-9 s)
        h = case.extra["h"]
        assert abs(s.period / h - round(s.period / h)) * h < 1e-9
        assert round(s.period / h) == round(cyc.period / h)
    if kind == "arm":  # each joint: the elbow drives the cycle and the shoulder follows at the same period
        joints = s.joints
        assert [j["classification"] for j in joints.values()] == ["periodic", "periodic"]
        assert abs(joints["shoulder"]["period"] - cyc.period) <= case.period_tol
        assert joints["elbow"]["x1_max_abs"] == s.x1_max_abs > 3 * joints["shoulder"]["x1_max_abs"]


@pytest.mark.parametrize("kind", list(CASES))
def test_a_tail_too_short_for_the_period_asks_for_the_tail_that_resolves_it(kind):
    """A tail from a maximum of x1 that holds two of its downward crossings of the mid-level (placed on the
    oracle's run, oracles.Orbit.short_tail: 1.2 to 2.4 periods, the hunting cycle holding its top for a while),
    one return: ``unresolved``, too few periods, and ``tail_suggested`` 3.5 times that return, which is the
    oracle's period to a return's tolerance (the cycle has settled: its return time is the period). A second run
    with that tail is periodic with that period."""
    case = CASES[kind]
    orbit, cyc = oracle_run(kind)
    tail = orbit.short_tail()
    assert 1.2 * cyc.period < tail < 2.4 * cyc.period
    s = fricobs.run(case.cfg, tail=tail).steady
    assert s.classification == "unresolved" and s.period is None
    prefix = "joint elbow: " if kind == "arm" else ""  # an arm names the unresolved joint of largest amplitude
    assert s.reason.startswith(prefix + "too few periods in the tail: 2 crossings"), s.reason
    assert f"a tail of {s.tail_suggested:.4g} s would show three" in s.reason and "t_end >=" not in s.reason
    assert abs(s.tail_suggested - 3.5 * cyc.period) <= 3.5 * case.return_tol, (s.tail_suggested, cyc.period)
    again = fricobs.run(case.cfg, tail=s.tail_suggested).steady
    assert again.classification == "periodic" and again.reason is None, again.reason
    assert abs(again.period - cyc.period) <= case.return_tol


# ------------------------------------------------------------------ rest with a known state


def test_full_order_rest_in_the_equilibrium_set_is_the_oracles_rest_point():
    """Full-order observer, under-compensated (r = 0.9) from x1 = 1: the link sticks for good after one swing, at
    the exact loop's x1*; the observer then settles at the equilibrium of (docs/further.md, "The rest states")
    xh1' = 0, xh' = 0: xh* = -n1 x1* / (b + J l2/l1 + n2), xh1* = x1* + xh*/l1, and the stuck link holds |u*| <=
    Fs. Tolerance: the switch model's band moves the point where the link sticks by eta-sized amounts (5e-8 rad
    allowed, as for the cycles' amplitude; measured 3e-10)."""
    cfg = fricobs.load_config(None, {**FULL, "compensation.r": 0.9, "simulation.t_end": 60,
                                     "simulation.x0": [1.0, 0, 0, 0]})
    run = fricobs.run(cfg)
    s = run.steady
    orbit = oracles.stick_slip_loop(0.9, [1.0, 0, 0, 0], 60.0, controller=dict(l1=148.0, l2=10952.0))
    x1s = orbit.y[-1, 0]
    assert orbit.y[-1, 1] == 0.0 and orbit.turns[-1][0] < 2.0  # the oracle stuck within 2 s, for good
    assert s.classification == "rest_set" and s.reason is None
    assert abs(s.x1_final - x1s) <= oracles.BAND_X1 and s.steady_state_error == abs(s.x1_final)
    assert abs(x1s) > 0.01  # well off the origin: a point of the set, not the origin
    # the observer's rest from fricobs's own x1 (converged: its poles are -76 +- 76i 1/s, stuck for 59 s), to
    # rounding and the integrator's 1e-10
    x1f = s.x1_final
    xh = -N1 * x1f / (B + J * 10952.0 / 148.0 + N2)
    final = dict(zip(run.trajectory.states, run.trajectory.x[-1], strict=True))
    assert final["xh"] == pytest.approx(xh, rel=1e-9) and s.xh_final == final["xh"]
    assert final["xh1"] == pytest.approx(x1f + xh / 148.0, rel=1e-9)
    u = -N1 * x1f - N2 * xh + 0.9 * math.copysign(
        oracles.stribeck(xh, FS, oracles.THESIS["Fc"], oracles.THESIS["vs"], 1.0), xh)
    assert abs(u) <= FS


def test_pid_with_exact_compensation_rests_at_the_origin_with_no_integral_left():
    """Integral action (ni = 0.2), r = 1, L = 74 > L_c: at a rest that lasts, x1 is frozen, so q' = x1 = 0 needs
    x1 = 0; the observer then settles at uc = (b + L J) xh, and the stuck link's torque (b + L J) |xh| + g(|xh|)
    exceeds Fs for every xh != 0 when L > L_c (g(v) >= Fs - (Fs - Fc) v / vs for beta = 1). So the only rest is
    the origin with xh = 0 and q = 0. The classifier says rest_origin; x1, xh and q within 1e-6 of zero (the
    classifier's own REST_POSITION; measured 6e-16, 8e-13 and 1e-16)."""
    cfg = fricobs.load_config(None, {"controller.ni": 0.2, "simulation.t_end": 150,
                                     "simulation.x0": [1.0, 0, 0, 0]})
    assert 74.0 > L_C
    run = fricobs.run(cfg)
    s = run.steady
    final = dict(zip(run.trajectory.states, run.trajectory.x[-1], strict=True))
    assert s.classification == "rest_origin" and s.reason is None, s.reason
    assert abs(s.x1_final) <= 1e-6 and s.steady_state_error == abs(s.x1_final)
    assert abs(final["q"]) < 1e-6 and abs(final["xh"]) < 1e-6
    # and the loop did move: it started at 1 rad and its integral wound up on the way
    assert np.max(np.abs(run.trajectory.state("q"))) > 0.1


def test_sampled_rest_in_the_equilibrium_set_is_the_oracles_rest_point():
    """The digital loop (400 Hz, zoh, exact stick and slip), under-compensated (r = 0.5) from x1 = 1: the link
    slides once and sticks for good at the oracle's x1*; the estimate then settles at the sampled observer's fixed
    point with y held, xh* = -b1 x1* / b4 (z_{k+1} = z_k). Tolerance: both integrate the same map to 1e-10 (the
    events' accuracy), allowed 1e-9 rad (measured 2.6e-13)."""
    cfg = fricobs.load_config(None, {**EVENT, "sampling.rate": 400.0, "compensation.r": 0.5,
                                     "simulation.t_end": 20, "simulation.x0": [1.0, 0, 0]})
    run = fricobs.run(cfg)
    s = run.steady
    orbit = oracles.sampled_loop(0.5, 74.0, 400.0, [1.0, 0, 0], 20.0)
    x1s = orbit.y[-1, 0]
    assert orbit.y[-1, 1] == 0.0 and orbit.turns[-1][0] < 5.0
    assert s.classification == "rest_set" and s.reason is None
    assert abs(s.x1_final - x1s) <= 1e-9 and abs(x1s) > 0.1
    b4 = (74.0 * J + B + N2) / J
    assert s.xh_final == pytest.approx(-N1 / J * s.x1_final / b4, rel=1e-9)  # converged: a^k = 0 after 19 s
    np.testing.assert_array_equal(run.trajectory.samples["x"][-1, :2], [s.x1_final, 0.0])


def test_arm_with_exact_compensation_rests_at_its_set_point():
    """Both joints exactly compensated (r = 1), the estimate starting at the velocity (e(0) = 0): e stays 0, so
    the loop is the PD arm with viscous friction, M x2' = -N1 (x1 - q_ref) - (N2 + B) x2 - c(x1, x2), whose energy
    x2' M x2 / 2 + (x1 - q_ref)' N1 (x1 - q_ref) / 2 falls at -x2' (N2 + B) x2: by LaSalle the set point is its
    only rest. Its slowest pole is -2.4 1/s (fricobs stability), so 10 s in the speed is below 1e-6."""
    x0 = [1.0, 0.4, 0.3, -0.2, 0.3, -0.2]
    run = fricobs.run(arm_config({"compensation.joints.elbow.r": 1.0, "simulation.x0": x0}))
    s = run.steady
    assert s.classification == "rest_origin" and s.reason is None, s.reason
    assert all(j["classification"] == "rest_origin" for j in s.joints.values())
    x = run.trajectory.x[-1]
    assert np.max(np.abs(x[:2] - Q_REF)) <= 1e-6 and s.steady_state_error <= 1e-6
    assert np.max(np.abs(x[2:])) <= 1e-6


@pytest.mark.slow  # an oracle of 25,000 samples (6 s): make test-slow
def test_a_slowly_sampled_cycle_locked_to_its_samples_is_periodic():
    """250 Hz, otherwise the sampled case above: the oracle's last returns are 1968 samples each (to 1e-6 of a
    sample). The held estimate xh is a staircase with two rows at each sample instant; a cubic through four
    rows once gave it a value at the section that moved by 1.3e-3 of its scale from return to return (3.4e-3 at
    200 Hz), so the verdict was 'aperiodic'; a state equal in the two rows around the crossing is now that
    value (at 200 Hz too)."""
    cfg = config.override(CASES["sampled"].cfg, {"sampling.rate": 250.0, "simulation.t_end": 100})
    orbit = oracles.sampled_loop(1.05, 73.5, 250.0, [1.0, 0, 0], 100.0)
    returns = np.diff(orbit.section[orbit.section >= 50.0]) * 250.0
    assert np.all(np.abs(returns - 1968.0) < 1e-6)
    s = fricobs.run(cfg, tail=50.0).steady
    assert s.classification == "periodic", s.reason
    assert abs(s.period - 1968 / 250.0) < 1e-9
    s = fricobs.run(config.override(cfg, {"sampling.rate": 200.0}), tail=50.0).steady
    assert s.classification == "periodic" and abs(s.period - 1626 / 200.0) < 1e-9, (s.reason, s.period)
