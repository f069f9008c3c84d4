"""Rest sets of an arm (docs/arms.md, 'Rest sets of an arm'; fricobs.analysis.arm_equilibrium).

* one joint: the set is the thesis's (5.8)-(5.10) of analysis/equilibria.py (J = I + m lc^2), to 1e-12, with
  sets that do not touch the origin (over-compensation with a Stribeck shape beta > 1) and an empty one;
* the extremes of the two-link arm with r = 0.8 at the elbow: a grid of twice the points gives them to 1e-9,
  the extreme states satisfy (O) and (S), a position just beyond an extreme is not at rest;
* the loop's own kernels hold the set's states: the compiled field has x2' = 0 exactly and xh' at rounding
  there, and a released joint just outside; integrated (slow), x1 stays put to 1e-12 inside and moves outside;
* simulations that come to rest (slow) do so inside the set, satisfying the conditions to the integrator's
  tolerance;
* exact compensation: the set is the rest point above the critical gain at the set point and a thin cone below;
* gravity on the three-link vertical arm: without compensation the set is centred on the PD's rest point against
  gravity and misses the set point (stiction cannot hold gravity there), with a tiny gravity it holds it, and
  controller.gravity: true recentres the set on the set point.
"""

from __future__ import annotations

import json
from pathlib import Path

import h5py
import numpy as np
import pytest
import yaml
from scipy.linalg import eigh
from typer.testing import CliRunner

import fricobs
from fricobs import config, engine, experiment
from fricobs.analysis import arm_equilibrium as ae
from fricobs.analysis import equilibria
from fricobs.cli import app
from fricobs.errors import UserError
from fricobs.model import arm, kernels, robot

CONFIGS = Path(__file__).resolve().parents[1] / "configs"
TWO_LINK = str(CONFIGS / "arm" / "two-link.yaml")
THREE_LINK = str(CONFIGS / "arm" / "three-link-vertical.yaml")
ELBOW_08 = ["compensation.joints.elbow.r=0.8"]


@pytest.fixture(scope="module")
def two_link():
    cfg = config.load(TWO_LINK, ELBOW_08)
    return cfg, ae.equilibrium_set(cfg), ae.Rest(cfg)


@pytest.fixture(scope="module")
def vertical():
    """The three-link vertical arm with and without gravity compensation, and with a tiny gravity."""
    out = {}
    for name, sets in (("compensated", []), ("uncompensated", ["controller.gravity=false"]),
                       ("tiny", ["controller.gravity=false", "plant.gravity=0.2"])):
        cfg = config.load(THREE_LINK, sets)
        out[name] = (cfg, ae.equilibrium_set(cfg), ae.Rest(cfg))
    return out


def as_chain(link):
    """The one-link config ``link`` as a one-link chain of the same inertia (I + m lc^2 = J)."""
    data = yaml.safe_load(link.to_yaml())
    data["plant"] = {"kind": "chain", "links": [{"m": 1.0, "l": 0.3, "lc": 0.1, "I": link.plant.J - 0.01}]}
    return config.loads(yaml.safe_dump(data), "<chain>")


# ------------------------------------------------------------------------------------ one joint: (5.8)-(5.10)
@pytest.mark.parametrize("path, sets", [
    ("default.yaml", ["compensation.r=0.9"]),
    ("default.yaml", ["compensation.r=0.5", "observer.L=20"]),
    ("default.yaml", ["compensation.r=1.1"]),  # over-compensation: only the origin
    ("thesis/table2.1.yaml", ["compensation.r=0.8", "friction.treatment=switch", "friction.eta=1e-9"]),  # asymmetric
    ("default.yaml", ["compensation.r=1.2", "friction.beta=2", "observer.L=10"]),  # intervals off the origin
    ("default.yaml", ["compensation.r=1.05", "friction.beta=3", "observer.L=15"]),
])
def test_one_joint_is_the_thesis_set(path, sets):
    link = config.load(CONFIGS / path, sets)
    one = equilibria.equilibrium_set(link)
    res = ae.equilibrium_set(as_chain(link))
    assert res.empty == one.empty
    for key in ("xh_min", "xh_max", "x1_min", "x1_max"):
        assert res.as_dict()[key]["j1"] == pytest.approx(getattr(one, key), abs=1e-12), key
    assert res.x1_per_xh[0][0] == pytest.approx(one.x1_per_xh, rel=1e-12)
    assert res.error_max["j1"] == res.x1_max["j1"]  # q_ref = 0
    assert res.contains_set_point and res.rest_points == [{"j1": 0.0}] and res.map is None


