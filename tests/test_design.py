"""fricobs design: worst cases over the friction-drift box, the recommendation and its verification sweep.

Oracles: brute force over random points of the box (the closed-form worst cases of analysis/design.py:
over-compensation exactly when r > 1 - D, L_c at the corner Fs (1 + D), Fc (1 - D), the equilibrium-set
bound at Fs (1 + D)); a second method for the bound (a dense scan of (5.10) in numpy, and
equilibria.equilibrium_set with its brentq roots on the equivalent config) and an independent one (tests/oracles.py:
the rest condition with the drifted static level as it is, no equivalent loop); the recommendation against a
search of the grid's arrays; the verification sweep over the whole box (the plant drifted, the compensation at
the nominal compensation.model), whose run must rest where the rest condition with the drifted static level holds
and must also catch an over-compensating point. Smooth friction (3.1): the same grid as the non-smooth model
(its limit eps -> inf) exactly; over-compensation by the engine's own friction functions; the exact smooth L_c
against samples of the box; the creep claim by simulation (near-rest states within the bound plus the creep
allowance, the quasi-static relations it rests on, the creep reaching the origin, the limit eps -> inf reaching
the non-smooth rest); the verification passing a creeping point and catching a cycle just above r_safe.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from typer.testing import CliRunner

import oracles
from fricobs import config, experiment, params
from fricobs.analysis import critical_gain as cg
from fricobs.analysis import design as dz
from fricobs.cli import app
from fricobs.model import friction as fr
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
    (("--set", "friction.model=lugre", "--set", "friction.sigma0=1e4", "--set", "friction.treatment=null",
      "--set", "friction.eta=null", "--set", "simulation.x0=[1,0,0,0]"), "covers the thesis's loop"),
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


# ------------------------------------------------------------------ smooth friction (3.1)

SMOOTH = {"friction.model": "smooth", "friction.treatment": None, "friction.eta": None}
REC = {"L": 148.0, "n1": 0.8, "n2": 0.01, "r": 0.9}  # the default config's recommendation at D = 0.1
CORNER = [1 + D, 1 - D, 1 + D, 1 - D]  # Fs (1 + D), Fc (1 - D): the largest set
OFF_DIAGONAL = [1.05, 1.0, 0.95, 0.92]


def smooth(cfg, eps=1e4):
    return config.override(cfg, {**SMOOTH, "friction.eps": eps})


def level_config(cfg, rec, level, **extra):
    """The verification's config at one level (the plant drifted, the compensation at the nominal model)."""
    axes, _ = dz.verify_points(cfg, rec, np.array([level], float))
    return config.override(dz.verification_config(cfg, rec), {**{k: v[0] for k, v in axes}, **extra})


def test_smooth_design_is_the_nonsmooth_grid_exactly_with_its_notes(default):
    """The grid's quantities read the friction levels, J, b_obs and the gains only: on smooth friction they are
    those of the same config with model nonsmooth (the limit eps -> inf), bit for bit, whatever eps; notes say
    what they mean there; a non-smooth design has no such note."""
    axes = [("observer.L", [100.0, 125.0, 150.0]), ("controller.n1", [0.4, 0.8]), ("controller.n2", [0.01, 0.02])]
    non = dz.design(default, D, axes)
    for eps in (1e3, 1e6):
        res = dz.design(smooth(default, eps), D, axes)
        for name in ("error", "error_nominal", "limit_cycle_possible", "observer_unstable_possible"):
            assert np.array_equal(getattr(res, name), getattr(non, name)), name
        assert (res.L_c, res.L_c_positive, res.L_c_negative, res.L_c_nominal, res.r_safe) == (
            non.L_c, non.L_c_positive, non.L_c_negative, non.L_c_nominal, non.r_safe)
        assert res.recommended == non.recommended and res.recommended is not None
        assert res.notes[:len(non.notes)] == non.notes
        extra = res.notes[len(non.notes):]
        assert len(extra) == 2 and "non-smooth limit eps -> inf" in extra[0] and f"eps = {eps:g}" in extra[0]
        exact = dz.worst_exact_critical_gain(smooth(default, eps), D)
        assert f"{exact:.6g} 1/s" in extra[1] and exact < res.L_c
    assert not any("smooth" in n for n in non.notes)
    # the verification's equilibrium-set bound: the limit's (the smooth config's own set is the origin alone)
    s = smooth(default)
    assert dz.nonsmooth_limit(default) is default
    for level in (CORNER, OFF_DIAGONAL, 1.0):
        assert dz.level_bound(s, REC, level) == dz.level_bound(default, REC, level) > 0.1
    assert dz.creep_tolerance(default, REC, CORNER) == 0.0


