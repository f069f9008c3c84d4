"""Arms of several joints (plant.kind: chain | urdf): the loop of docs/arms.md, 'The loop', against independent methods.

* a one-link chain is the thesis's link with J = I + m lc^2 (the same method and coordinates on both: the
  runs agree to rounding, measured 5e-15 to 5e-13; checked to 1e-10);
* a two-link arm against a plain field written from the section's equations with pinocchio's aba (the
  plant at x2 and the observer's model at xh: M^-1 (tau - c(x1, v) - g) is aba at velocity v), integrated by
  scipy's Radau: both at rtol 1e-11, compared to 1e-7 (a stiff atan layer, eps = 100: each run's error is about
  1e-9, measured difference 2e-9);
* e = 0 stays exactly 0 (error coordinates, r = 1): every row;
* the switch model's holding torque of a stuck joint against a numpy evaluation of its rule;
* energy of the unforced, frictionless arm under gravity, stepped by the compiled loop and integrator.
"""

from __future__ import annotations

import json
import sys

import h5py
import numpy as np
import pytest
import yaml

from fricobs import config, engine, experiment
from fricobs import params as P
from fricobs.errors import UserError
from fricobs.model import arm, rigid, robot

TWO_LINK = """
plant:
  kind: chain
  gravity: 9.81
  links:
    - {name: shoulder, m: 0.5, l: 0.30, lc: 0.15, I: 0.004}
    - {name: elbow, m: 0.3, l: 0.25, lc: 0.12, I: 0.0015}
friction: {model: smooth, eps: 100.0, Fs: 0.5429, Fc: 0.3939, vs: 0.0753, b: 0.0809, beta: 1}
controller: {n1: 2.0, n2: 0.3, gravity: true, q_ref: [0.5, -0.3], joints: {elbow: {n1: 0.4, n2: 0.04}}}
observer: {L: 80, joints: {elbow: {L: 150}}}
compensation: {r: 0.9}
simulation: {t_end: 3, x0: [1.0, 0.4, 0.0, 0.0, 0.1, -0.1], rtol: 1.0e-11, atol: 1.0e-13, output_dt: 0.5}
"""


def two_link(**overrides):
    return config.override(config.loads(TWO_LINK, "<two-link>"), overrides)


def one_link_chain(path, **overrides):
    """The config at ``path`` with its link as a one-link chain of the same inertia (I + m lc^2 = J)."""
    link = config.load(path)
    data = yaml.safe_load(open(path).read())
    data["plant"] = {"kind": "chain", "links": [{"m": 1.0, "l": 0.3, "lc": 0.1, "I": link.plant.J - 0.01}]}
    values = {"simulation.output_dt": 0.01, **overrides}
    return config.override(link, values), config.override(config.loads(yaml.safe_dump(data), "<chain>"), values)


@pytest.mark.parametrize("path, overrides", [
    ("configs/default.yaml", {}),  # switch model, figure 4.13
    ("configs/thesis/fig3.3.yaml", {"compensation.r": 0.99}),  # smooth model (r != 1: error coordinates on both)
])
@pytest.mark.parametrize("method", ["dop853", pytest.param("radau5", marks=pytest.mark.slow)])  # (compile time)
def test_one_link_chain_is_the_thesis_link(path, overrides, method):
    link, chain = one_link_chain(path, **overrides, **{"simulation.method": method, "simulation.rtol": 1e-12,
                                                      "simulation.atol": 1e-14})
    a, b = engine.simulate(link), engine.simulate(chain)
    assert b.layout.names == ("x1.j1", "x2.j1", "xh.j1")
    assert a.extra["internal_coordinates"] == b.extra["internal_coordinates"] == "error"
    assert np.array_equal(a.t, b.t)
    assert np.max(np.abs(a.x - b.x)) < 1e-10
    assert abs(a.stats["steps"] - b.stats["steps"]) <= 0.01 * a.stats["steps"] + 5