# ------------------------------------------------------------------------------------ the extremes
def test_a_finer_grid_gives_the_same_extremes(two_link, vertical, monkeypatch):
    monkeypatch.setattr(ae, "GRID_POINTS", 2 * ae.GRID_POINTS)
    for cfg, res, _ in (two_link, vertical["compensated"]):
        fine = ae.equilibrium_set(cfg, map_points=0)
        assert fine.search["positions"] > 1.5 * res.search["positions"]
        for key in ("error_min", "error_max", "xh_min", "xh_max"):
            for joint in cfg.joint_names:
                assert getattr(fine, key)[joint] == pytest.approx(getattr(res, key)[joint], abs=1e-9), (key, joint)
        # the refinement adds one or two grid cells to the grid's own extremes (the set is pointed there)
        for joint, gain in res.search["refinement_gain"].items():
            assert 0.0 <= gain["min"] < 0.02 and 0.0 <= gain["max"] < 0.02, joint
        assert res.search["vertices"] == res.search["refined"]


def test_the_extremes_are_rest_states_on_the_boundary(two_link):
    cfg, res, rest = two_link
    assert not res.empty and res.worst_joint == "elbow"
    assert res.error_min["elbow"] < -0.4 and res.error_max["elbow"] > 0.45  # r = 0.8, n1 = 0.4
    assert res.error_min["shoulder"] < -0.15 and res.error_max["shoulder"] > 0.15  # r = 1, moved by the elbow
    for k, joint in enumerate(rest.names):
        for side, sign in (("min", -1.0), ("max", 1.0)):
            state = res.extreme_states[joint][side]
            x1, xh, branch = (np.array(state[key]) for key in ("x1", "xh", "branch"))
            assert x1[k] - rest.q_ref[k] == getattr(res, f"error_{side}")[joint]
            assert np.max(np.abs(rest.observer_residual(x1, xh))) < 1e-13  # (O)
            assert np.all(branch * xh >= 0.0)
            margins = rest.margins(rest.holding(x1, xh, branch))
            assert np.max(margins) <= 1e-12  # (S) with the compensation on the branch ...
            on_face = np.abs(xh) <= 1e-15
            assert np.sum(np.abs(margins) <= 1e-12) + np.sum(on_face) == 2  # ... at a vertex of its conditions
            # a position just beyond the extreme is not a rest state
            beyond = x1.copy()
            beyond[k] += sign * 1e-6
            assert rest.member(beyond)[0] > 0.0


def test_the_map_is_the_set(two_link):
    cfg, res, rest = two_link
    m = res.map
    assert m["joints"] == ["shoulder", "elbow"] and len(m["inside"]) == m["points"] == ae.MAP_POINTS
    inside = np.array(m["inside"], dtype=bool)
    assert 0.05 < m["fraction"] == inside.mean() < 0.5
    e0, e1 = res.arrays["error0"], res.arrays["error1"]
    assert e0[0] < res.error_min["shoulder"] and e0[-1] > res.error_max["shoulder"]
    # every mapped rest state within the extremes; the map's frame (15% beyond them) outside
    i, j = np.nonzero(inside)
    assert np.all((e0[i] >= res.error_min["shoulder"]) & (e0[i] <= res.error_max["shoulder"]))
    assert np.all((e1[j] >= res.error_min["elbow"]) & (e1[j] <= res.error_max["elbow"]))
    assert not inside[0].any() and not inside[-1].any() and not inside[:, 0].any() and not inside[:, -1].any()
    assert res.contains_set_point and res.set_point_margin == -0.5429  # xh = 0, uc = 0 there: h = 0
    # the extremes are reached on the boundary of the mapped set: within a map cell of a mapped rest state
    cell = e0[1] - e0[0]
    assert e0[i].min() - res.error_min["shoulder"] < 2 * cell and res.error_max["shoulder"] - e0[i].max() < 2 * cell


