"""fricobs design: worst cases over the friction-drift box, the recommendation and its verification sweep.

Oracles: brute force over random points of the box (the closed-form worst cases of analysis/design.py:
over-compensation exactly when r > 1 - D, L_c at the corner Fs (1 + D), Fc (1 - D), the equilibrium-set
bound at Fs (1 + D)); a second method for the bound (a dense scan of (5.10) in numpy, and
equilibria.equilibrium_set with its brentq roots on the equivalent config) and an independent one (tests/oracles.py:
the rest condition with the drifted static level as it is, no equivalent loop); the recommendation against a
search of the grid's arrays; the verification sweep over the whole box (the plant drifted, the compensation at
the nominal compensation.model), whose run must rest where the rest condition with the drifted static level holds
and must also catch an over-compensating point.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from typer.testing import CliRunner

import oracles
from fricobs import config
from fricobs.analysis import critical_gain as cg
from fricobs.analysis import design as dz
from fricobs.cli import app
from fricobs.model.friction import stribeck_curve
from fricobs.sweep import runner as sweep_runner
from fricobs.sweep import spec as spec_mod

cli = CliRunner()
D = 0.1
# Table 2.1's friction sides (Fs, Fc, vs, beta), Nm and rad/s: the averages and the two directions
AVERAGE = (0.5429, 0.3939, 0.0753, 1.0)
POSITIVE, NEGATIVE = (0.5735, 0.3990, 0.0688, 1.0), (0.5123, 0.3887, 0.0817, 1.0)


def invoke(*args):
    result = cli.invoke(app, [str(a) for a in args])
    if result.exception is not None and not isinstance(result.exception, SystemExit):
        raise result.exception
    return result


@pytest.fixture(scope="module")
def default():
    return config.load(None)


@pytest.fixture(scope="module")
def asym():
    return config.load(config.project_configs("thesis") / "table2.1.yaml")


def box(rng, n):
    """``n`` random drift factors (Fs+, Fc+, Fs-, Fc-)."""
    return rng.uniform(1 - D, 1 + D, size=(n, 4))


def test_over_compensation_possible_exactly_above_one_minus_drift(asym):
    """min over the box and all v of g_actual(v) / g_model(v) is 1 - D: r g_model > g_actual somewhere iff
    r > 1 - D."""
    rng = np.random.default_rng(1)
    v = np.geomspace(1e-6, 10.0, 400)
    lowest = np.inf
    for f in box(rng, 300):
        for side, (a_s, a_c) in zip(dz.sides_of(asym), (f[:2], f[2:]), strict=True):
            Fs, Fc, vs, _, beta = side
            actual = stribeck_curve(v, *dz.drifted(side, a_s, a_c)[:3], beta)
            model = stribeck_curve(v, Fs, Fc, vs, beta)
            lowest = min(lowest, float(np.min(actual / model)))
    assert 1 - D <= lowest < 1 - D + 0.01  # never below; random draws come close to the corner
    corner = dz.drifted(dz.sides_of(asym)[0], 1 - D, 1 - D)
    side = dz.sides_of(asym)[0]
    ratio = stribeck_curve(v, *corner[:3], 1.0) / stribeck_curve(v, *side[:3], 1.0)
    assert np.allclose(ratio, 1 - D, rtol=1e-14)
    res = dz.design(asym, D, [("compensation.r", [0.85, 0.9, 0.9 + 1e-9, 1.0])])
    assert res.limit_cycle_possible[0, 0, 0, :].tolist() == [False, False, True, True]


def test_worst_critical_gain_is_the_corner_and_bounds_the_box(asym):
    Lc, Lcp, Lcn = dz.worst_critical_gain(asym, D)
    J, bo = asym.plant.J, asym.observer_b()
    rng = np.random.default_rng(2)
    sampled = 0.0
    for f in box(rng, 2000):
        for side, (a_s, a_c) in zip(dz.sides_of(asym), (f[:2], f[2:]), strict=True):
            Fs, Fc, vs, _, beta = dz.drifted(side, a_s, a_c)
            sampled = max(sampled, cg.critical_gain_side(Fs, Fc, vs, beta, J, bo))
    assert sampled <= Lc
    assert sampled > Lc - 4.0  # 2000 draws come within a few 1/s of the corner (dL_c/da about 320 1/s)
    pos = dz.sides_of(asym)[0]  # closed form (3.13), beta = 1: eta = 1
    assert Lcp == pytest.approx(((pos[0] * 1.1 - pos[1] * 0.9) / pos[2] - bo) / J, rel=1e-14)
    assert Lc == max(Lcp, Lcn)


def _scan_bound(cfg, L, n1, n2, r, a_pos, a_neg):
    """max |x1*| by a dense scan of (5.10) with the model's compensation and the actual static level."""
    J, bo = cfg.plant.J, cfg.observer_b()
    k = bo + L * J
    worst = 0.0
    for side, a in zip(dz.sides_of(cfg), (a_pos, a_neg), strict=True):
        Fs, Fc, vs, _, beta = side
        xh = np.linspace(0, (a * Fs - r * Fc) / k * 1.01, 400_001)[1:]
        ok = k * xh + r * stribeck_curve(xh, Fs, Fc, vs, beta) - a * Fs <= 0
        if ok.any():
            worst = max(worst, xh[ok].max())
    return worst * (bo + L * J + n2) / n1