def pinocchio_chain(links, gravity):
    """The planar chain as a pinocchio model, built here from the description in docs/arms.md, 'The plant' (not by
    fricobs)."""
    pin = pytest.importorskip("pinocchio")
    model = pin.Model()
    model.gravity.linear = np.array([0.0, -gravity, 0.0])
    parent, offset = 0, 0.0
    for lk in links:
        placement = pin.SE3(np.eye(3), np.array([offset, 0.0, 0.0]))
        parent = model.addJoint(parent, pin.JointModelRZ(), placement, lk["name"])
        inertia = np.diag([0.0, lk["I"], lk["I"]])
        body = pin.Inertia(lk["m"], np.array([lk["lc"], 0.0, 0.0]), inertia)
        model.appendBodyToJoint(parent, body, pin.SE3.Identity())
        offset = lk["l"]
    return pin, model


def scipy_arm(cfg):
    """The arm loop of docs/arms.md, 'The loop', written out with pinocchio and numpy, integrated by scipy's Radau."""
    from scipy.integrate import solve_ivp

    plant = yaml.safe_load(cfg.to_yaml())["plant"]
    pin, model = pinocchio_chain(plant["links"], plant.get("gravity", 0.0))
    data = model.createData()
    n = len(plant["links"])
    joints = [cfg.joint(i) for i in range(n)]
    n1 = np.array([j.controller.n1 for j in joints])
    n2 = np.array([j.controller.n2 for j in joints])
    L = np.array([j.observer.L for j in joints])
    r = np.array([j.compensation.r for j in joints])
    b = np.array([j.friction.b for j in joints])
    q_ref = np.array(cfg.q_ref())
    fr = [j.friction for j in joints]

    def f(v):  # (3.1) per joint
        return np.array([2 / np.pi * (s.Fc + (s.Fs - s.Fc) * np.exp(-(abs(x) / s.vs) ** s.beta)) * np.arctan(s.eps * x)
                         for s, x in zip(fr, v, strict=True)])

    def rhs(t, y):
        x1, x2, xh = y[:n], y[n:2 * n], y[2 * n:]
        g = pin.computeGeneralizedGravity(model, data, x1).copy()
        fhat = r * f(xh)
        u = -n1 * (x1 - q_ref) - n2 * xh + fhat + g
        a = pin.aba(model, data, x1, x2, u - b * x2 - f(x2)).copy()
        xh_dot = L * (x2 - xh) + pin.aba(model, data, x1, xh, u - fhat - b * xh)
        return np.concatenate([x2, a, xh_dot])

    t_eval = np.arange(0.0, cfg.simulation.t_end + 1e-9, cfg.simulation.output_dt)
    sol = solve_ivp(rhs, (0.0, cfg.simulation.t_end), cfg.simulation.x0, method="Radau", t_eval=t_eval,
                    rtol=cfg.simulation.rtol, atol=cfg.simulation.atol)
    assert sol.success
    return sol.t, sol.y.T


def test_two_link_arm_equals_a_scipy_script_of_section_9():
    cfg = two_link()
    traj = engine.simulate(cfg)
    t, x = scipy_arm(cfg)
    assert np.allclose(traj.t, t, rtol=0, atol=1e-12)
    assert np.max(np.abs(traj.x - x)) < 1e-7
    # the run did something: the joints moved by tenths of a radian
    assert np.ptp(traj.x[:, 0]) > 0.1 and np.ptp(traj.x[:, 1]) > 0.1


def test_zero_observer_error_stays_exactly_zero():
    cfg = two_link(**{"compensation.r": 1.0, "simulation.x0": [1.0, 0.4, 0.2, -0.1, 0.2, -0.1],
                      "simulation.output_dt": 0.01})
    traj = engine.simulate(cfg)
    assert traj.extra["internal_coordinates"] == "error"
    assert np.all(traj.e == 0.0)
    assert np.ptp(traj.x[:, 2]) > 0.1  # the velocities moved; only their estimates' errors stayed 0
    # with e(0) != 0 it decays but is not identically 0
    other = engine.simulate(config.override(cfg, {"simulation.x0": [1.0, 0.4, 0.2, -0.1, 0.1, -0.1]}))
    assert np.any(other.e[1:] != 0.0)


