"""critical-gain with a compensation that is not the friction (r != 1 or compensation.model), issue 32.

The derivation (fricobs.analysis.critical_gain's notes, docs/commands.md): the plant's L_c still makes the
observer error contract, the mismatch d = f - r f_m is a bounded input, so |e(t)| <= |e0| exp(-a t) +
D / (a J) (1 - exp(-a t)), a = L - L_c, D = sup |d|; rest states with e != 0 (x2 = 0, xh = s sigma) exist
exactly when (L J + b_obs) s + r g_m(s) <= Fs for some s > 0: for every L when r Fs_m < Fs, else for
L <= L_c_rest = (sup_s (Fs - r g_m(s)) / s - b_obs) / J.

Oracles: (1) the thesis's exact compensation gives (3.13) back and the compensation's own slope at
r Fs_m = Fs (closed forms); (2) L_c_rest against a dense grid written out here; (3) the loop's own kernels
(the switch model) hold the rest states the inequality predicts, from states built here, and leave them once
L is above L_c_rest; (4) simulated observer errors stay under the trajectory bound at every output row, and
come within a stated factor of it (the bound is not vacuous).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from fricobs import config, experiment
from fricobs.analysis import critical_gain as cg

FS, FC, VS, B, J, N1, N2 = 0.5429, 0.3939, 0.0753, 0.0809, 0.026, 0.4, 0.02  # the default config's


@pytest.fixture(scope="module")
def default():
    return config.load(None)


def gain(cfg, **values):
    return cg.critical_gain(config.override(cfg, values))


def g(s, Fs=FS, Fc=FC, vs=VS, beta=1.0):
    return Fc + (Fs - Fc) * np.exp(-((s / vs) ** beta))


def test_exact_compensation_gives_3_13_back(default):
    res = gain(default)
    assert res.L_c_rest == pytest.approx(res.L_c, rel=1e-13)  # beta = 1: the limit s -> 0, the same closed form
    assert res.mismatch_torque == 0.0 and res.e_bound == 0.0 and res.rest_states_every_L is False
    assert res.verdict.startswith("L > L_c")  # the thesis's verdict unchanged


def test_beta_above_one_rest_bound_is_the_secant_not_the_slope(default):
    """beta = 2: the rest states need the secant (Fs - g(s))/s, whose supremum is below the slope's eta_beta."""
    res = gain(default, **{"friction.beta": 2.0})
    u = np.geomspace(1e-6, 1e2, 2_000_001)
    secant = np.max(-np.expm1(-(u**2)) / u) * (FS - FC) / VS  # dense grid: relative spacing 1e-5 near the peak
    assert res.L_c_rest == pytest.approx((secant - B) / J, rel=1e-8)
    assert res.L_c_rest < res.L_c - 10.0


def test_compensations_own_slope_when_its_static_level_is_the_plants(default):
    """r Fs_m = Fs, beta 1: L_c_rest = (r (Fs_m - Fc_m) / vs_m - b_obs) / J, (3.13) with the model's levels."""
    r, model = 0.8, {"Fs": FS / 0.8, "Fc": 0.30, "vs": 0.05}
    res = gain(default, **{"compensation.r": r, "compensation.model": model})
    assert res.L_c_rest == pytest.approx((r * (model["Fs"] - model["Fc"]) / model["vs"] - B) / J, rel=1e-12)
    assert res.L_c == gain(default).L_c  # the contraction is the plant's


@pytest.mark.parametrize("r", [1.02, 1.05, 1.2])
def test_over_compensation_lowers_the_rest_bound_dense_grid(default, r):
    res = gain(default, **{"compensation.r": r})
    s = np.geomspace(1e-9, 10.0, 2_000_001)
    assert res.L_c_rest == pytest.approx((np.max((FS - r * g(s)) / s) - B) / J, rel=1e-8)
    assert res.L_c_rest < res.L_c and res.rest_states_every_L is False


@pytest.mark.parametrize("values", [{"compensation.r": 0.95},
                                    {"compensation.model": {"Fs": 0.52, "Fc": 0.3939, "vs": 0.0753}}])
def test_a_static_level_under_the_plants_leaves_rest_states_at_every_gain(default, values):
    res = gain(default, **values)
    assert res.rest_states_every_L and res.L_c_rest is None and "for every L" in res.verdict


def rest_state(cfg, s: float) -> list[float]:
    """[x1, 0, xh] with xh = s at rest for the observer (xh' = 0): n1 x1 = -(L J + b_obs + n2) xh."""
    L = cfg.observer.L
    return [-(L * J + B + N2) * s / N1, 0.0, s]