def test_error_bound_worst_case_by_a_second_method(asym):
    rng = np.random.default_rng(3)
    for L, n1, n2, r in ((95.0, 0.4, 0.02, 0.9), (130.0, 0.8, 0.01, 0.85), (60.0, 0.2, 0.04, 1.0)):
        worst = float(dz.error_bound(asym, L, n1, n2, r, 1 + D, 1 + D))
        scan = _scan_bound(asym, L, n1, n2, r, 1 + D, 1 + D)
        assert worst == pytest.approx(scan, rel=2e-5)  # the scan's step is 1/400000 of the range
        for f in box(rng, 30):  # the actual Fc does not enter; Fs below its top gives a smaller set
            assert float(dz.error_bound(asym, L, n1, n2, r, f[0], f[2])) <= worst * (1 + 1e-12)


def test_diagonal_bound_equals_the_equilibrium_set_of_the_simulated_config(default):
    """At a = 1 + D the verification's config (friction a x model, r / a) has the worst-case set: the exact
    equilibria (brentq) and the design's bound (bisection on the equivalent side) agree."""
    rec = {"L": 148.0, "n1": 0.8, "n2": 0.01, "r": 0.9}
    bound = float(dz.error_bound(default, 148.0, 0.8, 0.01, 0.9, 1 + D, 1 + D))
    assert dz.level_bound(default, rec, 1 + D) == pytest.approx(bound, rel=1e-9)
    assert dz.level_bound(default, rec, 1.0) < bound
    # both reduce a drifted side to an equivalent loop (levels a Fs, a Fc, compensation r / a); the independent
    # reference solves the rest condition with the drifted static level and the nominal compensation as they are
    # (tests/oracles.py: scan and brentq to 1e-15; measured 5e-16 relative): allowed 1e-12
    for a in (1 + D, 1.0):
        ref = oracles.rest_bound(default.plant.J, default.observer_b(), 148.0, 0.8, 0.01, 0.9, (AVERAGE, AVERAGE),
                                 (a * AVERAGE[0], a * AVERAGE[0]))
        assert dz.level_bound(default, rec, a) == pytest.approx(ref, rel=1e-12)


def test_recommendation_is_the_best_feasible_point(default):
    res = dz.design(default, D, [("observer.L", np.linspace(40, 150, 6)), ("controller.n1", [0.2, 0.5, 0.8]),
                                 ("controller.n2", [0.01, 0.02, 0.04])])
    feasible = ~res.limit_cycle_possible & ~res.observer_unstable_possible
    assert feasible.any()
    rec = res.recommended
    assert rec["error_bound"] == pytest.approx(float(res.error[feasible].min()), rel=0, abs=0)
    L, n1, n2, r = (np.asarray(v) for _, v in res.axes)
    i = rec["index"]
    assert (L[i[0]], n1[i[1]], n2[i[2]], r[i[3]]) == (rec["L"], rec["n1"], rec["n2"], rec["r"])
    assert rec["L"] > res.L_c and rec["r"] <= res.r_safe
    assert rec["L_margin"] == pytest.approx(rec["L"] - res.L_c) and rec["r_margin"] >= 0
    # the thesis's trends (section 5.2): the bound falls with L and n1 and rises with n2
    err = res.error_nominal
    assert np.all(np.diff(err, axis=0) <= 1e-12) and np.all(np.diff(err, axis=1) <= 1e-12)
    assert np.all(np.diff(err, axis=2) >= -1e-12)


def _verification(cfg, rec, levels, ics):
    base = dz.verification_config(cfg, rec)
    axes, factors = dz.verify_points(cfg, rec, levels)
    spec = spec_mod.Spec([spec_mod.Axis(k, v, k) for k, v in axes], zip=True, initial_conditions=ics)
    return factors, base, spec


