"""compensation.model: the compensation's own friction model, apart from the plant's (issue 20's limit removed).

Oracles: (1) a model equal to the plant's friction runs on the composed loop and equals the fused thesis loop
(another set of kernels, other coordinates) to integration accuracy; (2) the compensation rules are linear in
the levels at fixed vs, beta (g = (1 - w) Fc + w Fs, w = exp(-(|v|/vs)^beta); (3.1) and (4.2)/(4.52) are g
times a factor free of the levels), so a model a times the plant's Fs and Fc at r = 1 compensates exactly as
the plant's own model at r = a: the run equals the thesis loop's at r = a; scaling Fs alone breaks the identity
(the control that the comparison can fail); (3) an under-compensating model rests off the origin where the exact
model rests at it, on the equilibrium set (5.8)-(5.10) of the equivalent r = a (equilibria.equilibrium_set),
and a model that is no scaling of the plant's rests where the rest condition written out here holds:
(b_obs + L J)|xh| + r g_model(xh) <= Fs_plant, xh = -n1 x1 / (L J + b_obs + n2); (4) bad keys: exit 2, one
message with file:line.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import brentq
from typer.testing import CliRunner

from fricobs import config, experiment
from fricobs import params as P
from fricobs.analysis.equilibria import equilibrium_set
from fricobs.cli import app
from fricobs.model import assemble
from fricobs.model.friction import stribeck_curve

NOMINAL = {"Fs": 0.5429, "Fc": 0.3939, "vs": 0.0753}  # the default config's (Table 2.1's average)
SMOOTH = {"friction.model": "smooth", "friction.eps": 1e4, "friction.treatment": None, "friction.eta": None}
GRID = {"simulation.output_dt": 0.01}
TOL = 1e-8  # rtol 1e-10, atol 1e-12 over ~1000-2000 steps in two coordinate systems: observed <= 1.1e-9


@pytest.fixture(scope="module")
def default():
    return config.load(None)


def scaled(a: float, fs: float | None = None) -> dict:
    """The nominal model with Fs and Fc times ``a`` (Fs times ``fs`` if given)."""
    return {"Fs": NOMINAL["Fs"] * (a if fs is None else fs), "Fc": NOMINAL["Fc"] * a, "vs": NOMINAL["vs"]}


def runs(cfg, plain: dict, with_model: dict, model: dict):
    a = experiment.run(config.override(cfg, plain))
    b = experiment.run(config.override(cfg, {**with_model, "compensation.model": model}))
    return a, b


def gap(a, b) -> np.ndarray:
    """Largest difference of each state on the common output grid."""
    ta, tb = a.trajectory, b.trajectory
    assert np.array_equal(ta.t, tb.t)
    return np.max(np.abs(ta.x - tb.x), axis=0)


def test_record_holds_the_compensation_sets(default):
    p = P.from_config(default)
    assert np.array_equal(p[P.CPOS:P.CPOS + 5], p[P.POS:P.POS + 5])
    assert np.array_equal(p[P.CNEG:P.CNEG + 5], p[P.NEG:P.NEG + 5])
    asym = config.override(default, {"compensation.model": {"positive": {"Fs": 0.6, "Fc": 0.4, "vs": 0.05},
                                                            "negative": {"Fs": 0.5, "Fc": 0.3, "vs": 0.06,
                                                                         "beta": 2.0, "b": 0.1}}})
    p = P.from_config(asym)
    assert p[P.CPOS:P.CPOS + 5].tolist() == [0.6, 0.4, 0.05, 0.0809, 1.0]  # b absent: the plant's (unread)
    assert p[P.CNEG:P.CNEG + 5].tolist() == [0.5, 0.3, 0.06, 0.1, 2.0]
    assert p[P.POS:P.POS + 5].tolist() == [0.5429, 0.3939, 0.0753, 0.0809, 1.0]  # the plant keeps its own


@pytest.mark.parametrize("name,sets", [
    ("switch r=1", {}),
    ("smooth r=1", {**SMOOTH, "simulation.t_end": 5}),
    ("smooth r=0.9", {**SMOOTH, "compensation.r": 0.9, "simulation.t_end": 5}),
])
def test_model_equal_to_the_plant_is_the_thesis_loop(default, name, sets):
    """The same physics on two sets of kernels: the fused loop in error coordinates and the composed loop in
    the layout's own."""
    plain, same = runs(default, {**sets, **GRID}, {**sets, **GRID}, NOMINAL)
    assert assemble.is_thesis_loop(plain.config) and not assemble.is_thesis_loop(same.config)
    assert same.trajectory.layout.names == ("x1", "x2", "xh")
    assert np.all(gap(plain, same) <= TOL)
    assert plain.steady.classification == same.steady.classification


