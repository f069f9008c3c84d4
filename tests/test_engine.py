"""Oracle tests of the compiled engine (issue: simulation engine)."""

import json
import os
import subprocess
import sys

import h5py
import numpy as np
import pytest
from scipy.linalg import expm
from scipy.optimize import brentq

import oracles
from conftest import FIG413_YAML
from fricobs import config, engine, modes
from fricobs import params as P
from fricobs.errors import UserError
from fricobs.integrate import common as C
from fricobs.integrate import dopri5, events, radau5
from fricobs.model import friction as fr
from fricobs.model import kernels
from fricobs.model import loop as system

BASE = FIG413_YAML
EVENT = ["friction.treatment=event", "friction.eta=null"]
SMOOTH = ["friction.model=smooth", "friction.treatment=null", "friction.eta=null"]


def run(*sets):
    return engine.simulate(config.loads(BASE, "test.yaml", list(sets)))


# ------------------------------------------------------ kernels, linear part

LINEAR = P.make(J=0.026, n1=0.4, n2=0.02, L=5.0, r=1.0, positive=(0.0, 0.0, 1.0, 0.0809, 1.0), eps=1.0)


def kernel_run(kernel, y0, t_end, dt_out=0.0, ev=(), signs=()):
    stats = np.zeros(C.NSTATS, np.int64)
    ts, ys = np.empty(8), np.empty((8, 3))
    ts[0], ys[0] = 0.0, y0
    model = kernels.loop_model(system.ERROR, LINEAR[P.MODEL])
    # without events and grid the engine's own specialisation (None, None)
    kinds, signs_ = (np.array(ev, np.int64), np.array(signs, float)) if len(ev) else (None, None)
    out = kernel(np.asarray(y0, float), 0.0, t_end, 0.0, P.frozen(LINEAR), model, 0.0, 1e-10, 1e-12, 10**6,
                 dt_out or None, 0.0, kinds, signs_, ts, ys, 1, stats, np.zeros(1), 0.0)
    status, t, y, h, n, ts, ys, k = out
    return status, t, y, ts[:n], ys[:n], k, stats


@pytest.mark.parametrize("kernel", [dopri5.integrate, radau5.integrate], ids=["dopri5", "radau5"])
@pytest.mark.parametrize("dt_out", [0.0, 0.01])
def test_steps_and_dense_output_match_closed_form(kernel, dt_out):
    """Friction off, the loop is linear: x(t) = expm(A t) x0, at steps and on the dense-output grid."""
    A = system.jacobian_matrix([0, 0, 0], LINEAR, "error")
    y0 = np.array([0.1, 0.2, 0.05])
    status, t, y, ts, ys, _, stats = kernel_run(kernel, y0, 10.0, dt_out)
    assert status == C.DONE and t == 10.0
    exact = np.array([expm(A * s) @ y0 for s in ts])
    assert np.max(np.abs(ys - exact)) < 2e-11
    if dt_out:
        assert np.allclose(ts[1:], 0.01 * np.arange(1, len(ts)), atol=1e-12)
    assert stats[C.STEPS] > 10 and stats[C.RHS] > stats[C.STEPS]


@pytest.mark.parametrize("kernel", [dopri5.integrate, radau5.integrate], ids=["dopri5", "radau5"])
@pytest.mark.parametrize("kind,weights", [(events.X2, (0, 1, 0)), (events.XH, (0, 1, -1))], ids=["x2", "xh"])
def test_event_located_on_dense_output(kernel, kind, weights):
    A = system.jacobian_matrix([0, 0, 0], LINEAR, "error")
    y0 = np.array([0.1, 0.2, 0.05])

    def comp(s):
        return float(np.dot(weights, expm(A * s) @ y0))

    # first sign change of the component on a fine grid (stepped by one matrix exponential), then brentq on the
    # closed form
    grid = np.linspace(0, 10, 20001)
    step = expm(A * (grid[1] - grid[0]))
    ys = np.empty((grid.size, 3))
    ys[0] = y0
    for k in range(1, grid.size):
        ys[k] = step @ ys[k - 1]
    vals = ys @ np.asarray(weights, float)
    i = np.nonzero(np.sign(vals[1:]) != np.sign(vals[0]))[0][0]
    t_true = brentq(comp, grid[i], grid[i + 1], xtol=1e-15)
    status, t, y, *_ = kernel_run(kernel, y0, 10.0, ev=[kind], signs=[np.sign(vals[0])])
    assert status == C.EVENT
    assert t == pytest.approx(t_true, abs=1e-9)