def test_verification_catches_over_compensation(default, tmp_path):
    """A point with r = 1 under a 10 % drift: at the corner where every level is 0.9 times the model the plant is
    over-compensated (the compensation keeps the nominal model, r g_model = g_actual / 0.9) and the loop
    limit-cycles; the check must say so. At r = 0.9 the same levels all come to rest within the bound."""
    base_rec = {"L": 148.0, "n1": 0.8, "n2": 0.01}
    levels = dz.box_levels(D, 2)
    assert levels.tolist() == [[1 + D, 1 - D, 1 + D, 1 - D], [1 - D] * 4]
    ics = [[0.2, 0.0, 0.0]]
    verdicts = {}
    for r in (0.9, 1.0):
        rec = {**base_rec, "r": r, "error_bound": float(dz.error_bound(default, 148.0, 0.8, 0.01, r, 1 + D, 1 + D))}
        factors, base, spec = _verification(default, rec, levels, ics)
        out = sweep_runner.run(base, spec, tmp_path / f"v{r}.h5", workers=1)
        verdicts[r] = dz.check_table(default, rec, factors, out.table)
    assert verdicts[0.9].ok and verdicts[0.9].points == 2
    bad = verdicts[1.0]
    assert not bad.ok
    assert [1 - D] * 4 in [o["drift_factor"] for o in bad.offenders]
    assert bad.oscillating + bad.unresolved >= 1


def test_box_levels_fill_the_box_independently():
    """The two worst-case corners first, then uniform draws: every factor in [1 - D, 1 + D], seeded, the four
    factors uncorrelated (the diagonal they replace has correlation 1), both halves of the box reached."""
    levels = dz.box_levels(D, 2002, seed=5)
    assert levels.shape == (2002, 4)
    assert np.array_equal(levels, dz.box_levels(D, 2002, seed=5)) and not np.array_equal(levels,
                                                                                          dz.box_levels(D, 2002, 6))
    draws = levels[2:]
    assert np.all((draws >= 1 - D) & (draws <= 1 + D))
    corr = np.corrcoef(draws.T)
    assert np.max(np.abs(corr - np.eye(4))) < 0.1  # 2000 draws: the sample correlation's sd is about 0.022
    assert np.all(draws.min(axis=0) < 1 - 0.95 * D) and np.all(draws.max(axis=0) > 1 + 0.95 * D)
    assert np.mean(draws[:, 0] > 1.0) == pytest.approx(0.5, abs=0.05)
    assert dz.box_levels(D, 1).tolist() == [[1 + D, 1 - D, 1 + D, 1 - D]]


def test_verification_runs_the_drifted_plant_against_the_nominal_compensation(asym, tmp_path):
    """One level off the diagonal (Fs up and Fc down on one side, the reverse on the other) of an asymmetric
    config: the sweep's point has exactly those plant levels and the nominal model as compensation.model, and
    its final state satisfies the rest condition of (5.10) with the drifted plant's static level against
    r g_model (computed here from the raw numbers), within the bound of level_bound, which agrees with the
    design's error_bound (bisection) on the same levels."""
    rec = {"L": 120.0, "n1": 0.8, "n2": 0.01, "r": 0.9}
    level = [1 + D, 1 - D, 1 - 0.5 * D, 1 + 0.5 * D]
    base = dz.verification_config(asym, rec)
    pos, neg = dz.sides_of(asym)
    model = base.compensation.model
    assert (model.positive.Fs, model.positive.Fc, model.negative.Fs, model.negative.Fc) == (pos[0], pos[1], neg[0],
                                                                                           neg[1])
    factors, base, spec = _verification(asym, rec, [level], [[0.3, 0.0, 0.0]])
    assert factors == [level]
    out = sweep_runner.run(base, spec, tmp_path / "one.h5", workers=1)
    x1 = float(out.table.data["x1_final"][0])
    xh = float(out.table.data["xh_final"][0])
    J, bo = asym.plant.J, asym.observer_b()
    side = pos if xh > 0 else neg
    Fs_actual = side[0] * (level[0] if xh > 0 else level[2])
    u = (bo + rec["L"] * J) * xh + rec["r"] * np.sign(xh) * stribeck_curve(xh, *side[:3], side[4])
    assert abs(x1) > 1e-3  # under-compensated: it rests off the origin
    assert abs(u) <= Fs_actual * (1 + 1e-9)
    # the observer at rest: xh = -(n1/J) x1 / b4, b4 = (L J + b_obs + n2) / J
    assert xh == pytest.approx(-rec["n1"] * x1 / (rec["L"] * J + bo + rec["n2"]), rel=1e-6)
    bound = dz.level_bound(asym, rec, level)
    assert abs(x1) <= bound + dz.BOUND_TOL
    assert bound == pytest.approx(float(dz.error_bound(asym, 120.0, 0.8, 0.01, 0.9, level[0], level[2])), rel=1e-9)
    # the independent bound: the rest condition with each side's drifted static level and the nominal compensation,
    # no equivalent loop (tests/oracles.py; measured 6e-16 relative)
    ref = oracles.rest_bound(J, bo, 120.0, 0.8, 0.01, 0.9, (POSITIVE, NEGATIVE),
                             (level[0] * POSITIVE[0], level[2] * NEGATIVE[0]))
    assert bound == pytest.approx(ref, rel=1e-12)