def test_model_equal_to_the_plant_rests_on_the_same_point_under_compensated(default):
    """r = 0.9 (switch): the same rest point of the equilibrium set (the grid's samples near a stick/slip switch
    are compared at the end, where both have come to rest)."""
    plain, same = runs(default, {"compensation.r": 0.9}, {"compensation.r": 0.9}, NOMINAL)
    assert plain.steady.classification == same.steady.classification == "rest_set"
    np.testing.assert_allclose(same.trajectory.x[-1, [0, 2]], plain.trajectory.x[-1, [0, 2]], rtol=0, atol=TOL)


@pytest.mark.parametrize("name,sets,a", [
    ("smooth", {**SMOOTH, "simulation.t_end": 5}, 0.9),
    ("smooth", {**SMOOTH, "simulation.t_end": 5}, 1.05),
    ("switch", {}, 0.95),
])
def test_scaled_model_at_r_1_is_the_plant_model_at_r_a(default, name, sets, a):
    plain, model = runs(default, {**sets, **GRID, "compensation.r": a}, {**sets, **GRID}, scaled(a))
    if name == "smooth":
        assert np.all(gap(plain, model) <= TOL), gap(plain, model)
    else:  # switch: xh on the grid picks up the two runs' slightly different band crossings (1.8e-8 seen)
        assert np.all(gap(plain, model)[:2] <= TOL), gap(plain, model)
        np.testing.assert_allclose(model.trajectory.x[-1], plain.trajectory.x[-1], rtol=0, atol=TOL)
    # control: Fs scaled alone is no such identity (its compensation differs at low speed), and it shows
    other = experiment.run(config.override(default, {**sets, **GRID, "compensation.model": scaled(1.0, fs=a)}))
    assert np.max(gap(plain, other)) > 1e3 * TOL


def test_scaled_asymmetric_model_at_r_1_is_the_plant_model_at_r_a():
    """Table 2.1's two sides (smooth model), each side's levels times a."""
    cfg = config.override(config.load(config.project_configs("thesis") / "table2.1.yaml"),
                          {**SMOOTH, "observer.L": 95.0, "simulation.t_end": 4})
    pos, neg = cfg.friction.sides()
    a = 0.85
    model = {name: {"Fs": s.Fs * a, "Fc": s.Fc * a, "vs": s.vs, "beta": s.beta}
             for name, s in (("positive", pos), ("negative", neg))}
    plain, comp = runs(cfg, {**GRID, "compensation.r": a}, GRID, model)
    assert np.all(gap(plain, comp) <= TOL)


def _outer_rest(side_model, Fs_plant, k, r):
    """The largest |xh| where the rest condition k |xh| + r g_model(xh) <= Fs_plant holds (a scan, then brentq)."""
    Fs, Fc, vs, beta = side_model

    def margin(v):
        return k * v + r * stribeck_curve(v, Fs, Fc, vs, beta) - Fs_plant

    v = np.linspace(0.0, (Fs_plant - r * Fc) / k * 1.01, 200_001)[1:]
    inside = np.flatnonzero(margin(v) <= 0)
    if inside.size == 0:
        return 0.0
    j = inside[-1]
    return brentq(margin, v[j], v[j + 1], xtol=1e-16, rtol=1e-15)


def test_under_compensating_model_rests_on_the_equivalent_equilibrium_set(default):
    """Model 0.8 x the plant's levels at r = 1: the exact model rests at the origin, this one off it, on the
    equilibrium set of the plant's model at r = 0.8, whose extremes a bisection of the rest condition with the
    model's own curve at r = 1 reproduces."""
    a = 0.8
    exact = experiment.run(default)
    under = experiment.run(config.override(default, {"compensation.model": scaled(a)}))
    assert exact.steady.classification == "rest_origin"
    assert under.steady.classification == "rest_set"
    x1 = under.steady.x1_final
    assert abs(x1) > 1e-2
    eq = equilibrium_set(config.override(default, {"compensation.r": a}))
    assert eq.x1_min - 1e-9 <= x1 <= eq.x1_max + 1e-9
    J, L, n1, n2, bo = 0.026, 74.0, 0.4, 0.02, 0.0809
    k = bo + L * J
    v = _outer_rest((NOMINAL["Fs"] * a, NOMINAL["Fc"] * a, NOMINAL["vs"], 1.0), NOMINAL["Fs"], k, 1.0)
    assert v * (k + n2) / n1 == pytest.approx(eq.x1_max_abs, rel=1e-9)


