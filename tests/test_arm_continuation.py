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
def test_fold_curve_over_a_joint_gain_passes_through_the_branch_fold(two_link, tmp_path):
    cfg, res = two_link
    out = api.fold_curve(TWO_LINK, second="observer.joints.elbow.L", range="1100:1300", steps=1,
                         output=tmp_path / "fc.h5")  # fricobs continue --fold-curve, as the command calls it
    curve = out.analysis
    assert [row["observer.joints.elbow.L"] for row in out.to_dict()["fold_curve"]] == [1100.0, 1200.0, 1300.0]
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


@pytest.mark.slow
def test_the_fold_is_auto07ps(two_link):
    """The two-link arm's fold by AUTO-07p (bifpy, the arm's field and Jacobian called back from AUTO's Fortran;
    an optional peer, ``make bench-peers``): equilibrium to its Hopf point, then the cycles to the first fold.

    The cycles are small (0.2 mrad at the fold) against their change of period, so AUTO needs small steps
    (DS 1e-4, DSMAX 1e-3 in its norm): with the Table 5.2 bench's DSMAX 0.5 it jumps from the Hopf point to
    r = 1.000885 in two steps and flags a fold there whose second multiplier is 1.86, not 1."""
    pytest.importorskip("bifpy.auto")
    from bifpy import auto
    from bifpy.results import PointType

    cfg, res = two_link
    system = res.branch.system.with_value(0.99)
    n = system.n

    def func(state, par):
        return system.field(np.asarray(state[:n], float), float(par[0]))

    def jac(state, par):
        y, v = np.asarray(state[:n], float), float(par[0])
        dp = system.fd_step(v)
        dfdp = (system.field(y, v + dp) - system.field(y, v - dp)) / (2 * dp)
        return system.jacobian(y, v), np.column_stack([dfdp, np.zeros(n), np.zeros(n)])

    def stpnt(state, par, t):
        state[:n] = 0.0
        par[0] = 0.99

    base = dict(ndim=n, npar=12, ncol=4, iad=3, isp=2, ilp=1, itmx=9, itnw=7, nwtn=3, jac=1, iplt=0, epsl=1e-8,
                epsu=1e-8, epss=1e-8, a0=0.0, a1=1e300, mxbf=0, iid=2, ntst=128)
    eq = auto.run(func, stpnt, dict(base, ips=auto.IPS_EQUILIBRIUM, nmx=200, ds=1e-3, dsmin=1e-7, dsmax=5e-3,
                                    rl0=0.9, rl1=1.2), icu=[1], jac=jac, stop=["HB1"])
    hb = next(p for b in eq.branches for p in b.points if p.point_type == PointType.HOPF_BIFURCATION)
    down = auto.restart(func, dict(base, ips=auto.IPS_PERIODIC_ORBIT, nmx=3000, ds=-1e-4, dsmin=1e-8, dsmax=1e-3,
                                   rl0=0.9, rl1=1.2), hb, icu=[1, auto.PERIOD_INDEX],
                        isw=auto.ISW_HOPF_TO_PERIODIC_ORBIT, source_ips=auto.IPS_EQUILIBRIUM, jac=jac, stop=["LP1"])
    lp = next(p for b in down.branches for p in b.points if p.point_type == PointType.FOLD)
    # AUTO writes 11 significant digits
    assert float(hb.parameters[0]) == pytest.approx(res.hopf[0]["r"], abs=2e-9)
    assert float(lp.parameters[0]) == pytest.approx(res.folds[0]["r"], abs=2e-10)
    assert float(lp.periodic_orbit.period) == pytest.approx(res.folds[0]["period"], rel=1e-8)
    mu = np.sort(np.abs(np.asarray(lp.floquet_multipliers, complex)))[::-1]
    assert mu[0] == pytest.approx(1.0, abs=1e-2) and mu[1] == pytest.approx(1.0, abs=1e-2)  # a fold: two at 1