def test_smooth_over_compensation_exactly_above_one_minus_drift(default):
    """r f_model(v) > f_actual(v) somewhere iff r > 1 - D, read off the engine's own functions (the plant's
    smooth friction and the compensation's, fr.smooth and fr.comp_smooth on the verification's parameter record):
    the atan factor, one eps for both, cancels from their ratio, which is g_actual / g_model."""
    rng = np.random.default_rng(7)
    cfg = smooth(default)
    v = np.r_[-np.geomspace(1e-7, 5.0, 150), np.geomspace(1e-7, 5.0, 150)]
    lowest = np.inf
    for level in [[1 - D] * 4, *box(rng, 40)]:
        p = params.from_config(level_config(cfg, REC, list(level)))
        ratio = np.array([fr.smooth(x, p) / fr.comp_smooth(x, p) for x in v])
        side = np.where(v > 0, 0, 2)
        g = np.array([stribeck_curve(x, *dz.drifted(dz.sides_of(cfg)[s // 2], level[s], level[s + 1])[:3], 1.0)
                      / stribeck_curve(x, *dz.sides_of(cfg)[s // 2][:3], 1.0) for x, s in zip(v, side, strict=True)])
        assert ratio == pytest.approx(g, rel=1e-13)  # rounding of two products and a quotient
        lowest = min(lowest, float(ratio.min()))
    assert 1 - D - 1e-13 <= lowest <= 1 - D + 1e-13  # the corner (1 - D) everywhere is in the list: exactly 1 - D
    res = dz.design(cfg, D, [("observer.L", [150.0]), ("controller.n1", [0.8]), ("controller.n2", [0.01]),
                             ("compensation.r", [0.85, 0.9, 0.9 + 1e-9, 1.0])])
    assert res.limit_cycle_possible.ravel().tolist() == [False, False, True, True]


def test_smooth_closed_form_critical_gain_is_sufficient_and_its_exact_worst_is_a_corner(asym):
    """The closed form (3.13) bounds the exact smooth L_c (inf f') at every level of the box; the exact one's
    worst case over the box (a corner: it is convex, and falls with Fc) bounds random draws in the box."""
    cfg = smooth(asym)
    Lc = dz.worst_critical_gain(cfg, D)[0]
    worst = dz.worst_exact_critical_gain(cfg, D)
    rng = np.random.default_rng(8)
    sampled = 0.0
    for f in box(rng, 40):
        pos, neg = dz.sides_of(cfg)
        res = cg.critical_gain(dz.with_friction(cfg, dz.drifted(pos, f[0], f[1]), dz.drifted(neg, f[2], f[3])))
        assert res.L_c_exact < res.L_c
        sampled = max(sampled, res.L_c_exact)
    assert sampled <= worst * (1 + 1e-9) < Lc  # the exact bound's minimisation is to xatol 1e-12 in log v
    assert sampled > worst - 15.0  # 40 draws come within about 10 1/s of the corner (dL_c/da about 300 1/s)


def test_peak_velocity_is_the_first_maximum_and_the_allowance_shrinks_like_one_over_root_eps(default):
    side = dz.drifted(dz.sides_of(default)[0], 1 + D, 1 - D)
    Fs, Fc, vs, b, beta = side

    def total(v):
        return 2 / math.pi * stribeck_curve(v, Fs, Fc, vs, beta) * math.atan(eps * v) + b * v

    peaks = {}
    for eps in (1e4, 1e6):
        v = dz.peak_velocity(side, eps)
        assert total(v * 0.99) < total(v) > total(v * 1.01)
        grid = np.geomspace(1e-3 / eps, v, 2000)
        assert np.all(np.diff([total(x) for x in grid]) > 0)  # rising up to it
        peaks[eps] = v
        assert total(v) < Fs  # below the static level: the atan's deficit
    assert 8 < peaks[1e4] / peaks[1e6] < 12  # v_peak ~ eps^-1/2: a factor 10 for a factor 100
    tol = {eps: dz.creep_tolerance(smooth(default, eps), REC, CORNER) for eps in (1e4, 1e6)}
    assert 8 < tol[1e4] / tol[1e6] < 12 and tol[1e4] < 0.1 * dz.level_bound(default, REC, CORNER)
    assert dz.peak_velocity((Fs, Fs, vs, 10.0, 1.0), 1.0) is None  # no Stribeck dip, steep viscous part: none


def _creep_runs(cfg, level, x0s, t_end=None):
    for x0 in x0s:
        extra = {"simulation.x0": x0} | ({} if t_end is None else {"simulation.t_end": t_end})
        yield x0, experiment.run(level_config(cfg, REC, level, **extra), detail=True)


def test_smooth_loop_comes_to_near_rest_inside_the_bound_and_creeps(default):
    """The claim the smooth design rests on, by simulation: from the verification's initial states and from the
    edge of the non-smooth set (quasi-static, x2 = 0), at a few drift levels and eps = 1e4 and 1e6, after the
    transient the loop is near rest (speed below v_peak) with |x1| within the bound plus the creep allowance, and
    the quasi-static relations the allowance is derived from hold; runs are still creeping at the
    verification's horizon (4 t_end = 80 s)."""
    J, bo = default.plant.J, default.observer_b()
    k = REC["L"] * J + bo
    c = k + REC["n2"]
    for eps, levels in ((1e4, (CORNER, [1 + D] * 4, OFF_DIAGONAL)), (1e6, (CORNER,))):
        cfg = smooth(default, eps)
        for level in levels:
            bound, tol = dz.level_bound(cfg, REC, level), dz.creep_tolerance(cfg, REC, level)
            edge = REC["n1"] * bound / c  # xh at the set's edge: x1 = -c xh / n1
            x0s = dz.initial_states(cfg) + [[bound, 0.0, -edge], [-bound, 0.0, edge]]
            sides = dz.sides_of(cfg)
            actual = [dz.drifted(sides[0], *level[:2]), dz.drifted(sides[1], *level[2:])]
            v_peak = min(dz.peak_velocity(a, eps) for a in actual)
            moving = 0
            for x0, run in _creep_runs(cfg, level, x0s):
                t, x = run.trajectory.t, run.trajectory.x
                late = t >= 10.0  # the transients end within a few seconds (measured: by 5 s)
                x1, x2, xh = x[late, 0], x[late, 1], x[late, 2]
                assert np.max(np.abs(x2)) < v_peak, (eps, level, x0)
                assert np.max(np.abs(x1)) <= bound + tol, (eps, level, x0)
                moving += abs(x[-1, 1]) > 1e-6  # REST_VELOCITY: the classifier would not call it at rest
                creep = np.abs(x1) > 1e-3
                if not creep.any():
                    continue
                x1, x2, xh = x1[creep], x2[creep], xh[creep]
                assert np.all(np.sign(x2) == np.sign(xh)) and np.all(np.sign(x1) == -np.sign(xh))
                # xh' = 0: n1 |x1| = c |xh| - L J |v|; x2' = 0: k |xh| + r f_model(xh) = f_actual(v) + (b + L J) |v|.
                # Neglected: J xh' and J x2', the creep's own rates (xh' ~ (n1 / c) v, a fifth of |v|): allowed
                # J max|v|, against the L J |v| term the relations would miss were they wrong (150 times more)
                slack = J * np.max(np.abs(x2))
                a = np.abs(x2)
                assert np.max(np.abs(REC["n1"] * np.abs(x1) - (c * np.abs(xh) - REC["L"] * J * a))) < slack
                model = [sides[0] if h > 0 else sides[1] for h in xh]
                plant = [actual[0] if h > 0 else actual[1] for h in xh]
                f_model = np.array([2 / math.pi * stribeck_curve(abs(h), *m[:3], m[4]) * math.atan(eps * abs(h))
                                    for h, m in zip(xh, model, strict=True)])
                f_plant = np.array([2 / math.pi * stribeck_curve(v, *pl[:3], pl[4]) * math.atan(eps * v) + pl[3] * v
                                    for v, pl in zip(a, plant, strict=True)])
                balance = k * np.abs(xh) + REC["r"] * f_model - f_plant - REC["L"] * J * a
                assert np.max(np.abs(balance)) < slack
            # still creeping at 80 s: every run at eps = 1e6 (about 1e-5 rad/s), some at 1e4 (measured: 2 to 6 of 6)
            assert moving == len(x0s) if eps == 1e6 else moving >= 1, (eps, level, moving)


def test_the_creep_reaches_the_origin_and_approaches_the_nonsmooth_rest_as_eps_grows(default):
    """Creeping is no rest: at eps = 1e4 a run still creeping at 80 s is at the origin by 400 s (the smooth loop's
    only equilibrium). And the limit eps -> inf is the non-smooth loop: the near-rest position after the transient
    (t = 10 s) tends to where the switch model rests from the same state (measured differences 2.1e-3, 3.4e-4,
    3.9e-5 at eps = 1e5, 1e6, 1e7), within the creep allowance at 1e6."""
    x0 = [-0.5, 0.0, 1.0]
    (_, run), = _creep_runs(smooth(default, 1e4), CORNER, [x0], t_end=400.0)
    t, x = run.trajectory.t, run.trajectory.x
    i80 = np.searchsorted(t, 80.0)
    assert abs(x[i80, 1]) > 1e-5 and abs(x[i80, 0]) > 1e-2  # still creeping at the verification's horizon
    assert run.steady.classification == "rest_origin"
    (_, rest), = _creep_runs(default, CORNER, [x0], t_end=20.0)
    assert rest.steady.classification == "rest_set"
    x1_rest = rest.steady.x1_final
    diff = {}
    for eps in (1e5, 1e6):
        (_, run), = _creep_runs(smooth(default, eps), CORNER, [x0], t_end=20.0)
        t, x = run.trajectory.t, run.trajectory.x
        diff[eps] = abs(x[np.searchsorted(t, 10.0), 0] - x1_rest)
    assert diff[1e6] < 0.3 * diff[1e5]
    assert diff[1e6] < dz.creep_tolerance(smooth(default, 1e6), REC, CORNER)


class _Table:
    def __init__(self, rows):
        self.data = {k: [r[k] for r in rows] for k in rows[0]}


def test_check_table_counts_a_creep_only_when_it_creeps(default):
    """The smooth rule on hand-made rows: a creeping run (the classifier's creeping reasons, speed below v_peak,
    the tail's largest |x1| within bound + allowance) passes; the same run swinging (two crossings), too fast, too
    far out, or periodic well inside the bound does not. A non-smooth table never counts a creep."""
    cfg = smooth(default)
    bound = float(dz.error_bound(default, 148.0, 0.8, 0.01, 0.9, 1 + D, 1 + D))
    rec = {**REC, "error_bound": bound}
    levels = [CORNER]
    tol = dz.creep_tolerance(cfg, rec, CORNER)
    v_peak = dz.peak_velocity(dz.drifted(dz.sides_of(cfg)[0], 1 + D, 1 - D), 1e4)
    few = "too few periods in the tail: {} of the mid-level of x1 in the last 40 s; a tail of at least 140 s would"
    base = {"index": 0, "ic": 0, "classification": "unresolved", "x1_final": 0.05, "x1_max_abs": 0.1,
            "x2_final": -5e-4, "reason": few.format("1 crossing"), "message": ""}
    cases = [({}, "creeping"), ({"reason": few.format("0 crossings")}, "creeping"),
             ({"reason": "still converging to rest: the speed's amplitude falls by a factor 0.5 every 10 s"},
              "creeping"),
             ({"x1_max_abs": bound + 0.9 * tol}, "creeping"),
             ({"reason": few.format("2 crossings")}, "unresolved"),
             ({"reason": "still converging to a cycle: the section's state moves by 0.01"}, "unresolved"),
             ({"x2_final": 1.01 * v_peak}, "unresolved"),
             ({"x1_max_abs": bound + 1.1 * tol}, "above_bound"),
             ({"classification": "periodic", "reason": "", "x1_max_abs": 0.01}, "oscillating"),
             ({"classification": "rest_origin", "reason": "", "x1_final": 0.0, "x1_max_abs": 0.0}, None)]
    for change, expected in cases:
        ver = dz.check_table(cfg, rec, levels, _Table([{**base, **change}]))
        counts = {"creeping": ver.creeping, "unresolved": ver.unresolved, "above_bound": ver.above_bound,
                  "oscillating": ver.oscillating}
        assert counts == {k: int(k == expected or (k == "creeping" and expected == "above_bound"))
                          for k in counts}, (change, counts)
        assert ver.ok == (expected in ("creeping", None)), change
        assert ver.tolerance == tol
    ver = dz.check_table(default, rec, levels, _Table([base]))
    assert (ver.creeping, ver.unresolved, ver.ok, ver.tolerance) == (0, 1, False, dz.BOUND_TOL)


def test_smooth_verification_passes_a_creeping_point_and_catches_a_cycle_just_above_r_safe(default, tmp_path):
    """The sweep as design --verify runs it, on smooth friction (eps = 1e4): at the recommendation (r = r_safe =
    0.9) the corner levels come to rest or creep within the bound (the creeping runs' reasons are the ones
    check_table accepts); at r = 0.905, half a percent above r_safe, the corner where every level is 0.9 times the
    model is over-compensated and the loop settles on a cycle of about 0.009 rad (period 1.19 s), well inside the
    bound: the check fails it for oscillating, not for its size."""
    cfg = smooth(default)
    ics = [[0.2, 0.0, 0.0], [0.0, 0.2, 0.0]]
    verdicts = {}
    for r in (0.9, 0.905):
        rec = {**REC, "r": r, "error_bound": float(dz.error_bound(default, 148.0, 0.8, 0.01, r, 1 + D, 1 + D))}
        factors, base, spec = _verification(cfg, rec, dz.box_levels(D, 2), ics)
        out = sweep_runner.run(base, spec, tmp_path / f"s{r}.h5", workers=1)
        verdicts[r] = (dz.check_table(cfg, rec, factors, out.table), out.table.data, rec)
    ok, data, _ = verdicts[0.9]
    assert ok.ok and ok.creeping >= 1 and ok.points == 4, ok
    assert all(dz.creeping(data["reason"][k]) for k in range(4) if data["classification"][k] == "unresolved")
    bad, data, rec = verdicts[0.905]
    assert not bad.ok and bad.oscillating == 2
    assert {tuple(o["drift_factor"]) for o in bad.offenders} == {(1 - D,) * 4}
    for k in (2, 3):  # the second level's two runs
        assert data["classification"][k] == "periodic" and data["period"][k] == pytest.approx(1.19, abs=0.01)
        assert data["x1_max_abs"][k] < 0.1 * rec["error_bound"]


def test_cli_design_on_smooth_friction_verifies(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    res = invoke("design", "--drift", D, *VERIFY_AXES, "--set", "friction.model=smooth", "--set", "friction.eps=1e4",
                 "--set", "friction.treatment=null", "--set", "friction.eta=null", "--verify", 2, "-j", 1, "-o",
                 "s.h5", "--json")
    assert res.exit_code == 0, res.output
    payload = json.loads(res.stdout)
    assert any("non-smooth limit eps -> inf" in n for n in payload["notes"])
    ver = payload["verification"]
    assert ver["ok"] and ver["points"] == 8 and ver["creeping"] >= 1 and ver["unresolved"] == 0
    assert 0 < ver["tolerance"] < 0.2 * ver["bound"] and ver["max_error"] <= ver["bound"]
    res = invoke("design", "--drift", D, *VERIFY_AXES, "--set", "friction.model=smooth", "--set", "friction.eps=1e4",
                 "--set", "friction.treatment=null", "--set", "friction.eta=null", "-o", "t.h5")
    assert res.exit_code == 0 and "note: smooth friction (eps = 10000 s/rad)" in res.stderr