# --------------------------------------------------------- two integrators


def test_radau_and_dopri5_agree_on_a_mildly_stiff_smooth_case():
    sets = SMOOTH + ["friction.eps=100", "compensation.r=0.95", "simulation.x0=[0.3, 0.1, 0.0]",
                     "simulation.t_end=5"]
    a = run(*sets, "simulation.method=dopri5")
    b = run(*sets, "simulation.method=radau5")
    assert a.method == "dopri5" and b.method == "radau5"
    assert np.allclose(a.x[-1], b.x[-1], rtol=0, atol=1e-7)


def test_log_error_coordinates_follow_e_far_below_machine_precision():
    """Fig. 3.3 (eps = 1e3, L = 5): |e| reaches ~1e-35000 by t = 10; two integrators agree on log10|e|."""
    sets = SMOOTH + ["friction.eps=1000", "observer.L=5", "simulation.x0=[-0.055, 0.25, 0.2465]",
                     "simulation.t_end=10", "simulation.rtol=1e-11", "simulation.atol=1e-11"]
    a = run(*sets)
    b = run(*sets, "simulation.method=radau5")
    c = run(*sets, "simulation.method=dopri5")
    assert a.solver["internal_coordinates"] == "log-error" and a.method == "dop853"
    assert a.log10_abs_e[-1] < -1000
    assert a.log10_abs_e[-1] == pytest.approx(b.log10_abs_e[-1], rel=1e-6)
    assert c.log10_abs_e[-1] == pytest.approx(b.log10_abs_e[-1], rel=1e-6)
    assert np.allclose(a.x[-1], b.x[-1], atol=1e-7)
    assert np.all(np.sign(a.e[a.e != 0]) == np.sign(a.e[0]))


def test_fig36_error_coordinates_never_cross_zero():
    """Fig. 3.6 (eps = 1e6, L = 35): the thesis's solution crossed e = 0; in error coordinates it cannot."""
    sets = SMOOTH + ["friction.eps=1e6", "observer.L=35", "simulation.x0=[0.092, 0.073, 0.030]",
                     "simulation.rtol=1e-12", "simulation.atol=1e-12"]
    tr = run(*sets)
    sign = np.sign(0.073 - 0.030)
    assert np.all(tr.e * sign >= 0.0)
    assert np.all(np.diff(tr.log10_abs_e) < 1e3)  # no jumps: w is integrated, not recomputed
    # the thesis strategy in estimate coordinates does cross (rounding) and needs restarts
    est = run(*sets, "simulation.coordinates=estimate")
    assert est.restarts > 0


# -------------------------------------------------------- switch vs exact


@pytest.mark.parametrize("x0", ["[1.0, 0.0, 0.0]", "[0.5, 0.0, 0.0]", "[-0.8, 0.3, 0.0]"])
def test_switch_and_exact_treatment_end_at_the_same_rest_position(x0):
    sets = ["compensation.r=0.9", "observer.L=73.5", f"simulation.x0={x0}"]
    sw = run(*sets)
    ex = run(*sets, *EVENT)
    assert ex.method == "dopri5+stick"
    assert abs(ex.x[-1, 1]) == 0.0  # exact stick: x2 is exactly zero
    assert sw.x[-1, 0] == pytest.approx(ex.x[-1, 0], abs=1e-6)
    assert sw.x[-1, 2] == pytest.approx(ex.x[-1, 2], abs=1e-6)


@pytest.mark.parametrize("treatment", [[], EVENT, SMOOTH + ["friction.eps=1e4"]], ids=["switch", "event", "smooth"])
def test_zero_error_stays_exactly_zero(treatment):
    """x2(0) = xh(0): e = 0 for all time (r = 1, invariant plane, sections 3.1/4.1)."""
    tr = run(*treatment, "simulation.x0=[0.4, -0.2, -0.2]", "simulation.t_end=10")
    assert np.all(tr.e == 0.0)


@pytest.mark.parametrize("treatment", [[], EVENT], ids=["switch", "event"])
def test_fig413_converges_to_the_origin(treatment):
    tr = run(*treatment)
    assert np.max(np.abs(tr.x[-1])) < 1e-9
    assert tr.transitions > 0


