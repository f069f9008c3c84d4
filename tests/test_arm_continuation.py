"""``fricobs continue`` for an arm (smooth friction): the branch of limit cycles in the common r from the set
point's Hopf point, through its fold, and the fold curve over a joint's gain.

Oracles:
* one joint (a chain of one link, J = I + m lc^2, set point away from 0): the thesis loop's branch (Table 5.2's
  first row), its Hopf value (5.6) and fold, from a second model (the one-link kernels, their analytic Jacobian);
* the two-link arm: the branch's start equals the closed-form Hopf value (fricobs stability: the linearisation
  of docs/arms.md, Brent and Routh-Hurwitz), the small cycles' limit equals it, every fold is found again by
  shooting on the compiled flow, and a stable cycle of the branch is the attractor a simulation (another
  integrator, in the arm's error coordinates, not about the set point) settles on: same period and amplitudes;
  below the fold the arm settles on its set point;
* the fold curve over the elbow's observer gain passes through the branch's fold at the config's gain.

The compiled continuation of an arm costs about a minute of compiling on a fresh clone: the tests that run it
are slow (``make test-slow``); the refusals stay in the quick suite.
"""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from fricobs import api, config, engine
from fricobs.analysis import arm_stability
from fricobs.analysis.continuation import branch as B
from fricobs.analysis.continuation import driver
from fricobs.analysis.continuation import fold_curve as FC
from fricobs.errors import UserError

TWO_LINK = "configs/arm/two-link-smooth.yaml"


def arm_branch(cfg, **settings):
    return driver.run(cfg, "compensation.r", "hopf",
                      driver.default_stop("compensation.r", "hopf", B.Settings(**settings), arm=True), confirm=True)


@pytest.fixture(scope="module")
def two_link():
    cfg = config.load(TWO_LINK)
    return cfg, arm_branch(cfg)


@pytest.mark.slow
def test_one_joint_is_the_thesis_branch():
    link = config.load("configs/table-5.2.yaml")
    data = yaml.safe_load(link.to_yaml())
    data["plant"] = {"kind": "chain", "links": [{"m": 1.0, "l": 0.3, "lc": 0.1, "I": link.plant.J - 0.01}]}
    data["controller"]["q_ref"] = 0.3  # about a set point away from 0 (the arm's positions are shifted)
    for key in ("method", "coordinates"):
        data["simulation"].pop(key, None)
    chain = config.loads(yaml.safe_dump(data), "<chain>")
    arm_res = arm_branch(chain)
    link_res = driver.run(link, "compensation.r", "hopf", B.Settings(stop_after_folds=1, points_after_fold=5),
                          confirm=False)
    # Hopf: (5.6) against the arm's closed form (both 1e-9 of each other in test_arm_stability)
    assert arm_res.hopf[0]["r"] == pytest.approx(link_res.hopf[0]["r"], rel=1e-9)
    # the fold of the two models' collocations (the arm's Jacobian by central differences, the thesis loop's
    # analytic): the thesis's Table 5.2 prints 1.000612 for this row (fricobs's one-link value 1.0006181)
    assert arm_res.folds[0]["r"] == pytest.approx(link_res.folds[0]["r"], abs=1e-9)
    assert arm_res.folds[0]["r"] == pytest.approx(1.000612, abs=1e-5)
    assert arm_res.folds[0]["period"] == pytest.approx(link_res.folds[0]["period"], rel=1e-7)
    # positions about the set point: the arm's max x1 is the thesis loop's (whose set point is 0)
    assert arm_res.folds[0]["x1_max"] == pytest.approx(link_res.folds[0]["x1_max"], rel=1e-6)
    assert arm_res.folds[0]["methods_differ"] < 1e-9