def inside_states(res, rest, count, seed=0):
    """``count`` rest states from the map, well inside (margin below -0.02 Nm)."""
    margin, e0, e1 = res.arrays["margin"], res.arrays["error0"], res.arrays["error1"]
    idx = np.argwhere(margin < -0.02)
    pick = idx[np.random.default_rng(seed).choice(len(idx), count, replace=False)]
    states = []
    for i, j in pick:
        x1 = rest.q_ref + np.array([e0[i], e1[j]])
        states.append((x1, rest.member(x1)[1]))
    return states


def beyond_states(res, rest):
    """For each joint and side, the position 1e-5 beyond the extreme with the estimate (O) gives there."""
    out = []
    for k, joint in enumerate(rest.names):
        for side, sign in (("min", -1.0), ("max", 1.0)):
            x1 = np.array(res.extreme_states[joint][side]["x1"])
            x1[k] += sign * 1e-5
            margin, xh = rest.member(x1)
            assert margin > 0.0
            out.append((x1, xh))
    return out


def field_at(a, x1, xh):
    y = np.concatenate([x1, np.zeros(2), xh])
    out = np.empty(6)
    kernels.rhs(0.0, y, a.pa, a.model, 0.0, out)
    return out


def test_the_loop_kernels_hold_the_set(two_link):
    cfg, res, rest = two_link
    a = robot.build(cfg, arm.ESTIMATE)
    for x1, xh in inside_states(res, rest, 5):
        f = field_at(a, x1, xh)
        assert np.all(f[:2] == 0.0)  # x1' = x2 = 0
        assert np.max(np.abs(f[2:4])) < 1e-13  # every joint held: x2' = M^-1 (u - g - h) at rounding
        assert np.max(np.abs(f[4:])) < 1e-11  # the observer at rest (rounding of M^-1 (...) - L xh)
    for x1, xh in beyond_states(res, rest):
        f = field_at(a, x1, xh)
        assert np.max(np.abs(f[2:4])) > 1e-6  # a joint released
        assert np.max(np.abs(f[4:])) < 1e-11  # (O) still holds: the friction alone lets go


@pytest.mark.slow  # the arm's DOP853 kernels (a kernel family of its own, about 40 s to compile)
def test_integrated_rest_states_stay_put_and_others_move(two_link):
    cfg, res, rest = two_link
    for x1, xh in inside_states(res, rest, 3):
        traj = engine.simulate(config.override(cfg, {"simulation.x0": [*map(float, x1), 0.0, 0.0, *map(float, xh)],
                                                     "simulation.t_end": 0.05}))
        assert np.max(np.abs(traj.x[:, :2] - x1)) <= 1e-12
        assert np.max(np.abs(traj.x[:, 4:] - xh)) <= 1e-9
    for x1, xh in beyond_states(res, rest):
        traj = engine.simulate(config.override(cfg, {"simulation.x0": [*map(float, x1), 0.0, 0.0, *map(float, xh)],
                                                     "simulation.t_end": 0.05}))
        assert np.max(np.abs(traj.x[:, :2] - x1)) > 1e-9


STARTS = [[1.0, 0.4, 0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0, 0.0, 0.0], [-0.5, 1.2, 0.3, -0.3, 0.0, 0.2],
          [0.6, -1.0, 0.0, 0.5, 0.4, 0.0], [0.5, -0.3, 2.0, -3.0, 0.0, 0.0]]