@pytest.mark.parametrize("treatment", [[], EVENT], ids=["switch", "event"])
def test_undercompensation_ends_on_the_equilibrium_line_inside_the_set(treatment):
    """r = 0.9: rest on x1 = -(b + L J + n2)/n1 xh (5.9), with (5.10) satisfied."""
    tr = run(*treatment, "compensation.r=0.9", "observer.L=73.5")
    x1, x2, xh = tr.x[-1]
    J, b, L, n1, n2 = 0.026, 0.0809, 73.5, 0.4, 0.02
    assert abs(x2) < 1e-9
    assert x1 == pytest.approx(-(b + L * J + n2) / n1 * xh, rel=1e-6)
    p = P.from_config(config.loads(BASE, overrides=["compensation.r=0.9", "observer.L=73.5"]))
    assert xh != 0.0
    assert abs((b + L * J) * xh + 0.9 * fr.slip(xh, p)) <= 0.5429 + 1e-9
    assert abs(x1) > 1e-4  # a real steady-state error, not the origin


def test_fig47_switch_model_keeps_oscillating():
    """Fig. 4.7 (L = 35 < L_c): the first swing reaches x1 = -0.26861 rad, as in a plain solve_ivp integration of
    the switch model with its band crossings as events (tests/oracles.py; that oracle integrates [x1, x2, xh],
    loses e to rounding once it is tiny and then stops in the equilibrium set (4.38) for L < L_c, so it checks the
    first swing only). fricobs follows e in error coordinates and the swing recurs: every 25 s window (about
    four swings of 6.6 s) reaches the same extreme again, so the oscillation neither decays nor grows."""
    tr = run("observer.L=35", "simulation.x0=[0.001, 0.001, 0.002]", "simulation.t_end=150")
    x1, x2 = tr.x[:, 0], tr.x[:, 1]
    first = tr.t < 4.5
    ref = min(y[0] for t, _, y in oracles.switch_model(1.0, 35.0, [0.001, 0.001, 0.002], 4.5).events)
    # the engine's rows sample the extreme (measured 4e-13 off the oracle's event-located one); allowed 1e-9 rad
    assert ref == pytest.approx(-0.26861, abs=1e-5)
    assert x1[first].min() == pytest.approx(ref, abs=1e-9)
    windows = [(tr.t > a) & (tr.t <= a + 25) for a in (25, 50, 75, 100, 125)]
    for w in windows:
        assert x1[w].min() == pytest.approx(ref, abs=1e-9)  # measured 1e-12
    # the largest speed per window, sampled by the rows: equal to 1e-4 relative (measured 9e-6), not decaying
    speeds = np.array([np.abs(x2[w]).max() for w in windows])
    assert speeds.min() > 0.5 and np.ptp(speeds) < 1e-4 * speeds.max()


def test_fig47_exact_treatment_lands_on_zero_error_at_stick_exit():
    """Exact stick/slip: leaving stick as xh crosses 0 puts e at exactly 0 (rule (4.2)),
    after which e = 0 is invariant and the motion decays (documented difference to the band model)."""
    tr = run(*EVENT, "observer.L=35", "simulation.x0=[0.001, 0.001, 0.002]", "simulation.t_end=20")
    stick = np.nonzero(tr.mode == modes.STICK)[0]
    assert stick.size
    first_exit = np.nonzero(np.diff((tr.mode == modes.STICK).astype(int)) == -1)[0][0] + 1
    assert np.all(tr.e[first_exit:] == 0.0)  # exactly: e = 0 is invariant
    assert np.max(np.abs(tr.x[-1])) < 1e-9


def test_event_treatment_records_modes_and_transitions():
    tr = run(*EVENT, "compensation.r=0.9", "observer.L=73.5")
    assert set(np.unique(tr.mode)) <= {0, 1, 2}
    assert tr.mode[-1] == modes.STICK
    assert tr.stats["stick_entries"] >= 1
    assert tr.transitions >= 1


def test_output_grid_ends_at_t_end():
    tr = run("simulation.output_dt=0.05", "simulation.t_end=3")
    assert tr.t[0] == 0.0 and tr.t[-1] == pytest.approx(3.0)
    assert np.allclose(np.diff(tr.t), 0.05, atol=1e-9)


def test_switch_refuses_tolerances_not_well_below_eta():
    with pytest.raises(UserError, match="eta"):
        run("simulation.atol=1e-9")


# ------------------------------------------------------------ HDF5 and CLI


