#!/usr/bin/env python
"""Arms of several joints (docs/arms.md, 'The loop') against a plain pinocchio + ``scipy.integrate.solve_ivp`` script.

Two cases, each a fricobs config and the same closed loop written as a robotics user would write it: pinocchio
for the dynamics (``aba`` for the plant at ``x2`` and for the observer's model at ``xh``,
``computeGeneralizedGravity`` for the gravity compensation, ``crba`` and ``nonLinearEffects`` for the switch
model's stuck joints), the friction laws in numpy per joint, ``solve_ivp`` with the algorithm fricobs picks:

* ``two-link``: configs/arm/two-link.yaml, a planar two-link arm (the peer builds it as a pinocchio model
  joint by joint), the switch model (4.50) at both joints; fricobs ``auto`` = dop853, scipy ``DOP853``;
* ``six-axis``: configs/arm/six-axis.yaml, the six-joint URDF arm under gravity with gravity compensation
  and smooth friction (3.1); fricobs ``auto`` = radau5, scipy ``Radau`` (both with a finite-difference
  Jacobian).

The peer's loop, over the joints (``diag`` of per-joint values)::

    M x2' = u - c(x1, x2) - g - B x2 - f(x2)
    xh'   = L (x2 - xh) + M^-1 (u - r fc - c(x1, xh) - g - B_obs xh)
    u     = uc + r fc + g (controller.gravity),   uc = -N1 (x1 - q_ref) - N2 xh

both sides at the config's rtol and atol. A second peer is the same script with the observer error
``e = x2 - xh`` as a state (the loop's error equation, as fricobs integrates it by default): with ``r = 1`` and
``e(0) = 0`` the exact solution keeps ``e = 0``, an invariant set that is unstable in both configs where the
joints creep on the Stribeck curve's falling part, so the loop as written loses it to rounding and cannot reach
fricobs's accuracy at any tolerance; the report shows both, fricobs in ``[x1, x2, xh]`` (``coordinates:
estimate``) too, fricobs with ``xh(0)`` shifted by 1e-14 and the growth rate of the observer error's
linearization there (:func:`observer_stability`). Accuracy: the state ``[x1, x2, xh]`` at the check times of an
output grid (``simulation.output_dt`` on the fricobs side, ``t_eval`` on the scipy side), against fricobs at
rtol 1e-13 with the other integrator family (and the same family at 1e-13, whose distance to the first says how
good the reference is). A peer run more than :data:`MATCH` times less accurate than fricobs is repeated with
its tolerances tightened by factors of 10 (at most :data:`TIGHTEN` times; fricobs likewise if it is the less
accurate side), each run timed. Time: fricobs ``wall_s`` (the integration), best of 3 after a warm-up; the whole
``fricobs simulate CFG -o OUT.h5 --json`` as a process (warm compile cache); scipy: the ``solve_ivp`` call, best
of 2, and the whole peer script as a process. Before the runs, the peer's model is checked against fricobs's at
states on and off the trajectory (mass matrix, gravity torques, both right-hand sides).

Then the cost of one right-hand side against the number of joints: planar chains of 1 to 7 links under gravity
(generated configs, ``plant.kind: chain``), fricobs's integration time per right-hand-side evaluation beside
pinocchio's ``aba`` per call (``timeit``) on the same chains, and the one-link loop of configs/default.yaml.

``python bench/arm.py [--output bench/RESULTS-arm.md] [--quick]`` (``--quick``: shorter ``t_end`` on both sides
and fewer repeats, for a check of the script; the full run takes about 8 minutes, most of it the as-written
peer on the six-axis arm).

The peer's functions (:func:`peer_model` to :func:`peer_solve`) import nothing of fricobs: the peer script run
as a process imports this file for them (as bench/further.py's imports further_problem.py), and the fricobs side
is imported inside the functions that need it.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import tempfile
import time
import timeit
from pathlib import Path

import numpy as np
import pinocchio
from scipy.integrate import solve_ivp

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
FRICOBS = ROOT / ".venv" / "bin" / "fricobs"

CASES = {
    "two-link": {
        "config": "configs/arm/two-link.yaml", "scipy": "DOP853", "reference": "radau5", "check_dt": 1.0,
        "quick_t_end": 4.0,
    },
    "six-axis": {
        "config": "configs/arm/six-axis.yaml", "scipy": "Radau", "reference": "dop853", "check_dt": 0.5,
        "quick_t_end": 1.0, "t_end": 5.0,  # of the config's 20 s (the peer as written takes minutes a run)
    },
}
REF_RTOL, REF_ATOL = 1e-13, 1e-15
MATCH = 10.0  # "equal accuracy": errors within this factor (as bench/further.py), else the worse side is tightened
TIGHTEN = 2  # at most this many tightenings by 10 of a side's rtol and atol
SHIFT = 1e-14  # the sensitivity run: xh(0) shifted by this (rad/s)
TWO_OVER_PI = 2.0 / math.pi


# ---------------------------------------------------------------------------------------------------------------
# the peer: plain pinocchio, numpy and solve_ivp (nothing of fricobs)


def peer_model(spec: dict) -> pinocchio.Model:
    """The pinocchio model of the arm: the URDF as pinocchio reads it, or a planar chain built joint by joint
    (joint 1 at the origin, joint i + 1 at the end of link i, every axis along z, link i's centre of mass
    ``lc`` along its x axis, a slender rod's inertia ``diag(0, I, I)`` about it; gravity along -y)."""
    plant = spec["plant"]
    if "urdf" in plant:
        model = pinocchio.buildModelFromUrdf(plant["urdf"])
        model.gravity = pinocchio.Motion(np.array([0.0, 0.0, -plant["gravity"]]), np.zeros(3))
        return model
    model = pinocchio.Model()
    parent, offset = 0, 0.0
    for link in plant["links"]:
        placement = pinocchio.SE3(np.eye(3), np.array([offset, 0.0, 0.0]))
        parent = model.addJoint(parent, pinocchio.JointModelRZ(), placement, link["name"])
        body = pinocchio.Inertia(link["m"], np.array([link["lc"], 0.0, 0.0]), np.diag([0.0, link["I"], link["I"]]))
        model.appendBodyToJoint(parent, body, pinocchio.SE3.Identity())
        offset = link["l"]
    model.gravity = pinocchio.Motion(np.array([0.0, -plant["gravity"], 0.0]), np.zeros(3))
    return model


def peer_configuration(model: pinocchio.Model):
    """``q -> pinocchio's configuration``: a continuous joint's configuration is ``(cos, sin)`` of its angle."""
    nq = [model.nqs[j] for j in range(1, model.njoints)]
    iq = [model.idx_qs[j] for j in range(1, model.njoints)]
    if all(k == 1 for k in nq):
        return lambda q: q
    unbounded = [k for k in range(len(nq)) if nq[k] == 2]
    bounded = [k for k in range(len(nq)) if nq[k] == 1]
    iq_b = np.array([iq[k] for k in bounded], dtype=int)
    iq_u = np.array([iq[k] for k in unbounded], dtype=int)
    bounded = np.array(bounded, dtype=int)
    unbounded = np.array(unbounded, dtype=int)

    def configuration(q):
        qp = np.empty(model.nq)
        qp[iq_b] = q[bounded]
        qp[iq_u] = np.cos(q[unbounded])
        qp[iq_u + 1] = np.sin(q[unbounded])
        return qp

    return configuration


def peer_rhs(spec: dict, coords: str = "xh"):
    """``(fun, model, data, configuration)``: the closed loop's right-hand side for ``solve_ivp`` on the state
    ``[x1 (n), x2 (n), xh (n)]`` (``coords`` ``"xh"``, as the loop is written) or ``[x1, x2, e]`` (``"e"``, the
    observer error ``e = x2 - xh``: ``e' = -L e + M^-1 (c(x1, xh) - c(x1, x2) + (B_obs - B) x2 - B_obs e + d)``,
    ``d = r fc - f``, the loop's error equation)."""
    model = peer_model(spec)
    data = model.createData()
    configuration = peer_configuration(model)
    joints = spec["joints"]
    names = [str(model.names[j]) for j in range(1, model.njoints)]
    if names != [j["name"] for j in joints]:
        raise ValueError(f"the script assumes the model's joint order, {names}")
    n = len(joints)
    Fs, Fc, vs, b, beta, eps, eta, n1, n2, L, b_obs, r = (
        np.array([j[k] for j in joints], dtype=float)
        for k in ("Fs", "Fc", "vs", "b", "beta", "eps", "eta", "n1", "n2", "L", "b_obs", "r"))
    q_ref = np.array(spec["q_ref"], dtype=float)
    smooth = spec["law"] == "smooth"
    gravity_comp = spec["gravity_compensation"]

    def stribeck(v):
        return Fc + (Fs - Fc) * np.exp(-((np.abs(v) / vs) ** beta))

    def smooth_friction(v):  # (3.1)
        return TWO_OVER_PI * stribeck(v) * np.arctan(eps * v)

    def switch_friction(qp, v, u):
        """(4.50) per joint: slip friction outside the band |v| <= eta; a joint in it is held by the torque that
        keeps its acceleration zero given the moving joints, or released at its static level."""
        slip = np.abs(v) > eta
        f = np.where(slip, stribeck(v) * np.sign(v), 0.0)
        if slip.all():
            return f
        M = pinocchio.crba(model, data, qp)
        M = np.triu(M) + np.triu(M, 1).T
        tau = u - pinocchio.nonLinearEffects(model, data, qp, v)
        moving = slip.copy()
        while True:
            F, S = np.flatnonzero(moving), np.flatnonzero(~moving)
            if S.size == 0:
                return f
            a_F = np.linalg.solve(M[np.ix_(F, F)], tau[F] - b[F] * v[F] - f[F]) if F.size else np.zeros(0)
            h = tau[S] - M[np.ix_(S, F)] @ a_F
            released = np.abs(h) > Fs[S]
            f[S] = np.where(released, Fs[S] * np.sign(h), h)
            if not released.any():
                return f
            moving[S[released]] = True

    def torques(qp, q, v, vh):
        """``(fc, u, f)``: the compensation at the estimate, the torque on the plant, the plant's friction."""
        uc = -n1 * (q - q_ref) - n2 * vh
        if smooth:
            fc = smooth_friction(vh)
        else:  # (4.52)
            fc = np.where(np.abs(vh) > eta, stribeck(vh) * np.sign(vh), Fs * np.sign(uc))
        u = uc + r * fc
        if gravity_comp:
            u = u + pinocchio.computeGeneralizedGravity(model, data, qp)
        f = smooth_friction(v) if smooth else switch_friction(qp, v, u)
        return fc, u, f

    def fun(t, y):  # [x1, x2, xh]
        q, v, vh = y[:n], y[n:2 * n], y[2 * n:]
        qp = configuration(q)
        fc, u, f = torques(qp, q, v, vh)
        a = pinocchio.aba(model, data, qp, v, u - b * v - f).copy()
        ah = pinocchio.aba(model, data, qp, vh, u - r * fc - b_obs * vh)
        return np.concatenate((v, a, L * (v - vh) + ah))

    def fun_error(t, y):  # [x1, x2, e], e = x2 - xh
        q, v, e = y[:n], y[n:2 * n], y[2 * n:]
        vh = v - e
        qp = configuration(q)
        fc, u, f = torques(qp, q, v, vh)
        a = pinocchio.aba(model, data, qp, v, u - b * v - f).copy()
        M = pinocchio.crba(model, data, qp)
        M = np.triu(M) + np.triu(M, 1).T
        dc = pinocchio.nonLinearEffects(model, data, qp, vh).copy() - pinocchio.nonLinearEffects(model, data, qp, v)
        de = -L * e + np.linalg.solve(M, dc + (b_obs - b) * v - b_obs * e + (r * fc - f))
        return np.concatenate((v, a, de))

    return (fun if coords == "xh" else fun_error), model, data, configuration


def peer_solve(spec: dict, method: str, rtol: float, atol: float, coords: str = "xh"):
    """``(solve_ivp's solution, its states in the layout [x1, x2, xh] at the check times spec['t_eval'])``."""
    fun = peer_rhs(spec, coords)[0]
    n = len(spec["joints"])
    x0 = np.array(spec["x0"], dtype=float)
    if coords == "e":
        x0[2 * n:] = x0[n:2 * n] - x0[2 * n:]
    sol = solve_ivp(fun, (0.0, spec["t_end"]), x0, method=method, rtol=rtol, atol=atol, t_eval=spec["t_eval"])
    x = sol.y.T.copy()
    if coords == "e":
        x[:, 2 * n:] = x[:, n:2 * n] - x[:, 2 * n:]
    return sol, x


SCRIPT = '''
import sys
sys.path.insert(0, {here!r})
from arm import peer_solve
spec = {spec!r}
sol, x = peer_solve(spec, {method!r}, rtol={rtol!r}, atol={atol!r}, coords={coords!r})
print(sol.status, sol.nfev, x[-1].tolist())
'''


# ---------------------------------------------------------------------------------------------------------------
# the fricobs side


def load(path: str, overrides: dict):
    from fricobs import config

    return config.load(ROOT / path, [f"{k}={v}" for k, v in overrides.items()])


def peer_spec(cfg, t_eval) -> dict:
    """The plain numbers of ``cfg``'s arm that a user writes into the peer script (per joint: the joint's own
    sections, :meth:`fricobs.config.Config.joint`)."""
    from fricobs.config import urdf_path

    plant = cfg.plant
    if plant.kind == "urdf":
        spec_plant = {"urdf": str(urdf_path(plant.file, cfg.source).resolve()),
                      "gravity": 9.81 if plant.gravity is None else float(plant.gravity)}
    else:
        spec_plant = {"links": [{"name": name, "m": lk.m, "l": lk.l, "lc": lk.lc, "I": lk.I}
                                for name, lk in zip(cfg.joint_names, plant.links, strict=True)],
                      "gravity": float(plant.gravity or 0.0)}
    joints = []
    for i, name in enumerate(cfg.joint_names):
        jc = cfg.joint(i)
        pos, neg = jc.friction.sides()
        if pos.as_tuple() != neg.as_tuple() or jc.compensation.model is not None:
            raise ValueError("the peer writes symmetric friction compensated with its own model")
        joints.append({"name": name, "Fs": pos.Fs, "Fc": pos.Fc, "vs": pos.vs, "b": pos.b, "beta": pos.beta,
                       "eps": jc.friction.eps or 0.0, "eta": jc.friction.eta or 0.0, "n1": jc.controller.n1,
                       "n2": jc.controller.n2, "L": jc.observer.L, "b_obs": jc.observer_b(), "r": jc.compensation.r})
    sim = cfg.simulation
    n = len(joints)
    x0 = [float(v) for v in sim.x0] if sim.x0 else [0.0] * (3 * n)
    return {"plant": spec_plant, "joints": joints, "q_ref": cfg.q_ref(),
            "law": "smooth" if cfg.friction.model == "smooth" else "switch",
            "gravity_compensation": bool(cfg.controller.gravity), "x0": x0, "t_end": float(sim.t_end),
            "t_eval": [float(t) for t in t_eval]}


def check_model(cfg, spec: dict, states) -> dict:
    """The peer's model against fricobs's at ``states`` (rows in the layout ``[x1, x2, xh]``): the mass matrix
    (``rigid.mass_matrix`` against pinocchio's ``crba``), the gravity torques and the whole right-hand side
    (``arm.field`` against the peer's two ``fun``: the derivative of ``[x1, x2, xh]`` and of ``[x1, x2, e]``). Max
    differences over the states relative to the largest entry of the peer's value over them."""
    from fricobs.model import arm, rigid, robot

    fun, model, data, configuration = peer_rhs(spec)
    fun_e = peer_rhs(spec, "e")[0]
    a = robot.build(cfg)
    if a.coords != arm.ERROR:
        raise ValueError("the check expects fricobs in error coordinates (the default)")
    desc = rigid.pack(robot.chain(cfg))
    n = a.n
    M, c1, c2, g = np.empty((n, n)), np.empty(n), np.empty(n), np.empty(n)
    out = np.empty(3 * n)
    diff = {k: [] for k in ("M", "g", "xh", "e")}
    size = {k: [] for k in diff}
    for x in states:
        x = np.asarray(x, dtype=float)
        q = x[:n]
        rigid.mass_matrix(desc, q, M)
        Mp = pinocchio.crba(model, data, configuration(q))
        Mp = np.triu(Mp) + np.triu(Mp, 1).T
        rigid.arm_terms(desc, q, q * 0.0, q * 0.0, M, c1, c2, g)
        gp = pinocchio.computeGeneralizedGravity(model, data, configuration(q))
        y = robot.to_kernel(x, n, a.coords)  # [x1, x2, e]
        arm.field(0.0, y, a.pa, a.model, out)
        mine_xh = out.copy()
        mine_xh[2 * n:] = out[n:2 * n] - out[2 * n:]  # xh' = x2' - e'
        for k, mine, peer in (("M", M, Mp), ("g", g, gp), ("xh", mine_xh, fun(0.0, x)), ("e", out, fun_e(0.0, y))):
            diff[k].append(np.abs(np.ravel(mine) - np.ravel(peer)))
            size[k].append(float(np.abs(peer).max()))
    res = {"states": len(states)}
    for k in diff:
        d = np.array(diff[k])
        res[k] = float(d.max() / max(max(size[k]), 1e-300))
        if k in ("xh", "e"):
            j = int(np.unravel_index(int(d.argmax()), d.shape)[1])
            res[k + "_worst"] = f"{('x1', 'x2', k)[j // n]}[{cfg.joint_names[j % n]}]'"
    return res


def run_fricobs(cfg, repeats: int):
    """``(best wall_s, trajectory)`` after a warm-up run (compilation)."""
    from fricobs import engine

    engine.simulate(cfg, detail=False)
    best, tr = math.inf, None
    for _ in range(repeats):
        tr = engine.simulate(cfg, detail=False)
        best = min(best, tr.wall_s)
    return best, tr


def run_scipy(spec: dict, method: str, rtol: float, atol: float, coords: str, repeats: int):
    """``(best seconds of the solve_ivp call, solution, states in the layout at the check times)``; a failed run
    (``sol.status`` -1) is timed once."""
    best, sol, x = math.inf, None, None
    for _ in range(repeats):
        t0 = time.perf_counter()
        sol, x = peer_solve(spec, method, rtol, atol, coords)
        best = min(best, time.perf_counter() - t0)
        if sol.status != 0:
            break
    return best, sol, x


def grid_error(t, x, t_ref, x_ref, names) -> tuple[float, str]:
    """Max |x - x_ref| over the common check times and the states, and where it is."""
    idx = [int(np.argmin(np.abs(t_ref - s))) for s in t]
    if max(abs(t_ref[i] - s) for i, s in zip(idx, t, strict=True)) > 1e-9:
        raise ValueError("the check times differ")
    d = np.abs(np.asarray(x) - x_ref[idx])
    r, k = np.unravel_index(int(np.argmax(d)), d.shape)
    n = len(names)
    return float(d[r, k]), f"{('x1', 'x2', 'xh')[k // n]}[{names[k % n]}] at t = {t[r]:g}"


def fricobs_command(case: dict, overrides: dict) -> float:
    """Seconds of the whole ``fricobs simulate CFG -o OUT.h5 --json`` as a process (after one run that warms the
    compile cache), with ``overrides`` as ``--set`` options."""
    sets = [a for k, v in overrides.items() for a in ("--set", f"{k}={v}")]
    with tempfile.TemporaryDirectory() as d:
        cmd = [str(FRICOBS), "simulate", str(ROOT / case["config"]), "-o", str(Path(d) / "out.h5"), "--json", *sets]
        subprocess.run(cmd, check=True, capture_output=True, cwd=ROOT)
        t0 = time.perf_counter()
        done = subprocess.run(cmd, check=True, capture_output=True, cwd=ROOT, text=True)
        seconds = time.perf_counter() - t0
    json.loads(done.stdout)
    return seconds


def peer_script(spec: dict, method: str, rtol: float, atol: float, coords: str) -> float:
    """Seconds of the whole peer script as a process (Python start, imports, the model, ``solve_ivp``)."""
    with tempfile.TemporaryDirectory() as d:
        script = Path(d) / "user_script.py"
        script.write_text(SCRIPT.format(here=str(HERE), spec=spec, method=method, rtol=rtol, atol=atol, coords=coords))
        t0 = time.perf_counter()
        subprocess.run([sys.executable, str(script)], check=True, capture_output=True)
        return time.perf_counter() - t0


def observer_stability(spec: dict) -> dict:
    """The observer error's linearization at ``e = 0`` where the joints creep (``|x2| << vs``), at the set point:
    ``e' = -(L + M^-1 (B_obs - S)) e`` with ``S_i = eta_beta (Fs - Fc)_i / vs_i``, the steepest fall of joint i's
    Stribeck curve (3.13). Returns its largest growth rate (1/s; > 0: ``e = 0`` unstable there) and per joint
    ``(name, L, L_c)``, ``L_c`` the one-link critical gain (3.13) with the joint's effective inertia
    ``1 / (M(q_ref)^-1)_ii``, which ignores the coupling of the joints' errors through ``M^-1``."""
    from fricobs.analysis.critical_gain import critical_gain_side, eta_beta

    _, model, data, configuration = peer_rhs(spec)
    M = pinocchio.crba(model, data, configuration(np.array(spec["q_ref"], dtype=float)))
    Minv = np.linalg.inv(np.triu(M) + np.triu(M, 1).T)
    joints = spec["joints"]
    slope = np.array([eta_beta(j["beta"]) * (j["Fs"] - j["Fc"]) / j["vs"] for j in joints])
    A = -(np.diag([j["L"] for j in joints]) + Minv @ np.diag([j["b_obs"] for j in joints] - slope))
    gains = [(j["name"], j["L"], critical_gain_side(j["Fs"], j["Fc"], j["vs"], j["beta"], 1.0 / Minv[i, i],
                                                     j["b_obs"])) for i, j in enumerate(joints)]
    return {"growth": float(np.linalg.eigvals(A).real.max()), "gains": gains}


def band_states(x, n: int, rng) -> list:
    """States near ``x`` with one or every joint at rest (``x2_i = 0``, the switch model's band)."""
    out = []
    for k in range(n + 1):
        y = np.array(x, dtype=float) + rng.normal(scale=0.1, size=3 * n)
        if k < n:
            y[n + k] = 0.0
        else:
            y[n:2 * n] = 0.0
        out.append(y)
    return out


def bench_case(key: str, quick: bool, repeats_fr: int, repeats_sp: int) -> dict:
    """One case: fricobs and the peer at the config's tolerances (and tightened where one side is much less
    accurate), the reference, the model check, the sensitivity run and the two commands."""
    from fricobs import engine

    case = CASES[key]
    over = {"simulation.output_dt": case["check_dt"]}
    if "t_end" in case:
        over["simulation.t_end"] = case["t_end"]
    if quick:
        over["simulation.t_end"] = case["quick_t_end"]
    cfg = load(case["config"], over)
    names, n = cfg.joint_names, len(cfg.joint_names)
    sim = cfg.simulation
    t_fr, tr = run_fricobs(cfg, repeats_fr)
    expected = {"DOP853": "dop853", "Radau": "radau5"}[case["scipy"]]
    if tr.method != expected:
        raise RuntimeError(f"{key}: fricobs picked {tr.method}, the case expects {expected}")

    def tight(method):
        return dict(over, **{"simulation.method": method, "simulation.rtol": REF_RTOL, "simulation.atol": REF_ATOL})

    ref = engine.simulate(load(case["config"], tight(case["reference"])), detail=False)
    ref_same = engine.simulate(load(case["config"], tight(tr.method)), detail=False)
    spread = grid_error(ref_same.t, ref_same.x, ref.t, ref.x, names)
    spec = peer_spec(cfg, ref.t)
    rng = np.random.default_rng(1)
    states = [tr.x[i] for i in np.linspace(0, len(tr.x) - 1, min(len(tr.x), 11)).astype(int)]
    states += band_states(tr.x[len(tr.x) // 2], n, rng)
    check = check_model(cfg, spec, states)

    def fricobs_row(label, rtol, atol, t_int, traj):
        st = traj.stats
        return {"side": label, "method": traj.method, "coords": "[x1, x2, e]" if traj.coordinates == "error"
                else "[x1, x2, xh]", "rtol": rtol, "atol": atol, "steps": st["steps"], "rhs": st["rhs_evals"],
                "jac": st["jacobian_evals"], "t": t_int, "err": grid_error(traj.t, traj.x, ref.t, ref.x, names)}

    rows = [fricobs_row("fricobs", sim.rtol, sim.atol, t_fr, tr)]
    peers = {"xh": "scipy peer, the loop as written", "e": "scipy peer, observer error as a state"}
    for coords, label in peers.items():
        rtol, atol = sim.rtol, sim.atol
        for k in range(TIGHTEN + 1):
            t_sp, sol, x = run_scipy(spec, case["scipy"], rtol, atol, coords, repeats_sp)
            rows.append({"side": label + (" (tightened)" if k else ""), "method": case["scipy"],
                         "coords": "[x1, x2, xh]" if coords == "xh" else "[x1, x2, e]", "rtol": rtol, "atol": atol,
                         "steps": None, "rhs": sol.nfev, "jac": sol.njev, "t": t_sp, "peer": coords,
                         "err": grid_error(sol.t, x, ref.t, ref.x, names) if sol.status == 0
                         else (math.nan, f"failed: {sol.message}")})
            print(f"  {key}: {rows[-1]['side']}, rtol {rtol:g}: {t_sp:.3g} s, error {rows[-1]['err'][0]:.2g} "
                  f"({rows[-1]['err'][1]})", flush=True)
            if (sol.status != 0 or rows[-1]["err"][0] <= MATCH * max(rows[0]["err"][0], 1e-13)
                    or rtol / 10.0 < 1e-13):
                break
            rtol, atol = rtol / 10.0, atol / 10.0
    # fricobs much less accurate than the best peer run at the config's tolerances: tighten fricobs likewise
    best_peer = min((r["err"][0] for r in rows[1:] if r["rtol"] == sim.rtol and math.isfinite(r["err"][0])),
                    default=math.inf)
    rtol, atol = sim.rtol, sim.atol
    while rows[0]["err"][0] > MATCH * max(best_peer, 1e-13) and rtol / 10.0 >= 1e-13 and len(rows) < 12:
        rtol, atol = rtol / 10.0, atol / 10.0
        t_f2, tr2 = run_fricobs(load(case["config"], dict(over, **{"simulation.rtol": rtol,
                                                                    "simulation.atol": atol})), repeats_fr)
        rows.insert(1, fricobs_row("fricobs (tightened)", rtol, atol, t_f2, tr2))
    # fricobs in the layout's own coordinates [x1, x2, xh] (simulation.coordinates: estimate), as the peer as written
    t_est, tr_est = run_fricobs(load(case["config"], dict(over, **{"simulation.coordinates": "estimate"})), repeats_fr)
    rows.insert(1 + sum(r["side"] == "fricobs (tightened)" for r in rows),
                fricobs_row("fricobs, coordinates: estimate", sim.rtol, sim.atol, t_est, tr_est))
    # the sensitivity of the exact solution to the observer's start: xh(0) shifted by SHIFT
    x0 = np.array(spec["x0"], dtype=float)
    x0[2 * n:] -= SHIFT
    shifted = engine.simulate(load(case["config"], dict(over, **{"simulation.x0": "[" + ", ".join(
        repr(float(v)) for v in x0) + "]"})), detail=False)
    sensitivity = grid_error(shifted.t, shifted.x, tr.t, tr.x, names)
    commands = {"fricobs": fricobs_command(case, over)}
    for coords in peers:
        commands[coords] = peer_script(spec, case["scipy"], sim.rtol, sim.atol, coords)
    return {"key": key, "case": case, "cfg": cfg, "t_end": sim.t_end, "rows": rows, "ref": ref, "spread": spread,
            "check": check, "sensitivity": sensitivity, "commands": commands, "stability": observer_stability(spec),
            "overrides": over, "n": n}


# ---------------------------------------------------------------------------------------------------------------
# cost of one right-hand side against the number of joints

CHAIN_T_END = 2.0


def chain_yaml(n: int, law: str, t_end: float = CHAIN_T_END) -> str:
    """A planar chain of ``n`` links in a vertical plane (gravity 9.81, gravity compensation), each link 0.85 times
    as long and 0.9 times as heavy as the one before, Table 2.1's friction (smooth or the switch model) at every
    joint; the set points alternate in sign."""
    links = ", ".join(f"{{m: {0.9 ** i:.6g}, l: {0.4 * 0.85 ** i:.6g}, lc: {0.2 * 0.85 ** i:.6g}, "
                      f"I: {0.9 ** i * (0.4 * 0.85 ** i) ** 2 / 12:.6g}}}" for i in range(n))
    friction = "{model: nonsmooth, treatment: switch, eta: 1.0e-9" if law == "switch" else "{model: smooth, eps: 1.0e3"
    tol = "rtol: 1.0e-10, atol: 1.0e-12" if law == "switch" else "rtol: 1.0e-8, atol: 1.0e-10"
    q_ref = [round(0.5 * (-1) ** i / (i + 1), 4) for i in range(n)]
    return f"""plant: {{kind: chain, gravity: 9.81, links: [{links}]}}
friction: {friction}, Fs: 0.5429, Fc: 0.3939, vs: 0.0753, b: 0.0809, beta: 1}}
controller: {{n1: 4.0, n2: 0.3, gravity: true, q_ref: {q_ref}}}
observer: {{L: 300}}
compensation: {{r: 1.0}}
simulation: {{t_end: {t_end}, {tol}}}
"""


def per_call(fn, number: int, repeat: int = 5) -> float:
    """Seconds per call of ``fn()``, best of ``repeat`` batches of ``number`` calls."""
    return min(timeit.repeat(fn, number=number, repeat=repeat)) / number


def step_cost(rounds: int, number: int) -> tuple[list[dict], dict]:
    """Per chain length: fricobs's integration time per right-hand side (switch model, dop853; smooth model,
    radau5, per field call with the Jacobian's), pinocchio's ``aba`` per call and the peer's ``fun`` per call; and
    the one-link loop of configs/default.yaml. Each is the best of ``rounds`` rounds that go through every chain
    in turn (so that a burst of other load on the machine hits one round, not one chain)."""
    from fricobs import config, engine

    cases = []
    for n in range(1, 8):
        item = {"n": n, "cfg": {}}
        for law in ("switch", "smooth"):
            cfg = config.loads(chain_yaml(n, law), f"chain-{n}-{law}.yaml")
            tr = engine.simulate(cfg, detail=False)  # warm-up (compilation)
            st = tr.stats
            item["cfg"][law] = cfg
            item[law] = {"method": tr.method, "steps": st["steps"], "rhs": st["rhs_evals"], "wall": math.inf,
                         "calls": st["rhs_evals"] + 2 * 3 * n * st["jacobian_evals"]}  # arm.jacobian: central
            if law == "switch":
                spec = peer_spec(cfg, [CHAIN_T_END])
                state = np.array(tr.x[len(tr.x) // 2])
        fun, model, data, _ = peer_rhs(spec)
        q, v, tau = state[:n], state[n:2 * n], np.linspace(-1.0, 1.0, n)
        item["aba"] = lambda model=model, data=data, q=q, v=v, tau=tau: pinocchio.aba(model, data, q, v, tau)
        item["peer"] = lambda fun=fun, state=state: fun(0.0, state)
        item["aba_us"] = item["peer_us"] = math.inf
        cases.append(item)
    default = config.load(ROOT / "configs" / "default.yaml")
    engine.simulate(default, detail=False)
    one_best, one_tr = math.inf, None
    for _ in range(rounds):
        for item in cases:
            for law in ("switch", "smooth"):
                tr = engine.simulate(item["cfg"][law], detail=False)
                item[law]["wall"] = min(item[law]["wall"], tr.wall_s)
            item["aba_us"] = min(item["aba_us"], per_call(item["aba"], number, repeat=1) * 1e6)
            item["peer_us"] = min(item["peer_us"], per_call(item["peer"], max(number // 20, 50), repeat=1) * 1e6)
        one_tr = engine.simulate(default, detail=False)
        one_best = min(one_best, one_tr.wall_s)
    rows = []
    for item in cases:
        row = {"n": item["n"], "aba_us": item["aba_us"], "peer_us": item["peer_us"]}
        for law in ("switch", "smooth"):
            row[law] = dict(item[law], us=item[law]["wall"] / item[law]["calls"] * 1e6)
        rows.append(row)
        print(f"  chain {row['n']}: fricobs {row['switch']['us']:.3g} us/rhs (switch), {row['smooth']['us']:.3g} "
              f"(smooth), aba {row['aba_us']:.3g} us, peer rhs {row['peer_us']:.3g} us", flush=True)
    st = one_tr.stats
    one = {"method": one_tr.method, "steps": st["steps"], "rhs": st["rhs_evals"], "wall": one_best,
           "us": one_best / st["rhs_evals"] * 1e6}
    return rows, one


# ---------------------------------------------------------------------------------------------------------------
# the report


def case_lines(res: dict) -> tuple[list[str], list[str]]:
    """The rows of the cases' table and the notes under it."""
    rows, key = res["rows"], res["key"]
    fr = rows[0]
    lines, notes = [], []
    for r in rows:
        jac = f" + {r['jac']} J" if r["jac"] else ""
        ratio = "" if r["side"].startswith("fricobs") else f"{r['t'] / fr['t']:.0f}x"
        steps = "" if r["steps"] is None else str(r["steps"])
        lines.append(f"| {key} | {r['side']} | {r['method']} | {r['coords']} | {r['rtol']:g} / {r['atol']:g} | "
                     f"{steps} | {r['rhs']}{jac} | {r['t']:.4g} | {ratio} | "
                     + (f"{r['err'][0]:.2g}" if math.isfinite(r["err"][0]) else "-") + f" | {r['err'][1]} |")
    ref, spread = res["ref"], res["spread"]
    c = res["check"]
    notes.append(f"* {key}: reference fricobs {ref.method} at rtol {REF_RTOL:g}, atol {REF_ATOL:g} "
                 f"({ref.stats['steps']} steps); the same at {rows[0]['method']} differs from it by "
                 f"{spread[0]:.2g} (the reference's own accuracy). Model check, fricobs against the peer at "
                 f"{c['states']} states (along the run, and off it with joints at rest), max difference relative to "
                 f"the largest value: M(q) {c['M']:.1g}, g(q) {c['g']:.1g}, the right-hand side {c['xh']:.1g} "
                 f"(state [x1, x2, xh]; worst {c['xh_worst']}) and {c['e']:.1g} ([x1, x2, e]; worst {c['e_worst']}).")
    sens = res["sensitivity"]
    stab = res["stability"]
    weak = [f"{name} (L = {L:g} < {Lc:.0f})" for name, L, Lc in stab["gains"] if L < Lc]
    notes.append(f"* {key}: fricobs with xh(0) shifted by {SHIFT:g} rad/s moves by up to {sens[0]:.2g} "
                 f"({sens[1]}). The observer error's linearization at e = 0 where the joints creep (|x2| << vs, "
                 f"the Stribeck curve's steepest fall), at q_ref: largest growth rate {stab['growth']:+.0f}/s"
                 + (" (e = 0 unstable)" if stab["growth"] > 0 else "") + "; joints below the one-link critical "
                 "gain (3.13) with their effective inertia 1/(M(q_ref)^-1)_ii: " + (", ".join(weak) if weak else
                                                                                    "none") + ".")
    return lines, notes


def verdict(res: dict) -> tuple[str, float | None]:
    """The goal (>= 100x the plain script of the same algorithm at equal accuracy) for one case."""
    rows = res["rows"]
    fr = rows[0]
    matched = [r for r in rows[1:] if "peer" in r and r["err"][0] <= MATCH * max(fr["err"][0], 1e-13)
               and fr["err"][0] <= MATCH * max(r["err"][0], 1e-13)]
    if not matched:
        return "no scipy run reached fricobs's accuracy", None
    best = min(matched, key=lambda r: r["t"])
    ratio = best["t"] / fr["t"]
    return (f"{ratio:.0f}x at equal accuracy ({best['side']}, rtol {best['rtol']:g}): "
            + ("met" if ratio >= 100.0 else "**not met**")), ratio


def cost_lines(rows: list[dict], one: dict) -> list[str]:
    lines = ["| joints | fricobs switch (dop853): steps / rhs evals | fricobs [us per rhs] | fricobs smooth (radau5): "
             "field calls | fricobs [us per call] | pinocchio aba [us per call] | fricobs switch / aba | "
             "peer rhs [us per call] | peer / fricobs |", "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        sw, sm = r["switch"], r["smooth"]
        lines.append(f"| {r['n']} | {sw['steps']} / {sw['rhs']} | {sw['us']:.3g} | {sm['calls']} | {sm['us']:.3g} | "
                     f"{r['aba_us']:.3g} | {sw['us'] / r['aba_us']:.2f} | {r['peer_us']:.3g} | "
                     f"{r['peer_us'] / sw['us']:.0f}x |")
    lines.append(f"| 1 (configs/default.yaml, the thesis's one-link loop) | {one['steps']} / {one['rhs']} | "
                 f"{one['us']:.3g} ({one['method']}) | | | | | | |")
    return lines


def summary(results: list[dict], cost: list[dict], one: dict) -> str:
    """The paragraph on what the numbers say, from the measured values."""
    parts = []
    checks = max(max(r["check"][k] for k in ("M", "g", "xh", "e")) for r in results)
    peer_e = {r["key"]: next(x for x in r["rows"] if x.get("peer") == "e" and x["rtol"] == r["rows"][0]["rtol"])
              for r in results}
    parts.append(f"The peer computes the same loop as fricobs: M(q), g(q) and the right-hand side agree to "
                 f"{checks:.0e} (relative) at states on and off the runs, and the peer with the observer error as a "
                 "state follows fricobs's trajectory to " + " and ".join(
                     f"{peer_e[r['key']]['err'][0]:.1g} ({r['key']}; fricobs {r['rows'][0]['err'][0]:.1g})"
                     for r in results) + " at the configs' tolerances, in " + " and ".join(
                     f"{peer_e[r['key']]['rhs']} against {r['rows'][0]['rhs']} right-hand sides" for r in results)
                 + ".")
    ratios = [(r["key"], verdict(r)[1]) for r in results]
    met = all(x is not None and x >= 100.0 for _, x in ratios)
    parts.append("At that equal accuracy fricobs integrates " + " and ".join(
        f"{x:.0f}x ({k})" if x is not None else f"- ({k})" for k, x in ratios) + " faster than the plain script "
        "with the same algorithm: the goal of 100x is " + ("met." if met else "not met in every case: " + ", ".join(
            f"{k} {'met' if x is not None and x >= 100.0 else 'not met'}" for k, x in ratios) + "."))
    sw = [r["switch"]["us"] for r in cost]
    ratio_aba = [r["switch"]["us"] / r["aba_us"] for r in cost]
    peer = [r["peer_us"] / r["switch"]["us"] for r in cost]
    grow, grow_aba = sw[-1] / sw[0], cost[-1]["aba_us"] / cost[0]["aba_us"]

    def per_rhs(r, row):  # seconds per field call inside the integration (Jacobian calls included)
        n = r["n"]
        if row.get("peer"):
            return row["t"] / (row["rhs"] + (3 * n + 1) * row["jac"])
        return row["t"] / (row["rhs"] + 6 * n * row["jac"])

    inside = " and ".join(f"{r['key']} {per_rhs(r, r['rows'][0]) * 1e6:.2g} against "
                          f"{per_rhs(r, peer_e[r['key']]) * 1e6:.0f}" for r in results)
    trend = math.exp(6.0 * np.polyfit(np.arange(1, 8), np.log(ratio_aba), 1)[0])
    scaling = ("the cost grows no faster than the rigid-body algorithm's" if trend <= 1.25
               else "the cost grows faster than aba's")
    parts.append(
        f"Per right-hand side fricobs costs {sw[0]:.2g} to {sw[-1]:.2g} us from 1 to 7 joints ({grow:.1f}x; aba "
        f"{grow_aba:.1f}x), {min(ratio_aba):.2g} to {max(ratio_aba):.2g} times one pinocchio `aba` called from "
        f"Python; a straight-line fit of the logarithm of that ratio changes it by {trend:.2f}x from 1 to 7 joints: "
        f"{scaling} (each entry from runs of a few ms on a shared machine: expect 20-30% noise). The peer's Python "
        f"`fun` costs {min(peer):.0f} to {max(peer):.0f}x fricobs's right-hand side; inside the two integrations a "
        f"right-hand side (with the Jacobians' calls) takes {inside} us (fricobs against the peer), which adds "
        "solve_ivp's own work per step (and Radau's linear algebra, the switch model's stuck-joint solve in Python). "
        f"An arm of one joint costs {cost[0]['switch']['us'] / one['us']:.0f}x the specialised one-link loop per "
        f"right-hand side ({one['us']:.2g} us).")
    xh = {r["key"]: [x for x in r["rows"] if x.get("peer") == "xh"] for r in results}
    est = {r["key"]: next(x for x in r["rows"] if x["side"] == "fricobs, coordinates: estimate") for r in results}
    def as_written(r):
        best = min(x["err"][0] for x in xh[r["key"]] if math.isfinite(x["err"][0]))
        return (f"{r['key']}: {best:.2g} at best over rtol {xh[r['key']][0]['rtol']:g} to "
                f"{xh[r['key']][-1]['rtol']:g}, the growth rate of e at q_ref {r['stability']['growth']:+.0f}/s, "
                f"fricobs itself moving by {r['sensitivity'][0]:.2g} when xh(0) is shifted by {SHIFT:g}")

    unstable = [r for r in results if r["stability"]["growth"] > 0.0]
    if unstable:
        parts.append("The loop as written, with xh as a state, is no usable peer for " + ", ".join(
            r["key"] for r in unstable) + ": " + "; ".join(as_written(r) for r in unstable) + ". With r = 1 and "
            "e(0) = 0 the exact solution keeps e = x2 - xh = 0, but that invariant set is unstable where the joints "
            "creep on the Stribeck curve's falling part, so rounding-level differences of x2 and xh grow to the "
            "errors of the table whatever the tolerance; fricobs integrates e itself and keeps it exactly 0 (in "
            "[x1, x2, xh], `coordinates: estimate`, its error is " + " and ".join(
                f"{est[k]['err'][0]:.2g} with {est[k]['method']} ({k})" for k in est) + ").")
    stable = [r for r in results if r["stability"]["growth"] <= 0.0]
    if stable:
        parts.append("The loop as written, with xh as a state, is a usable peer for " + ", ".join(
            r["key"] for r in stable) + ": " + "; ".join(as_written(r) for r in stable) + ". Their observer gains "
            "are above the arm's bound (fricobs critical-gain), so e = 0 is stable near rest and rounding-level "
            "differences of x2 and xh decay; with gains below it (the configs of an earlier run) the same script "
            "lost e = 0 to rounding and could not reach fricobs's accuracy at any tolerance, while fricobs, "
            "integrating e itself, keeps e = 0 exactly.")
    c = [(r["key"], r["commands"]) for r in results]
    parts.append("For the whole command fricobs's start-up (imports, compile-cache load, HDF5 output) dominates: "
                 + " and ".join(f"{k} {x['fricobs']:.2g} s against the observer-error script's {x['e']:.2g} s "
                                f"({x['e'] / x['fricobs']:.1f}x)" for k, x in c) + ".")
    return " ".join(parts)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--output", type=Path, help="write the Markdown report here")
    ap.add_argument("--quick", action="store_true", help="shorter t_end on both sides and fewer repeats")
    args = ap.parse_args(argv)
    sys.path.insert(0, str(HERE))
    from machine import machine

    info = machine()
    repeats_fr, repeats_sp = (2, 1) if args.quick else (3, 2)
    results = []
    for key in CASES:
        print(f"case {key}", flush=True)
        results.append(bench_case(key, args.quick, repeats_fr, repeats_sp))
    print("cost per right-hand side", flush=True)
    cost, one = step_cost(rounds=3 if args.quick else 7, number=2000 if args.quick else 10000)

    command = "python bench/arm.py" + (f" --output {args.output}" if args.output else "") + \
        (" --quick" if args.quick else "")
    load = info.get("load")
    lines = ["# Arms of several joints against a plain pinocchio + solve_ivp script", "",
             f"`{command}`, {time.strftime('%Y-%m-%d %H:%M')}.", "",
             f"Machine: {info['cpu']}, {info['cores']} cores"
             + (f", 1-minute load average {load[0]:.2f} at the start and {os.getloadavg()[0]:.2f} at the end"
                if load else "")
             + f"; Python {info['python']}, numpy {info['numpy']}, scipy {info['scipy']}, numba {info['numba']}, "
             f"pinocchio {pinocchio.__version__}, fricobs {info['fricobs']} ({info['fricobs_path']}, git "
             f"{info.get('head', '?')}" + (f", uncommitted in src/: {info['src_dirty']}" if info.get("src_dirty")
                                          else "") + ").", ""]
    quick = " (--quick: t_end shortened on both sides, fewer repeats)" if args.quick else ""
    lines += [f"## The two arms{quick}", "",
              "Both sides integrate the same closed loop (docs/arms.md, 'The loop') from the same config at its "
              "rtol and atol, with the same algorithm (fricobs `method: auto`; scipy the same family, its "
              "finite-difference Jacobian for Radau as fricobs's radau5). fricobs: `wall_s` (the integration), best of "
              f"{repeats_fr} after a warm-up. scipy: the `solve_ivp` call, best of {repeats_sp}. Errors: max |x - "
              "x_ref| over the states [x1, x2, xh] at the check times of the output grid (`simulation.output_dt` / "
              "`t_eval`). Two peers: the loop as written, with the estimate xh as a state, and the same script with "
              "the observer error e = x2 - xh as a state (e' = -L e + M^-1 (c(x1, xh) - c(x1, x2) + (B_obs - B) x2 - "
              "B_obs e + r fc - f), one `aba` for the plant, `crba` and two `nonLinearEffects` for e'). A peer "
              f"run more than {MATCH:g}x less accurate than fricobs is repeated with rtol and atol tightened by 10 "
              f"(at most {TIGHTEN} times).", "",
              "| case | side | method | state | rtol / atol | steps | rhs evals (+ Jacobians) | integration [s] | "
              "scipy / fricobs | max error | where |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    notes, verdicts, cmd_lines = [], [], []
    for res in results:
        rows, more = case_lines(res)
        lines += rows
        notes += more
        text, _ = verdict(res)
        verdicts.append(f"* {res['key']} (t_end {res['t_end']:g} s): {text}.")
        c = res["commands"]
        cmd_lines.append(f"| {res['key']} | {c['fricobs']:.3g} | {c['xh']:.3g} | {c['xh'] / c['fricobs']:.1f}x | "
                         f"{c['e']:.3g} | {c['e'] / c['fricobs']:.1f}x |")
    sets = ", ".join(f"`--set {k}={v}`" for k, v in results[0]["overrides"].items())
    lines += ["", *notes, "", "Goal (>= 100x for the integration at equal accuracy):", "", *verdicts, "",
              "Whole commands, each a process (warm compile cache): `fricobs simulate CFG -o OUT.h5 --json` with "
              f"the output grid of the table ({sets} and the like), and the peer script (Python start, imports, "
              "the pinocchio model, `solve_ivp` on the same grid) at the config's tolerances.", "",
              "| case | fricobs simulate [s] | peer script, as written [s] | ratio | peer script, observer error [s] | "
              "ratio |", "|---|---|---|---|---|---|", *cmd_lines, "",
              "## Cost of one right-hand side against the number of joints", "",
              "Planar chains of 1 to 7 links in a vertical plane (gravity, gravity compensation, t_end "
              f"{CHAIN_T_END:g} s; bench/arm.py `chain_yaml`). fricobs: `wall_s` / evaluations, best of "
              f"{3 if args.quick else 7} rounds through all the chains after a warm-up: the switch model with "
              "dop853 (rtol 1e-10) per right-hand side; the smooth model with radau5 (rtol 1e-8) per field call, "
              "counting the 6n calls of each finite-difference Jacobian, with its LU decompositions in the time. "
              "pinocchio `aba` (one forward dynamics; fricobs's field needs the plant's and the observer's, from one "
              "mass matrix and two Newton-Euler passes) and the peer's `fun` (the loop as written): `timeit` from "
              "Python, at a state of the fricobs run, the Python call included, best of the same rounds.", "",
              *cost_lines(cost, one), "",
              "## What the numbers say", "", summary(results, cost, one), ""]
    text = "\n".join(lines) + "\n"
    if args.output:
        args.output.write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