SWITCH = TWO_LINK.replace("{model: smooth, eps: 100.0,", "{model: nonsmooth, treatment: switch, eta: 1.0e-6,")


def holding(cfg, y):
    """The rule of docs/arms.md ('how a stuck joint is held') for the switch model, in numpy with pinocchio's M, c
    and g: the stuck set, the friction and the accelerations at the state ``y`` ([x1, x2, xh])."""
    plant = yaml.safe_load(cfg.to_yaml())["plant"]
    pin, model = pinocchio_chain(plant["links"], plant["gravity"])
    data = model.createData()
    n = 2
    x1, x2, xh = y[:n], y[n:2 * n], y[2 * n:]
    M = pin.crba(model, data, x1)
    M = np.triu(M) + np.triu(M, 1).T
    c = pin.rnea(model, data, x1, x2, np.zeros(n)) - pin.computeGeneralizedGravity(model, data, x1)
    g = pin.computeGeneralizedGravity(model, data, x1).copy()
    joints = [cfg.joint(i) for i in range(n)]
    u = np.empty(n)
    for i, j in enumerate(joints):
        s = j.friction
        uc = -j.controller.n1 * (x1[i] - cfg.q_ref()[i]) - j.controller.n2 * xh[i]
        if abs(xh[i]) > s.eta:
            fc = (s.Fc + (s.Fs - s.Fc) * np.exp(-abs(xh[i]) / s.vs)) * np.sign(xh[i])
        else:
            fc = s.Fs * np.sign(uc)
        u[i] = uc + j.compensation.r * fc + g[i]
    tau = u - c - g
    b = np.array([j.friction.b for j in joints])
    Fs = np.array([j.friction.Fs for j in joints])
    f = np.zeros(n)
    stuck = np.abs(x2) <= np.array([j.friction.eta for j in joints])
    for i in range(n):
        if not stuck[i]:
            s = joints[i].friction
            f[i] = (s.Fc + (s.Fs - s.Fc) * np.exp(-abs(x2[i]) / s.vs)) * np.sign(x2[i])
    while True:
        F = ~stuck
        a_f = np.linalg.solve(M[np.ix_(F, F)], (tau - b * x2 - f)[F]) if F.any() else np.zeros(0)
        h = tau - M[:, F] @ a_f
        over = stuck & (np.abs(h) > Fs)
        f[stuck] = h[stuck]
        if not over.any():
            break
        f[over] = Fs[over] * np.sign(h[over])
        stuck &= ~over
    return stuck, f, np.linalg.solve(M, tau - b * x2 - f)


@pytest.mark.parametrize("y, expect_stuck", [
    ([0.7, -0.2, 0.3, 0.0, 0.29, 0.0], [False, True]),  # the elbow in its band, the shoulder slipping
    ([0.52, -0.29, 0.0, 0.0, 0.0, 0.0], [True, True]),  # both at rest near the set point: both held
    ([1.5, -0.3, 0.0, 0.0, 0.0, 0.0], [False, True]),  # the shoulder's holding torque exceeds Fs: released
    ([0.7, 1.6, 0.3, 2e-7, 0.29, 0.0], [False, False]),  # the elbow far off its set point: released in its band
])
def test_switch_model_holds_a_stuck_joint_by_the_rule(y, expect_stuck):
    pytest.importorskip("pinocchio")
    cfg = config.loads(SWITCH, "<switch>")
    a = robot.build(cfg, arm.ESTIMATE)
    y = np.array(y, float)
    stuck, f, acc = holding(cfg, y)
    assert list(stuck) == expect_stuck
    tq = robot.torques(np.zeros(1), y[None, :], a)
    assert list(tq["stuck"][0] > 0) == expect_stuck
    assert np.allclose(tq["friction"][0], f, rtol=1e-12, atol=1e-13)
    out = np.empty(6)
    arm.field(0.0, y, a.pa, a.model, out)
    assert np.allclose(out[2:4], acc, rtol=1e-10, atol=1e-12)
    for i in np.nonzero(stuck)[0]:  # a held joint: within its level, and only viscous drag in its band
        assert abs(f[i]) <= cfg.joint(i).friction.Fs
        assert abs(out[2 + i]) < 1e-4 * max(abs(out[2]), abs(out[3]), 1.0)