def held(cfg, x0, t_end=2.0) -> bool:
    """Whether the loop's kernels keep the link at the state x0 (no motion to 1e-12 rad)."""
    run = experiment.run(config.override(cfg, {"simulation.x0": x0, "simulation.t_end": t_end,
                                               "simulation.output_dt": 0.01}))
    x = run.trajectory.x
    return bool(np.max(np.abs(x[:, 0] - x0[0])) < 1e-12 and np.max(np.abs(x[:, 1])) < 1e-12)


@pytest.mark.parametrize("r", [1.05, 1.2])
def test_the_loop_holds_rest_states_exactly_below_the_rest_bound(default, r):
    Lr = gain(default, **{"compensation.r": r}).L_c_rest
    for L, expect in ((0.9 * Lr, True), (1.1 * Lr, False)):
        cfg = config.override(default, {"compensation.r": r, "observer.L": L})
        s = np.geomspace(0.01, 1.0, 41)  # the set lies around s* = 0.057 (r = 1.05) and 0.154 (r = 1.2)
        allowed = (L * J + B) * s + r * g(s) <= FS  # the rest condition, written out
        assert allowed.sum() >= (3 if expect else 0) and allowed.any() == expect
        for si, ok in zip(s[::2], allowed[::2], strict=True):
            assert held(cfg, rest_state(cfg, float(si))) == bool(ok), (L, si)


def test_a_weak_model_is_held_at_rest_off_the_origin_at_a_high_gain(default):
    model = {"Fs": 0.52, "Fc": 0.3939, "vs": 0.0753}  # Fs_m < Fs
    cfg = config.override(default, {"compensation.model": model, "observer.L": 300.0})
    s = 0.1 * (FS - model["Fs"]) / (300.0 * J + B)  # well inside (L J + b) s + g_m(s) <= Fs
    assert held(cfg, rest_state(cfg, s))


@pytest.mark.parametrize("values", [
    {"compensation.r": 0.9},
    {"compensation.r": 1.1},
    {"compensation.model": {"Fs": 0.60, "Fc": 0.33, "vs": 0.05}},
])
def test_observer_error_stays_under_the_mismatch_bound(default, values):
    L = 150.0
    cfg = config.override(default, {**values, "observer.L": L, "simulation.output_dt": 1e-3, "simulation.t_end": 5.0})
    res = cg.critical_gain(cfg)
    a = L - res.L_c
    assert res.e_bound == pytest.approx(res.mismatch_torque / (a * J), rel=1e-15)
    worst = 0.0
    for x0 in ([1.0, 0.0, 0.0], [-0.5, 2.0, 0.0], [0.3, 0.0, 3.0], [0.0, 4.0, -4.0]):
        run = experiment.run(config.override(cfg, {"simulation.x0": x0}))
        t, x = run.trajectory.t, run.trajectory.x
        e = x[:, 1] - x[:, 2]
        decay = np.exp(-a * t)
        bound = abs(x0[1] - x0[2]) * decay + res.e_bound * (1.0 - decay)
        assert np.all(np.abs(e) <= bound + 1e-9), float(np.max(np.abs(e) - bound))  # 1e-9: integration error
        worst = max(worst, float(np.max(np.abs(e[t > 5.0 / a]))))  # after five time constants
    assert worst > 0.3 * res.e_bound  # the bound is of the mismatch's size, not vacuous (observed 56-88 %)


def test_smooth_friction_bounds_with_the_exact_rate_and_has_no_rest_states(default):
    smooth = {"friction.model": "smooth", "friction.eps": 1e4, "friction.treatment": None, "friction.eta": None}
    res = gain(default, **smooth, **{"compensation.r": 0.9})
    assert res.L_c_rest is None and res.rest_states_every_L is None
    v = np.geomspace(1e-9, 10.0, 2_000_001)
    d = 0.1 * g(v) * (2 / math.pi) * np.arctan(1e4 * v)  # r = 0.9: f - r f = 0.1 f
    assert res.mismatch_torque == pytest.approx(np.max(d), rel=1e-8)
    assert res.e_bound == pytest.approx(res.mismatch_torque / ((res.L - res.L_c_exact) * J), rel=1e-15)


def test_full_order_observer_and_adaptation_leave_the_mismatch_fields_empty(default):
    full = gain(default, **{"observer": {"kind": "full", "l1": 148.0, "l2": 10952.0},
                            "simulation.x0": [1.0, 0.0, 0.0, 0.0], "compensation.r": 0.9})
    assert full.observer == "full" and full.e_bound is None and full.L_c_rest is None
    adapt = gain(default, **{"compensation.adapt": {}, "compensation.r": 0.9,
                             "simulation.x0": [1.0, 0.0, 0.0, 0.0, 1.0, 1.0]})
    assert adapt.e_bound is None and adapt.mismatch_torque is None
    assert gain(default, **{"compensation.r": 0.9}).e_bound is not None  # the same loop without adaptation
