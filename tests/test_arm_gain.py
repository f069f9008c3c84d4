"""The critical observer gain of an arm (fricobs.analysis.arm_gain), from both sides.

* one joint: the bound is (3.13) with J = I + m lc^2 (the one-link command's L_c, to 1e-12 relative);
* the bound itself: the largest generalised eigenvalue of (D, M(q)) maximised over the elbow angle by scipy's
  bounded scalar minimiser on pinocchio's mass matrix (an independent route; the grid's value is a lower bound
  of the maximum, equal where the grid holds the maximiser: the stretched arm, q2 = 0);
* above it (a common gain 10% over L_c) the exactly compensated two-link arm reaches its set point from every
  tested state; below it the naive rule (3.13) per joint with the mass matrix's diagonal is met by L = 120, 400
  and the arm misses its set point: the naive rule is unsafe.
"""

from __future__ import annotations

import numpy as np
import pytest
import yaml
from scipy.linalg import eigh
from scipy.optimize import minimize_scalar

from fricobs import config, engine, experiment
from fricobs.analysis import arm_gain
from fricobs.analysis.critical_gain import critical_gain as one_link_gain

TWO_LINK = "configs/arm/two-link.yaml"


def test_one_joint_is_the_thesis_rule():
    link = config.load("configs/default.yaml")
    data = yaml.safe_load(open("configs/default.yaml").read())
    data["plant"] = {"kind": "chain", "links": [{"m": 1.0, "l": 0.3, "lc": 0.1, "I": link.plant.J - 0.01}]}
    chain = config.loads(yaml.safe_dump(data), "<chain>")
    arm, one = arm_gain.critical_gain(chain), one_link_gain(link)
    assert arm.L_c == pytest.approx(one.L_c, rel=1e-12)
    assert arm.L_c_naive["j1"] == pytest.approx(one.L_c, rel=1e-12)
    assert arm.observer_error_stable == one.observer_error_stable
    assert arm.positions == 1  # the root joint's angle changes nothing the arm feels


def test_the_bound_is_the_maximum_over_the_elbow_angle():
    pin = pytest.importorskip("pinocchio")
    cfg = config.load(TWO_LINK)
    res = arm_gain.critical_gain(cfg)
    links = yaml.safe_load(cfg.to_yaml())["plant"]["links"]
    model = pin.Model()
    parent, offset = 0, 0.0
    for lk in links:
        parent = model.addJoint(parent, pin.JointModelRZ(), pin.SE3(np.eye(3), np.array([offset, 0.0, 0.0])), "j")
        model.appendBodyToJoint(parent, pin.Inertia(lk["m"], np.array([lk["lc"], 0.0, 0.0]),
                                                    np.diag([0.0, lk["I"], lk["I"]])), pin.SE3.Identity())
        offset = lk["l"]
    data = model.createData()
    D = np.diag([res.d["shoulder"], res.d["elbow"]])
    assert res.d["shoulder"] == pytest.approx((0.5429 - 0.3939) / 0.0753 - 0.0809, rel=1e-14)

    def minus_top(q2):
        M = pin.crba(model, data, np.array([0.0, q2]))
        return -eigh(D, np.triu(M) + np.triu(M, 1).T, eigvals_only=True)[-1]

    best = min((minimize_scalar(minus_top, bounds=(a, a + 1.0), method="bounded", options={"xatol": 1e-10})
                for a in np.arange(-np.pi, np.pi, 1.0)), key=lambda r: r.fun)
    assert res.L_c == pytest.approx(-best.fun, rel=1e-9)
    assert abs(np.cos(best.x) - 1.0) < 1e-6 and res.worst_position["elbow"] == 0.0  # the stretched arm


STARTS = [[1.0, 0.4, 0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0, 0.0, 0.0], [-0.5, 1.2, 0.3, -0.3, 0.0, 0.2],
          [0.6, -1.0, 0.0, 0.5, 0.4, 0.0]]


@pytest.mark.parametrize("x0", STARTS)
def test_above_the_bound_the_arm_reaches_its_set_point(x0):
    cfg = config.load(TWO_LINK)
    L = 1.1 * arm_gain.critical_gain(cfg).L_c
    run = experiment.run(config.override(cfg, {"observer.L": L, "observer.joints": None, "simulation.x0": x0}))
    assert run.steady.classification == "rest_origin", run.steady.joints
    assert max(abs(v) for v in run.trajectory.final_error) < 1e-9  # from up to 0.3 rad/s


def test_the_naive_rule_is_unsafe():
    cfg = config.load(TWO_LINK, ["observer.L=120", "observer.joints.elbow.L=400", "simulation.t_end=40"])
    res = arm_gain.critical_gain(cfg)
    assert res.meets_naive and not res.observer_error_stable
    assert res.L_c_naive["shoulder"] < 120 and res.L_c_naive["elbow"] < 400 < res.L_c
    run = experiment.run(cfg)
    assert run.steady.classification == "rest_set"  # at rest off the set point, with exact compensation
    assert run.steady.steady_state_error > 1e-3
    # the same start with the common gain above the bound settles
    ok = engine.simulate(config.override(cfg, {"observer.L": 1.1 * res.L_c, "observer.joints": None}))
    assert np.max(np.abs(ok.x[-1, :2] - np.array([0.5, -0.3]))) < 1e-9


def test_bound_at_a_pose_and_the_joint_that_sets_it():
    """:func:`arm_gain.bound_at`: at the stretched two-link arm it is the command's L_c (reached there); for
    one joint (3.13); the joint that sets it is the one whose friction, left out, lowers it most, and the
    bound is linear in the d_i: leaving out a joint with d_i = 0 changes nothing."""
    cfg = config.load(TWO_LINK)
    res = arm_gain.critical_gain(cfg)
    # the command's set_point is the bound at q_ref (the two-link arm's: 988 1/s, below the 1083 of its range)
    assert res.set_point == arm_gain.bound_at(cfg, cfg.q_ref()).as_dict()
    assert res.set_point["L_c"] < res.L_c and res.set_point["setting_joint"] == "elbow"
    at = arm_gain.bound_at(cfg, [res.worst_position[n] for n in cfg.joint_names])
    assert at.L_c == pytest.approx(res.L_c, rel=1e-12)
    assert at.setting_joint == min(at.without, key=at.without.get)
    assert max(abs(v) for v in at.mode.values()) == pytest.approx(1.0)
    assert at.naive["elbow"] == pytest.approx(res.L_c_naive["elbow"], rel=1e-12)  # M_22 is the same everywhere
    # without the elbow's friction the bound is the shoulder's alone: d_1 / (1 / (M^-1)_11)
    assert at.without["elbow"] == pytest.approx(at.felt["shoulder"], rel=1e-12)
    data = yaml.safe_load(open("configs/default.yaml").read())
    link = config.load("configs/default.yaml")
    data["plant"] = {"kind": "chain", "links": [{"m": 1.0, "l": 0.3, "lc": 0.1, "I": link.plant.J - 0.01}]}
    one = arm_gain.bound_at(config.loads(yaml.safe_dump(data), "<chain>"), [0.4])
    assert one.L_c == pytest.approx(one_link_gain(link).L_c, rel=1e-12)
    assert one.without["j1"] == 0.0