@pytest.mark.parametrize("model,x0", [
    ({"Fs": 0.50, "Fc": 0.30, "vs": 0.09, "beta": 1.5}, [1.0, 0.0, 0.0]),
    ({"Fs": 0.45, "Fc": 0.35, "vs": 0.05}, [-0.6, 0.0, 0.2]),
])
def test_model_of_another_shape_rests_where_the_rest_condition_holds(default, model, x0):
    """A model that is no scaling of the plant's (other vs, beta): no equivalent r exists; the final state must
    satisfy the rest condition with the plant's static level against the model's compensation, within the
    outermost rest point of that condition."""
    run = experiment.run(config.override(default, {"compensation.model": model, "simulation.x0": x0,
                                                   "simulation.t_end": 40}))
    assert run.steady.classification == "rest_set"
    J, L, n1, n2, bo = 0.026, 74.0, 0.4, 0.02, 0.0809
    k = bo + L * J
    x1, xh = run.steady.x1_final, run.steady.xh_final
    assert xh == pytest.approx(-n1 * x1 / (k + n2), rel=1e-6)  # the observer at rest
    g = stribeck_curve(abs(xh), model["Fs"], model["Fc"], model["vs"], model.get("beta", 1.0))
    assert k * abs(xh) + g <= NOMINAL["Fs"] * (1 + 1e-9)
    outer = _outer_rest((model["Fs"], model["Fc"], model["vs"], model.get("beta", 1.0)), NOMINAL["Fs"], k, 1.0)
    assert abs(xh) <= outer * (1 + 1e-9) and outer > 0


@pytest.mark.slow  # long: make test-slow (CI runs it), so that make test stays within 5 minutes
def test_sampled_loop_compensates_with_the_model(default):
    """The digital controller: a model equal to the plant's gives the same bits; the scaled model at r = 1 the
    run at r = a (to rounding: the levels are multiplied before, not after, the curve)."""
    sampled = {"sampling.rate": 1000, "simulation.t_end": 3}
    plain, same = runs(default, sampled, sampled, NOMINAL)
    assert np.array_equal(plain.trajectory.x, same.trajectory.x)
    a = 0.9
    at_a, model = runs(default, {**sampled, "compensation.r": a}, sampled, scaled(a))
    # each sample's compensation is the model's rule (4.2) at that sample's estimate (numpy, the raw numbers)
    smp = model.trajectory.samples
    xh = smp["x"][:, 2]
    moving = xh != 0.0
    rule = np.sign(xh) * stribeck_curve(xh, *(scaled(a)[k] for k in ("Fs", "Fc", "vs")), 1.0)
    np.testing.assert_allclose(smp["compensation"][moving], rule[moving], rtol=1e-14, atol=1e-16)
    np.testing.assert_allclose(model.trajectory.x[-1], at_a.trajectory.x[-1], rtol=0, atol=TOL)
    other = experiment.run(config.override(default, {**sampled, "compensation.model": scaled(1.0, fs=a)}))
    assert np.max(np.abs(other.trajectory.x[-1] - at_a.trajectory.x[-1])) > 1e3 * TOL


cli = CliRunner()
BASE = """plant: {J: 0.026}
friction: {model: nonsmooth, treatment: switch, eta: 1.0e-9,
           Fs: 0.5429, Fc: 0.3939, vs: 0.0753, b: 0.0809, beta: 1}
controller: {n1: 0.4, n2: 0.02}
observer: {L: 74}
compensation:
  r: 1.0
  model: MODEL
"""