def test_energy_of_the_unforced_arm_is_conserved():
    """Gains, friction and compensation 0 (a record with eps = 0: (3.1) vanishes), gravity on: the compiled
    loop and integrator keep the rigid-body energy to the tolerance."""
    links = [{"name": f"j{i}", "m": m, "l": l, "lc": l / 2, "I": m * l * l / 12}
             for i, (m, l) in enumerate([(1.0, 0.4), (0.6, 0.3), (0.3, 0.2)])]
    chain = rigid.planar(links, 9.81)
    rec = P.make(J=1.0, n1=0.0, n2=0.0, L=10.0, r=0.0, positive=(0.1, 0.05, 0.1, 0.0, 1.0), eps=0.0)
    pa = arm.pack(np.tile(rec, (3, 1)), np.zeros(3), rigid.pack(chain))
    m = arm.model(arm.ESTIMATE, P.SMOOTH, 3, False, False)
    y0 = np.array([0.3, -0.5, 0.8, 1.0, -2.0, 0.5, 0.0, 0.0, 0.0])
    ts, ys = np.empty(256), np.empty((256, 9))
    stats = np.zeros(16, np.int64)
    out = engine.integrator("dop853")(y0, 0.0, 2.0, 0.0, pa, m, 0.0, 1e-12, 1e-12, 10**6, 0.05, 0.0, None, None, ts,
                                      ys, 0, stats, np.zeros(1), 0.0)
    rows = out.ys[:out.nout]
    energies = [rigid.energy(chain_desc := rigid.pack(chain), r[:3], r[3:6]) for r in rows]
    assert chain_desc is not None
    assert len(rows) > 30
    assert np.ptp(energies) < 1e-9 * max(abs(e) for e in energies)


# ------------------------------------------------------------------ config


@pytest.mark.parametrize("override, message", [
    ("observer.joints.wrist.L=3", "observer.joints.wrist: no joint 'wrist' in the arm (its joints: shoulder, elbow)"),
    ("controller.joints.elbow.gravity=true", "controller.joints.elbow.gravity: gravity has no per-joint meaning"),
    ("friction.joints.elbow.model=nonsmooth", "friction.joints.elbow.model: model has no per-joint meaning"),
    ("simulation.x0=[1, 2]", "simulation.x0: expected six numbers [x1.shoulder, x1.elbow, x2.shoulder"),
    ("observer.joints.elbow.L=-1", "observer.joints.elbow.L: Input should be greater than 0"),
    ("controller.q_ref=[1, 2, 3]", "controller.q_ref: expected one number for every joint or two numbers"),
    ("friction.treatment=event", None),
    ("controller.ni=0.1", "controller.ni: integral action is modelled for the one-link loop only"),
    ("sampling={rate: 1000, observer: zoh}", "sampling.observer: an arm's observer model is nonlinear"),
])
def test_bad_arm_configs_are_refused_by_name(override, message):
    with pytest.raises(UserError) as err:
        config.loads(TWO_LINK, "<two-link>", [override])
    if message is not None:
        assert message in str(err.value)


def test_per_joint_keys_reach_their_joints():
    cfg = config.loads(TWO_LINK, "<two-link>", ["observer.joints.elbow.L=120", "friction.joints.shoulder.Fs=0.6"])
    assert [cfg.joint(i).observer.L for i in range(2)] == [80.0, 120.0]
    assert [cfg.joint(i).friction.Fs for i in range(2)] == [0.6, 0.5429]
    assert [cfg.joint(i).controller.n1 for i in range(2)] == [2.0, 0.4]
    recs = robot.records(cfg)
    assert recs[1, P.L] == 120.0 and recs[0, P.POS + P.FS] == 0.6 and recs[0, P.NEG + P.FS] == 0.6