def test_simulate_writes_every_contract_dataset_and_attribute(tmp_path):
    out = tmp_path / "fig413.h5"
    proc = subprocess.run([sys.executable, "-m", "fricobs", "simulate", "-o", str(out), "--json"],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    res = json.loads(proc.stdout)
    for key in ("output", "final_state", "final_error", "t_end", "steps", "rhs_evals", "wall_s", "compile_s",
                "method", "classification"):
        assert key in res
    assert res["classification"] == "rest_origin"
    with h5py.File(out) as f:
        for key in ("fricobs_version", "created", "command", "config_yaml", "config_sha256"):
            assert key in f.attrs
        for name in ("t", "x", "e", "u", "uc", "friction", "compensation", "mode"):
            assert name in f["trajectory"]
        assert f["trajectory/x"].shape[1] == 3
        for key in ("method", "rtol", "atol", "steps", "rhs_evals", "rejected_steps", "wall_s"):
            assert key in f["solver"].attrs
    assert not list(tmp_path.glob(".*tmp*"))


JIT_OFF_SCRIPT = """
import json, sys
from fricobs import config, engine
base = sys.stdin.read()
out = {}
for name, sets in json.loads(sys.argv[1]).items():
    tr = engine.simulate(config.loads(base, "t.yaml", sets))
    out[name] = tr.x[-1].tolist() + [tr.e[-1]]
print(json.dumps(out))
"""


def test_engine_runs_with_the_jit_off():
    cases = {
        "switch": ["simulation.t_end=0.5"],
        "event": EVENT + ["simulation.t_end=0.5", "compensation.r=0.9"],
        "smooth": SMOOTH + ["friction.eps=1e3", "simulation.t_end=0.2", "simulation.x0=[0.1, 0.2, 0.1]",
                            "simulation.rtol=1e-8", "simulation.atol=1e-10"],
    }
    env = dict(os.environ, NUMBA_DISABLE_JIT="1")
    proc = subprocess.run([sys.executable, "-c", JIT_OFF_SCRIPT, json.dumps(cases)], input=BASE,
                          capture_output=True, text=True, env=env, timeout=600)
    assert proc.returncode == 0, proc.stderr
    uncompiled = json.loads(proc.stdout)
    for name, sets in cases.items():
        tr = engine.simulate(config.loads(BASE, "t.yaml", sets))
        assert np.allclose(uncompiled[name], tr.x[-1].tolist() + [tr.e[-1]], rtol=1e-12, atol=1e-15), name


@pytest.mark.parametrize("L", [35.0, 73.5])
def test_stiff_eps_1e6_two_methods_agree(L):
    """Figs. 3.6/3.10 (eps = 1e6, fast eigenvalue near -1.3e7) at rtol = atol = 1e-12, over the transient."""
    sets = SMOOTH + ["friction.eps=1e6", f"observer.L={L}", "simulation.x0=[0.092, 0.073, 0.030]",
                     "simulation.t_end=1.0", "simulation.rtol=1e-12", "simulation.atol=1e-12"]
    a = run(*sets)  # dop853 in log-error coordinates
    b = run(*sets, "simulation.method=radau5")  # radau5 in log-error coordinates
    c = run(*sets, "simulation.method=dopri5")
    assert a.method == "dop853" and b.method == "radau5" and c.method == "dopri5"
    for other in (b, c):
        assert np.allclose(a.x[-1], other.x[-1], rtol=0, atol=1e-9)
        assert a.log10_abs_e[-1] == pytest.approx(other.log10_abs_e[-1], rel=1e-8)


@pytest.mark.parametrize("treatment", [[], EVENT], ids=["switch", "event"])
def test_overcompensation_limit_cycle_is_classified_periodic(treatment):
    """Fig. 5.8: r > 1 from x0 = 2 eta [0, 1, 1] ends on a stable limit cycle, the one a plain solve_ivp
    integration of (4.4) with exact stick/slip events settles on (tests/oracles.py; tolerances there: the
    event treatment is that model, the switch model differs from it inside its band)."""
    from fricobs.analysis.steady_state import classify

    sets = ["compensation.r=1.05", "observer.L=73.5", "simulation.x0=[0, 2e-9, 2e-9]", "simulation.t_end=80"]
    tr = run(*treatment, *sets)
    st = classify(tr.t, tr.x, tr.e)
    ref = oracles.settled_cycle(1.05, 73.5, "exact" if treatment else "switch")  # 6.933003 s, 0.237474 rad
    assert st.classification == "periodic"
    assert st.period == pytest.approx(ref.period, abs=oracles.PERIOD)
    assert st.x1_max_abs == pytest.approx(ref.x1_max, abs=oracles.X1)


def test_the_return_maps_fixed_point_is_the_cycle_of_an_independent_integration():
    """Newton on the return map of the section x2 = 0 (fricobs.analysis.continuation.nonsmooth, tolerances
    1e-12/1e-14) finds, without classifying a simulated tail, the stable cycle of the switch model at r = 1.05,
    L = 73.5 that a plain solve_ivp integration of (4.4) with the switch model's band crossings as events settles
    on (tests/oracles.py, tolerances there)."""
    from fricobs import config
    from fricobs.analysis.continuation import nonsmooth

    cfg = config.load(None, ["observer.L=73.5"])
    z0 = nonsmooth.start_from_simulation(cfg, 1.05)
    cyc = nonsmooth.cycle(cfg, 1.05, z0, tol=1e-10)
    ref = oracles.settled_cycle(1.05, 73.5, "switch")
    assert cyc.stable
    assert cyc.period == pytest.approx(ref.period, abs=oracles.PERIOD)
    assert cyc.x1_max == pytest.approx(ref.x1_max, abs=oracles.X1)


def test_error_accuracy_absolute_matches_relative_on_the_physical_state():
    """error_accuracy: absolute controls e like every other state: same physical state to the
    tolerance, fewer steps, sign of e still never changes; relative follows log|e| more closely."""
    sets = SMOOTH + ["friction.eps=1e6", "observer.L=73.5", "simulation.x0=[0.092, 0.073, 0.030]",
                     "simulation.t_end=2.0", "simulation.rtol=1e-12", "simulation.atol=1e-12"]
    rel = run(*sets)
    ab = run(*sets, "simulation.error_accuracy=absolute")
    assert rel.solver["error_accuracy"] == "relative" and ab.solver["error_accuracy"] == "absolute"
    assert np.allclose(ab.x[-1], rel.x[-1], rtol=0, atol=1e-10)
    assert ab.stats["steps"] < rel.stats["steps"]
    assert np.all(np.sign(ab.e) == np.sign(rel.e[0]))
    # while |e| is above atol both follow it closely: compared on one output grid (the dense output
    # of each run, so no interpolation between the two runs' steps)
    grid = ["simulation.output_dt=0.002"]
    rel_g, ab_g = run(*sets, *grid), run(*sets, *grid, "simulation.error_accuracy=absolute")
    assert np.array_equal(rel_g.t, ab_g.t)
    big = np.abs(rel_g.e) > 1e-9
    assert np.count_nonzero(big) > 20
    assert np.allclose(ab_g.log10_abs_e[big], rel_g.log10_abs_e[big], atol=1e-3)


@pytest.mark.parametrize("treatment", [[], EVENT], ids=["switch", "event"])
def test_watching_progress_does_not_change_the_result(treatment):
    """With a progress callback the kernel runs in a worker thread; the numbers must be identical."""
    cfg = config.loads(BASE, "t.yaml", [*treatment, "observer.L=35", "simulation.x0=[0.001, 0.001, 0.002]",
                                        "simulation.t_end=60"])
    seen = []
    watched = engine.simulate(cfg, progress=seen.append)
    plain = engine.simulate(cfg)
    assert np.array_equal(watched.t, plain.t) and np.array_equal(watched.x, plain.x)
    assert np.array_equal(watched.e, plain.e)
    assert seen and all(0.0 <= s <= 60.0 for s in seen)


def test_summary_runs_keep_only_the_classification_window_with_the_same_result():
    """Sweep points (detail=False) store rows only from the chunk holding the tail on: the steps
    and the steady state are the same as with every row kept."""
    from fricobs import experiment

    cfg = config.loads(FIG413_YAML, "c.yaml", ["simulation.t_end=400", "compensation.r=1.05", "observer.L=73.5"])
    full = experiment.run(cfg, tail=50.0)
    lean = experiment.run(cfg, tail=50.0, detail=False)
    assert lean.steady == full.steady and lean.steady.classification == "periodic"
    assert lean.trajectory.stats == full.trajectory.stats
    assert len(lean.trajectory.t) < 0.5 * len(full.trajectory.t)
    tail = full.trajectory.t > 256.0  # the third chunk (256-384 s) holds the tail start, 350 s
    np.testing.assert_array_equal(lean.trajectory.x[1:], full.trajectory.x[tail])