@pytest.mark.parametrize("model,line,piece", [
    ("{Fs: 0.5, Fc: 0.4}", 8, "missing compensation model parameter(s) vs"),
    ("{Fs: 0.3, Fc: 0.4, vs: 0.07}", 8, "expected Fs >= Fc > 0"),
    ("{Fs: -0.5, Fc: 0.4, vs: 0.07}", 8, "greater than 0"),
    ("{Fs: 0.5, Fc: 0.4, vs: 0.07, beta: 0.5}", 8, "greater than or equal to 1"),
    ("{Fs: 0.5, Fc: 0.4, vs: 0.07, positive: {Fs: 0.5, Fc: 0.4, vs: 0.07}}", 8, "not both"),
    ("{positive: {Fs: 0.5, Fc: 0.4, vs: 0.07}}", 8, "needs both positive: and negative:"),
    ("{positive: {Fs: 0.5, Fc: 0.4, vs: 0.07}, negative: {Fs: 0.5, vs: 0.07}}", 8, "required key is missing"),
    ("0.5", 8, "valid dictionary"),
])
def test_bad_model_keys_exit_2_with_one_message(tmp_path, model, line, piece):
    path = tmp_path / "bad.yaml"
    path.write_text(BASE.replace("MODEL", model))
    res = cli.invoke(app, ["validate", str(path)])
    assert res.exit_code == 2, res.output
    lines = [x for x in res.stderr.splitlines() if x.strip()]
    assert len(lines) == 1, res.stderr
    assert f"{path}:{line}: compensation.model" in lines[0] and piece in lines[0], lines[0]


def test_misspelt_model_key_is_reported_as_friction_s_are(tmp_path):
    """A misspelt key: the unknown key with its suggestion, then the set it leaves incomplete (friction:'s
    messages do the same)."""
    path = tmp_path / "bad.yaml"
    path.write_text(BASE.replace("MODEL", "{Fss: 0.5, Fc: 0.4, vs: 0.07}"))
    res = cli.invoke(app, ["validate", str(path)])
    assert res.exit_code == 2
    lines = [x for x in res.stderr.splitlines() if x.strip()]
    assert f"{path}:8: compensation.model.Fss: unknown key (did you mean compensation.model.Fs?)" in lines[0]
    assert lines[1:] == [f"error: {path}:8: compensation.model: missing compensation model parameter(s) Fs: expected "
                         "Fs, Fc, vs (and optional b, beta) for a symmetric model, or positive: and negative: sets"]


def test_event_treatment_with_a_model_is_refused_and_analyses_say_why(tmp_path):
    path = tmp_path / "event.yaml"
    path.write_text(BASE.replace("MODEL", "{Fs: 0.5, Fc: 0.4, vs: 0.07}").replace(
        "treatment: switch, eta: 1.0e-9,", "treatment: event,"))
    res = cli.invoke(app, ["validate", str(path)])
    assert res.exit_code == 2
    lines = [x for x in res.stderr.splitlines() if x.strip()]
    assert len(lines) == 1 and "compensation.model" in lines[0] and "event treatment" in lines[0], res.stderr
    # a sampled-data loop runs it: the plant's exact stick/slip, the digital compensation by the model
    ok = cli.invoke(app, ["validate", str(path), "--set", "sampling.rate=1000"])
    assert ok.exit_code == 0, ok.output
    # the equilibrium-set analysis covers the plant's own model only: one message, exit 2
    good = tmp_path / "good.yaml"
    good.write_text(BASE.replace("MODEL", "{Fs: 0.5, Fc: 0.4, vs: 0.07}"))
    res = cli.invoke(app, ["equilibrium-set", str(good)])
    assert res.exit_code == 2
    lines = [x for x in res.stderr.splitlines() if x.strip()]
    assert len(lines) == 1 and "compensation.model" in lines[0], res.stderr


def test_lugre_plant_compensates_with_the_model(default):
    """A LuGre plant (composed loop either way) with the smooth compensation (3.1): the scaled model at r = 1 is
    the plant's Stribeck curve at r = a, and an equal model changes nothing."""
    lugre = {"friction.model": "lugre", "friction.treatment": None, "friction.eta": None, "friction.sigma0": 1e4,
             "friction.sigma1": 2.0, "compensation.law": "smooth", "compensation.eps": 1e4,
             "simulation.t_end": 3, "simulation.x0": [1.0, 0.0, 0.0, 0.0], **GRID}
    a = 0.9
    plain, same = runs(default, lugre, lugre, NOMINAL)
    assert same.trajectory.layout.names == ("x1", "x2", "z", "xh")
    assert np.all(gap(plain, same) <= 1e-12)  # the same kernels and numbers: equal to rounding
    at_a, model = runs(default, {**lugre, "compensation.r": a}, lugre, scaled(a))
    assert np.all(gap(at_a, model) <= TOL), gap(at_a, model)
    assert np.max(gap(plain, model)) > 1e3 * TOL