def rests_inside(cfg, res, rest, x0, t_end=20.0):
    """Simulate from ``x0``; the final state is at rest inside the set. Returns how far inside the extremes (rad)
    and (S)'s largest margin there (Nm)."""
    n = rest.n
    run = experiment.run(config.override(cfg, {"simulation.x0": x0, "simulation.t_end": t_end}))
    assert run.steady.classification == "rest_set", run.steady.joints
    x = run.trajectory.x[-1]
    x1, x2, xh = x[:n], x[n:2 * n], x[2 * n:]
    assert np.max(np.abs(x2)) < 1e-10
    residual, margins = rest.conditions(x1, xh)
    assert np.max(np.abs(residual)) < 1e-9 and np.max(margins) < 0.0  # (O) to the tolerance, (S) held
    assert rest.member(x1)[0] < 0.0  # the position is in the set with the estimate (O) gives it
    d = x1 - rest.q_ref
    depth = min(min(d[k] - res.error_min[j], res.error_max[j] - d[k]) for k, j in enumerate(rest.names))
    assert depth > 0.0
    return depth, float(np.max(margins))


@pytest.mark.slow  # the arm's DOP853 kernels
@pytest.mark.parametrize("x0", STARTS)
def test_simulations_come_to_rest_inside_the_set(two_link, x0):
    cfg, res, rest = two_link
    depth, margin = rests_inside(cfg, res, rest, x0)
    assert depth > 0.05 and margin < -1e-4


# ------------------------------------------------------------------------------------ exact compensation
def test_exact_compensation_above_and_below_the_gain_at_the_set_point():
    cfg = config.load(TWO_LINK)
    assert ae.equilibrium_set(cfg, map_points=0).empty  # L = 1200 above the arm's bound L_c = 1083
    rest = ae.Rest(cfg)
    M = rest.terms(rest.q_ref, np.zeros(2))[0]
    d = (0.5429 - 0.3939) / 0.0753 - 0.0809
    at_set_point = float(eigh(np.diag([d, d]), M, eigvals_only=True)[-1])  # sym(M L) - D > 0 above it, here
    above = ae.equilibrium_set(config.override(cfg, {"observer.L": 1.02 * at_set_point}), map_points=0)
    assert above.empty and above.worst_error == 0.0
    below = ae.equilibrium_set(config.override(cfg, {"observer.L": 0.98 * at_set_point}), map_points=0)
    assert not below.empty and 0.01 < below.worst_error < 0.05  # a thin cone: found along its ray


# ------------------------------------------------------------------------------------ gravity
def test_without_gravity_compensation_the_set_misses_the_set_point(vertical):
    cfg, res, rest = vertical["uncompensated"]
    assert res.gravity == "uncompensated" and not res.contains_set_point and res.set_point_margin > 1.0
    g = rest.terms(rest.q_ref, np.zeros(3))[2]
    assert np.any(np.abs(g) > rest.fs_pos)  # stiction cannot hold gravity at the set point
    # the derivation: at q_ref, (O) gives xh and the joint must hold h = uc + fhat - g, beyond its level
    xh = rest.xh_of(rest.q_ref)
    h = -rest.n2 * xh + rest.compensation(xh, -rest.n2 * xh) - g
    assert np.max(np.abs(h) - rest.fs_pos) == pytest.approx(res.set_point_margin, abs=1e-12)
    # the set is centred on the PD's rest point against gravity: N1 (x1* - q_ref) + g(x1*) = 0
    (x1s,) = [np.array(list(p.values())) for p in res.rest_points]
    assert np.max(np.abs(rest.n1 * (x1s - rest.q_ref) + rest.terms(x1s, np.zeros(3))[2])) < 1e-12
    assert not res.unique_rest_point and res.gravity_stiffness_margin < 0.0  # the search from many starts
    for k, j in enumerate(rest.names):
        assert res.error_min[j] < x1s[k] - rest.q_ref[k] < res.error_max[j]
        assert res.error_max[j] < 0.0  # the whole set on one side of the set point
    assert res.error_min["shoulder"] < -1.3


def test_with_a_tiny_gravity_stiction_holds_the_set_point(vertical):
    cfg, res, rest = vertical["tiny"]
    g = rest.terms(rest.q_ref, np.zeros(3))[2]
    assert np.all(np.abs(g) < 0.5 * rest.fs_pos)
    assert res.contains_set_point and res.set_point_margin < 0.0 and res.unique_rest_point
    for j in rest.names:
        assert res.error_min[j] < 0.0 < res.error_max[j]