def test_event_treatment_is_verified_on_the_diagonal(default):
    """The exact stick/slip cannot take a separate compensation.model: its verification keeps each level's first
    factor for all four and compensates with r / a times the plant's own friction (the same loop, exactly)."""
    event = config.override(default, {"friction.treatment": "event", "friction.eta": None})
    rec = {"L": 148.0, "n1": 0.8, "n2": 0.01, "r": 0.9}
    base = dz.verification_config(event, rec)
    assert base.compensation.model is None and base.simulation.t_end == dz.HORIZON * event.simulation.t_end
    levels = dz.box_levels(D, 3, seed=4)
    axes, factors = dz.verify_points(event, rec, levels)
    a = levels[:, 0]
    assert factors == [[float(x)] * 4 for x in a]
    axes = dict(axes)
    assert axes["friction.positive.Fs"] == pytest.approx(list(0.5429 * a), rel=1e-15)
    assert axes["friction.negative.Fc"] == pytest.approx(list(0.3939 * a), rel=1e-15)
    assert axes["compensation.r"] == pytest.approx(list(np.minimum(0.9 / a, 1.0)), rel=1e-15)
    switch = dz.verification_config(default, rec)
    assert switch.compensation.model.sides()[0].Fs == 0.5429 and "compensation.r" not in dict(
        dz.verify_points(default, rec, levels)[0])