@pytest.mark.slow
def test_two_link_branch_starts_at_the_closed_form_hopf_value(two_link):
    cfg, res = two_link
    r_hopf = arm_stability.stability(cfg).r_hopf
    h = res.hopf[0]
    assert h["r"] == r_hopf
    assert h["branch_limit"] == pytest.approx(r_hopf, abs=1e-9)  # the small cycles shrink onto it
    assert h["subcritical"]  # unstable small cycles on the side where the set point is stable
    assert 2 * np.pi / h["period"] == pytest.approx(arm_stability.stability(cfg).omega_hopf, rel=1e-6)
    fold = res.folds[0]
    assert 1.0 < fold["r"] < r_hopf
    assert fold["methods_differ"] < 1e-9  # collocation and shooting
    assert res.branch.stop == "5 points after fold 1"
    assert max(p.multipliers.trivial_error for p in res.branch.points) < 1e-5
    # per-joint extremes at the fold, about the set point
    joints = fold["joints"]
    assert set(joints) == {"shoulder", "elbow"}
    for j in joints.values():
        assert j["x1_min"] < 0 < j["x1_max"] and j["amplitude"] > 0
    assert joints["shoulder"]["x1_max"] == fold["x1_max"]


@pytest.mark.slow
def test_a_stable_cycle_of_the_branch_is_the_simulated_attractor(two_link):
    cfg, res = two_link
    br = res.branch
    point = br.points[-1]  # past the fold: stable
    assert point.stable
    system = br.system
    y0 = system.physical(point.orbit.Y[0])
    t_end = 15.0
    sim = config.override(cfg, {"compensation.r": point.value, "simulation.x0": list(y0),
                                "simulation.t_end": t_end, "simulation.output_dt": 0.001})
    traj = engine.simulate(sim)
    dx = traj.x[:, :2] - np.array(cfg.q_ref())
    late = traj.t > t_end - 3.0
    amplitude = 0.5 * (dx[late].max(axis=0) - dx[late].min(axis=0))
    # the output grid (1 ms) samples the extremes to (omega dt)^2 / 8 of the amplitude: 3e-6
    assert amplitude == pytest.approx(0.5 * (point.maxima[:2] - point.minima[:2]), rel=1e-5)
    x2 = traj.x[:, 2]
    down = np.nonzero((x2[:-1] > 0) & (x2[1:] <= 0))[0]
    w = x2[down] / (x2[down] - x2[down + 1])
    crossings = traj.t[down] + w * (traj.t[down + 1] - traj.t[down])
    assert np.diff(crossings)[-3:] == pytest.approx(point.period, rel=1e-5)
    # below the fold no cycle: from the fold's orbit the arm settles on its set point
    fold = res.folds[0]
    start = system.physical(br.points[fold["index"]].orbit.Y[0])
    below = config.override(cfg, {"compensation.r": fold["r"] - 2e-4, "simulation.x0": list(start),
                                  "simulation.t_end": 30.0})
    traj = engine.simulate(below)
    assert np.abs(traj.x[-1, :2] - np.array(cfg.q_ref())).max() < 1e-12


@pytest.mark.slow
def test_fold_curve_over_a_joint_gain_passes_through_the_branch_fold(two_link):
    cfg, res = two_link
    curve = FC.follow(cfg, "observer.joints.elbow.L", (1100.0, 1300.0), steps=1)
    at = {f.second: f.r for f in curve.folds}
    assert at[1200.0] == pytest.approx(res.folds[0]["r"], abs=1e-9)
    # a larger elbow gain lowers the fold and the Hopf value (the one-link trend of Table 5.2)
    assert at[1100.0] > at[1200.0] > at[1300.0]
    hopf = {h["second"]: h["r"] for h in curve.hopf}
    assert hopf[1200.0] == pytest.approx(res.hopf[0]["r"], abs=1e-12)
    assert all(hopf[p] > at[p] for p in at)


def test_refusals(tmp_path):
    with pytest.raises(UserError, match="smooth friction"):
        api.continue_branch("configs/arm/two-link.yaml", output=tmp_path / "b.h5")
    with pytest.raises(UserError, match="no joint 'wrist'"):
        api.continue_branch(TWO_LINK, param="observer.joints.wrist.L", output=tmp_path / "b.h5")
    with pytest.raises(UserError, match="--param"):
        api.continue_branch("configs/table-5.2.yaml", param="observer.joints.elbow.L", output=tmp_path / "b.h5")
    with pytest.raises(UserError, match="common value"):
        api.continue_branch(TWO_LINK, ["controller.joints.elbow.n2=0.05"], param="controller.n2",
                            output=tmp_path / "b.h5")
    with pytest.raises(UserError, match="--fold-curve"):
        api.fold_curve(TWO_LINK, second="observer.joints.elbow.q_ref", output=tmp_path / "f.h5")