def test_gravity_compensation_recentres_the_set(vertical):
    _, comp, rest = vertical["compensated"]
    _, uncomp, _ = vertical["uncompensated"]
    assert comp.gravity == "compensated" and comp.rest_points == [comp.q_ref] and comp.contains_set_point
    centre = {j: 0.5 * (comp.error_min[j] + comp.error_max[j]) for j in rest.names}
    shifted = {j: 0.5 * (uncomp.error_min[j] + uncomp.error_max[j]) for j in rest.names}
    width = {j: comp.error_max[j] - comp.error_min[j] for j in rest.names}
    width_g = {j: uncomp.error_max[j] - uncomp.error_min[j] for j in rest.names}
    assert max(abs(v) for v in centre.values()) < 0.02  # on the set point (the set is not symmetric)
    assert shifted["shoulder"] < -1.2 and shifted["elbow"] < -0.15  # 1.32 and 0.23 rad below it without
    # recentred, not shrunk: about as wide (the gravity's stiffness at the rest point narrows the shoulder's)
    assert width["shoulder"] > width_g["shoulder"] and 0.8 < width["wrist"] / width_g["wrist"] < 1.2


@pytest.mark.slow  # the arm's DOP853 kernels
def test_the_vertical_arm_without_compensation_rests_in_its_set(vertical):
    cfg, res, rest = vertical["uncompensated"]
    for x0 in ([0.8, -0.2, 0.0] + [0.0] * 6, [-1.0, 0.5, 0.0, 1.0] + [0.0] * 5):
        depth, margin = rests_inside(cfg, res, rest, x0)
        assert depth > 0.01


# ------------------------------------------------------------------------------------ refusals, API, CLI
@pytest.mark.parametrize("sets, match", [
    ({"friction": {"model": "smooth", "eps": 1e4, "Fs": 0.5429, "Fc": 0.3939, "vs": 0.0753, "b": 0.0809}},
     "no stiction"),
    ({"sampling": {"rate": 1000}}, "sampling"),
    ({"compensation.adapt": {}}, "adapt"),
])
def test_refused(sets, match):
    cfg = config.override(config.load(TWO_LINK), sets)
    with pytest.raises(UserError, match=match):
        ae.equilibrium_set(cfg)


def test_the_command_writes_the_set(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    res = fricobs.equilibrium_set(TWO_LINK, ELBOW_08, output="rest.h5")
    assert res.output == "rest.h5" and res.worst_joint == "elbow" and res.intervals is None
    assert res.error_max == res.analysis.error_max and res.map["points"] == ae.MAP_POINTS
    with h5py.File("rest.h5", "r") as f:
        assert f.attrs["kind"] == "rest_set"
        assert [j.decode() for j in f["extremes/joint"][()]] == ["shoulder", "elbow"]
        assert np.array_equal(f["extremes/error_max"][()], [res.error_max["shoulder"], res.error_max["elbow"]])
        assert f["map/inside"].shape == (ae.MAP_POINTS, ae.MAP_POINTS)
        assert f["map/inside"][()].tolist() == [[bool(v) for v in row] for row in res.map["inside"]]
    result = CliRunner().invoke(app, ["equilibrium-set", TWO_LINK, "--set", ELBOW_08[0], "--json"])
    assert result.exit_code == 0, result.stderr
    printed = json.loads(result.stdout)
    assert printed == {**res.to_dict(), "output": None}
    result = CliRunner().invoke(app, ["equilibrium-set", TWO_LINK, "--set", ELBOW_08[0]])
    assert result.exit_code == 0 and "Rest set of an arm" in result.stdout and "elbow" in result.stdout
    result = CliRunner().invoke(app, ["equilibrium-set", TWO_LINK, "--map", "observer.L=10:200:4", "--map",
                                      "controller.n1=0.05:1:4"])
    assert result.exit_code == 2 and "one-link loop" in result.stderr