def test_cli_design_json_chart_hdf5_and_verify(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    res = invoke("design", "--drift", D, "--axis", "observer.L=100,125,150", "--axis", "controller.n1=0.4,0.8",
                 "--axis", "controller.n2=0.01,0.02", "--verify", 3, "-j", 1, "-o", "d.h5", "--json")
    assert res.exit_code == 0, res.output
    payload = json.loads(res.stdout)
    rec = payload["recommended"]
    assert set(rec) >= {"L", "n1", "n2", "r", "error_bound", "L_margin", "r_margin"}
    assert (rec["L"], rec["n1"], rec["n2"], rec["r"]) == (150.0, 0.8, 0.01, pytest.approx(0.9))
    ver = payload["verification"]
    assert ver["ok"] and ver["points"] == 3 * 4 and ver["oscillating"] == 0 and ver["above_bound"] == 0
    assert ver["max_error"] <= rec["error_bound"]
    from fricobs import results

    data = results.read("d.h5")
    assert data["attrs"]["kind"] == "design"
    assert data["groups"]["grid"]["data"]["error"].shape == (3, 2, 2, len(payload["axes"]["compensation.r"]))
    assert (tmp_path / "d.png").stat().st_size > 1000


@pytest.mark.parametrize("args,piece", [
    (("--drift", "1.5"), "--drift 1.5"),
    (("--drift", "-0.1"), "--drift -0.1"),
    (("--axis", "plant.J=1,2"), "--axis plant.J"),
    (("--axis", "observer.L=a,b"), "--axis observer.L"),
    (("--axis", "observer.L=-5,10"), "expected values > 0"),
    (("--verify", "-2"), "--verify -2"),
    (("-o", "d.txt"), "-o d.txt"),
    (("--set", "friction.model=smooth", "--set", "friction.eps=1000", "--set", "friction.treatment=null",
      "--set", "friction.eta=null"), "expected model: nonsmooth"),
])
def test_bad_options_exit_2_with_one_message(tmp_path, monkeypatch, args, piece):
    monkeypatch.chdir(tmp_path)
    res = invoke("design", *args)
    assert res.exit_code == 2, res.output
    lines = [line for line in res.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: ") and piece in lines[0], res.stderr


def test_no_feasible_point_exits_1(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    res = invoke("design", "--axis", "compensation.r=0.95,1.0")
    assert res.exit_code == 1 and "no grid point" in res.stderr


@pytest.mark.slow
def test_issue_20_done_when(tmp_path, monkeypatch):
    """`fricobs design configs/default.yaml --drift 0.1 --verify 200`: a recommendation whose verification sweep
    (200 levels x 4 initial states) finds no oscillation and no error above the bound."""
    monkeypatch.chdir(tmp_path)
    res = invoke("design", config.project_configs("") / "default.yaml", "--drift", D, "--verify", 200, "-j", 1,
                 "--json")
    assert res.exit_code == 0, res.output
    payload = json.loads(res.stdout)
    ver = payload["verification"]
    assert ver["ok"] and ver["points"] == 800
    assert ver["oscillating"] == ver["unresolved"] == ver["failed"] == ver["above_bound"] == 0
    assert payload["recommended"]["r"] == pytest.approx(1 - D) and payload["recommended"]["L_margin"] > 0


VERIFY_AXES = ("--axis", "observer.L=100,150", "--axis", "controller.n1=0.8", "--axis", "controller.n2=0.01")


def test_an_interrupted_verification_resumes_from_its_journal_to_the_same_table(tmp_path, monkeypatch):
    """design --verify is a journalled sweep: Ctrl-C after some runs (raised here from the progress callback, as
    the signal would surface in the main thread) leaves them in the journal; --resume runs only the rest, and
    the table equals an uninterrupted verification's column for column."""
    import fricobs

    monkeypatch.chdir(tmp_path)
    axes = [a for a in VERIFY_AXES if a != "--axis"]
    whole = fricobs.design(None, drift=D, axes=axes, verify=3, workers=1, output="whole.h5")
    assert whole.exit_code == 0

    def stop_after_five(done, total):
        if done >= 5:
            raise KeyboardInterrupt

    with pytest.raises(fricobs.api.VerificationInterrupted, match="--resume"):
        fricobs.design(None, drift=D, axes=axes, verify=3, workers=1, output="d.h5", progress=stop_after_five)
    res = invoke("design", "--drift", D, *VERIFY_AXES, "--verify", 3, "-j", 1, "-o", "d.h5", "--resume", "--json")
    assert res.exit_code == 0, res.output
    ver = json.loads(res.stdout)["verification"]
    assert 5 <= ver["resumed"] < ver["points"] == 12 and ver["loop"] == "continuous"
    a, b = (np.genfromtxt(tmp_path / name, delimiter=",", names=True, dtype=None, encoding="utf-8")
            for name in ("whole-verify.csv", "d-verify.csv"))
    for column in ("classification", "x1_final", "xh_final", "e_final", "steps"):
        assert list(a[column]) == list(b[column]), column


def test_sampled_verification_runs_the_digital_loop_and_the_default_leaves_it_out(tmp_path, monkeypatch):
    from fricobs import results

    monkeypatch.chdir(tmp_path)
    digital = ("--set", "sampling.rate=1000")
    res = invoke("design", "--drift", D, *VERIFY_AXES, *digital, "--verify", 1, "-j", 1, "-o", "s.h5", "--sampled",
                 "--json")
    assert res.exit_code == 0, res.output
    assert json.loads(res.stdout)["verification"]["loop"] == "sampled"
    assert "sampling:" in results.read("s-verify.h5")["attrs"]["config_yaml"]
    res = invoke("design", "--drift", D, *VERIFY_AXES, *digital, "--verify", 1, "-j", 1, "-o", "c.h5", "--json")
    assert res.exit_code == 0, res.output
    assert json.loads(res.stdout)["verification"]["loop"] == "continuous"
    assert "sampling:" not in results.read("c-verify.h5")["attrs"]["config_yaml"]


@pytest.mark.parametrize("args,piece", [
    (("--sampled", "--verify", "1"), "--sampled: the config has no sampling: section"),
    (("--resume",), "--resume: settings of the verification; add --verify N"),
    (("--scheduler", "local", "--sampled"), "--sampled, --scheduler: settings of the verification"),
])
def test_verification_options_without_what_they_need_exit_2(tmp_path, monkeypatch, args, piece):
    monkeypatch.chdir(tmp_path)
    res = invoke("design", *args)
    assert res.exit_code == 2, res.output
    assert piece in res.stderr, res.stderr