def test_arm_keys_on_the_link_are_refused():
    with pytest.raises(UserError, match="apply to an arm"):
        config.load("configs/default.yaml", ["observer.joints.j1.L=3"])
    with pytest.raises(UserError, match="links do not apply to kind: link"):
        config.load("configs/default.yaml", ["plant.links=[]"])


def test_urdf_without_pinocchio_says_how_to_install(monkeypatch):
    monkeypatch.setitem(sys.modules, "pinocchio", None)
    config._URDF_NAMES.clear()
    with pytest.raises(UserError, match=r"pip install 'fricobs\[urdf\]'"):
        config.load("configs/arm/pan-tilt-slide.yaml")


# ------------------------------------------------------------------ commands


def test_simulate_writes_the_arm_file(tmp_path):
    out = tmp_path / "arm.h5"
    cfg = two_link(**{"simulation.output_dt": 0.01})
    run = experiment.run(cfg)
    from fricobs import results

    results.write_simulation(out, run.trajectory, cfg, run.summary, "test")
    with h5py.File(out) as f:
        assert f.attrs["kind"] == "arm"
        assert json.loads(f["trajectory/x"].attrs["states"]) == list(run.trajectory.states)
        assert f["trajectory/e"].shape == (len(run.trajectory.t), 2)
        assert f["trajectory/u"].shape == (len(run.trajectory.t), 2)
        joints = json.loads(f["summary"].attrs["joints"])
    assert set(joints) == {"shoulder", "elbow"}
    js = run.as_json(str(out))
    assert len(js["final_state"]) == 6 and len(js["final_error"]) == 2
    from fricobs import plots

    for kind in ("joints", "joint-phase", "arm"):
        plots.plot(out, kind=kind, output=tmp_path / f"{kind}.png")
        assert (tmp_path / f"{kind}.png").stat().st_size > 10_000


# ------------------------------------------------------------------ sampled-data arms


@pytest.mark.slow  # compiles the one-link sampled loop and the arm's (a minute cold); make test-slow runs it
@pytest.mark.parametrize("extra, tol", [
    ({"friction.model": "smooth", "friction.eps": 1000.0, "friction.treatment": None, "friction.eta": None,
      "sampling.noise": 1e-5, "sampling.delay": 1, "sampling.u_max": 0.8}, 1e-12),  # the same arithmetic
    ({}, 1e-7),  # switch model: rounding flips band decisions (measured 4e-9 over 5000 samples)
])
def test_sampled_one_link_chain_is_the_euler_loop(extra, tol):
    link, chain = one_link_chain("configs/default.yaml", **{"simulation.output_dt": None, "simulation.t_end": 5.0,
                                                            "sampling.rate": 1000.0, **extra})
    link = config.override(link, {"sampling.observer": "euler"})
    a, b = engine.simulate(link), engine.simulate(chain)
    assert chain.sampling.observer == "euler"  # the default for arms
    assert a.samples["x"].shape == b.samples["x"].shape == (5001, 3)
    assert np.max(np.abs(a.samples["x"] - b.samples["x"])) < tol
    assert np.max(np.abs(a.samples["u"] - b.samples["u"].ravel())) < 100 * tol


@pytest.mark.slow  # long: make test-slow (CI runs it), so that make test stays within 5 minutes
def test_sampled_arm_equals_a_scipy_loop_over_the_samples():
    """The sample recursion written out in numpy with pinocchio, the arm between samples by scipy's DOP853."""
    from scipy.integrate import solve_ivp

    cfg = two_link(**{"sampling.rate": 200.0, "sampling.quantization": 1e-4, "simulation.t_end": 1.0,
                      "simulation.output_dt": None, "simulation.rtol": 1e-11, "simulation.atol": 1e-13})
    traj = engine.simulate(cfg)
    plant = yaml.safe_load(cfg.to_yaml())["plant"]
    pin, model = pinocchio_chain(plant["links"], plant["gravity"])
    data = model.createData()
    n, h = 2, 1.0 / 200.0
    joints = [cfg.joint(i) for i in range(n)]
    par = {k: np.array([getattr(getattr(j, s), k) for j in joints]) for s, k in
           (("controller", "n1"), ("controller", "n2"), ("observer", "L"), ("compensation", "r"), ("friction", "b"))}
    q_ref = np.array(cfg.q_ref())
    fr = [j.friction for j in joints]

    def f(v):
        return np.array([2 / np.pi * (s.Fc + (s.Fs - s.Fc) * np.exp(-abs(x) / s.vs)) * np.arctan(s.eps * x)
                         for s, x in zip(fr, v, strict=True)])

    x = np.array(cfg.simulation.x0[:2 * n])
    z = np.array(cfg.simulation.x0[2 * n:]) - par["L"] * (1e-4 * np.rint(x[:n] / 1e-4))
    rows = []
    for k in range(201):
        y = 1e-4 * np.rint(x[:n] / 1e-4)
        xh = z + par["L"] * y
        g = pin.computeGeneralizedGravity(model, data, y).copy()
        uc = -par["n1"] * (y - q_ref) - par["n2"] * xh
        u = uc + par["r"] * f(xh) + g
        rows.append(np.concatenate([x, xh]))
        if k == 200:
            break
        def between(t, s, u=u):
            return np.concatenate([s[n:], pin.aba(model, data, s[:n], s[n:], u - par["b"] * s[n:] - f(s[n:]))])

        sol = solve_ivp(between, (0.0, h), x, method="DOP853", rtol=1e-12, atol=1e-14)
        x = sol.y[:, -1]
        z = z + h * (-par["L"] * xh + pin.aba(model, data, y, xh, uc + g - par["b"] * xh))
    ref = np.array(rows)
    assert np.max(np.abs(traj.samples["x"] - ref)) < 1e-8
    assert np.ptp(ref[:, 0]) > 0.05


def test_sampled_arm_writes_its_samples(tmp_path):
    cfg = config.loads(SWITCH, "<switch>", ["sampling.rate=500", "simulation.t_end=2", "simulation.output_dt=",
                                           "sampling.quantization=3.835e-5"])
    run = experiment.run(cfg)
    from fricobs import results

    out = results.write_simulation(tmp_path / "s.h5", run.trajectory, cfg, run.summary, "test")
    with h5py.File(out) as f:
        assert f["samples/x"].shape == (1001, 6) and f["samples/u"].shape == (1001, 2)
        assert json.loads(f["samples/x"].attrs["states"]) == list(run.trajectory.states)
        assert np.allclose(f["samples/t"][:], np.arange(1001) / 500, rtol=0, atol=1e-15)
    with pytest.raises(UserError, match="no exact zero-order-hold"):
        config.loads(SWITCH, "<switch>", ["sampling.rate=500", "sampling.observer=zoh"])


def test_output_size_counts_every_joint():
    cfg = two_link(**{"simulation.output_dt": 1e-5, "simulation.max_output_mb": 50.0})
    size = (3.0 / 1e-5 + 2.0) * (8 * (1 + 9 * 2) + 2) / 1e6  # rows of t, x (6), 6 per-joint columns (2), mode
    with pytest.raises(UserError, match=rf"about {size:.4g} MB"):
        engine.check_output_size(config.override(cfg, {"simulation.max_output_mb": 10.0}))
    row, _ = engine.bytes_per_row(cfg)
    assert row == 8 * (1 + 9 * 2) + 2
    assert engine.bytes_per_row(config.load("configs/default.yaml")) == (engine.BYTES_PER_ROW, engine.BYTES_PER_SAMPLE)
