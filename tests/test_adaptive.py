"""Drifting friction and adaptive compensation (issue 30): the drifting plant against an integration written
here from the equations, the adaptive law's invariants, its convergence on a hunting loop, its bounds, and the
zero-gain run equal to the fixed compensation's bit for bit."""

from __future__ import annotations

import math

import h5py
import numpy as np
import pytest
from scipy.integrate import solve_ivp

import fricobs
from conftest import ASYM_YAML, FIG413_YAML
from fricobs import config, engine, experiment
from fricobs import params as P
from fricobs.errors import UserError
from fricobs.model import adaptive

OVER = f"compensation.model={{Fs: {1.25 * 0.5429!r}, Fc: {1.25 * 0.3939!r}, vs: 0.0753}}"  # 25 % above the plant
SMOOTH_YAML = FIG413_YAML.replace("{model: nonsmooth, treatment: switch, eta: 1.0e-9,", "{model: smooth, eps: 100,")
WARMUP = '{shape: warmup, tau: 30, Fs: 0.8, Fc: 0.8}'


def load(text: str, *sets: str):
    return config.loads(text, "<test>", list(sets))


# ----------------------------------------------------------------------------------- the drifting plant


def oracle_field(cfg):
    """The loop with smooth friction and a drift, written from the equations (docs/adaptive.md), numpy only:
    the plant's levels drift, the compensation keeps the configured ones."""
    fr, d = cfg.friction, cfg.friction.drift
    J, n1, n2, L, r = cfg.plant.J, cfg.controller.n1, cfg.controller.n2, cfg.observer.L, cfg.compensation.r
    b_obs = cfg.observer_b()

    k_fs, k_fc, k_b = (1.0 if k is None else k for k in (d.Fs, d.Fc, d.b))  # the contract's default factor 1

    def s_of(t):
        return 1.0 - math.exp(-t / d.tau) if d.shape == "warmup" else math.sin(2 * math.pi * t / d.tau)

    def friction(v, Fs, Fc):
        return 2 / math.pi * (Fc + (Fs - Fc) * math.exp(-((abs(v) / fr.vs) ** fr.beta))) * math.atan(fr.eps * v)

    def f(t, x):
        x1, x2, xh = x
        s = s_of(t)
        uc = -n1 * x1 - n2 * xh
        u = uc + r * friction(xh, fr.Fs, fr.Fc)
        b = fr.b * (1 + (k_b - 1) * s)
        dx2 = (u - b * x2 - friction(x2, fr.Fs * (1 + (k_fs - 1) * s), fr.Fc * (1 + (k_fc - 1) * s))) / J
        dxh = (uc - b_obs * xh) / J + L * (x2 - xh)
        return [x2, dx2, dxh]

    return f


@pytest.mark.parametrize("drift", ["{shape: sine, tau: 3.5, Fs: 0.6, Fc: 0.75, b: 1.5}", WARMUP])
def test_drifting_plant_equals_an_integration_of_its_equations(drift, monkeypatch):
    """Over chunks of the engine (shortened here to 2.5 s, so that the drift must read the global time
    across four restarts of the local time) the drifting loop is solve_ivp's integration of the equations:
    both at rtol 1e-11, so 1e-8 rad / rad/s is tens of their error estimates."""
    monkeypatch.setattr(engine, "CHUNK_SPAN", 2.5)
    cfg = load(SMOOTH_YAML, f"friction.drift={drift}", "simulation.t_end=10", "simulation.output_dt=0.5",
               "simulation.rtol=1e-11", "simulation.atol=1e-13", "compensation.r=0.9", "simulation.method=radau5")
    tr = engine.simulate(cfg)
    ref = solve_ivp(oracle_field(cfg), (0, 10), cfg.simulation.x0, method="DOP853", rtol=1e-11, atol=1e-13,
                    t_eval=tr.t)
    np.testing.assert_allclose(tr.x, ref.y.T, atol=1e-8)
    # the friction column is the drifting friction at each row (not the nominal one)
    s = cfg.friction.levels_at(tr.t)
    assert np.all(s["Fs+"] == s["Fs-"]) and abs(s["Fs+"][0] - cfg.friction.Fs) < 1e-15
    fr = cfg.friction
    expect = [2 / math.pi * (fc + (fs - fc) * math.exp(-abs(v) / fr.vs)) * math.atan(fr.eps * v)
              for v, fs, fc in zip(tr.state("x2"), s["Fs+"], s["Fc+"], strict=True)]
    np.testing.assert_allclose(tr.friction, expect, rtol=1e-12, atol=1e-15)


def test_drift_of_both_sides_and_of_lugre():
    """Each side's levels drift by the same factor (asymmetric friction); a LuGre plant drifts too: its
    steady sliding friction follows the drifted Stribeck curve."""
    cfg = load(ASYM_YAML, "friction.treatment=switch", "friction.eta=1e-9",
               "friction.drift={shape: sine, tau: 8, Fs: 0.9, Fc: 0.95}")
    p = P.from_config(cfg)
    q = adaptive.drifted(2.0, P.frozen(p))
    k = math.sin(2 * math.pi * 2.0 / 8)
    for off in (P.POS, P.NEG):
        assert q[off + P.FS] == pytest.approx(p[off + P.FS] * (1 - 0.1 * k), rel=1e-15)
        assert q[off + P.FC] == pytest.approx(p[off + P.FC] * (1 - 0.05 * k), rel=1e-15)
        assert q[off + P.VS] == p[off + P.VS]
    for off in (P.CPOS, P.CNEG):  # the compensation keeps its levels
        assert q[off + P.FS] == p[off + P.FS]
    lugre = load(FIG413_YAML, "friction.model=lugre", "friction.treatment=null", "friction.eta=null",
                 "friction.sigma0=1000", "friction.drift={shape: warmup, tau: 0.5, Fs: 0.7, Fc: 0.7}",
                 "simulation.t_end=3", "compensation.r=0", "controller.n1=0.4",
                 "simulation.x0=[0, 2.0, 2.0, 0]")
    tr = engine.simulate(lugre)
    assert tr.status == 1 and tr.layout.names == ("x1", "x2", "z", "xh")


def test_drift_validation_names_when_fs_falls_below_fc():
    """The time named is where 0.5429 (1 - 0.5 s(t)) falls to 0.3939: s = 2 (1 - 0.3939/0.5429), t = -tau
    log(1 - s) = 7.9607 s, to the check's grid (t_end / 20000 = 1 ms)."""
    with pytest.raises(UserError, match=r"Fs < Fc from t = [\d.]+ s") as err:
        load(FIG413_YAML, "friction.drift={shape: warmup, tau: 10, Fs: 0.5}")
    t_named = float(str(err.value).split("from t = ")[1].split(" s")[0])
    assert abs(t_named + 10 * math.log(1 - 2 * (1 - 0.3939 / 0.5429))) <= 1e-3 + 1e-6
    with pytest.raises(UserError, match=r"Fs < Fc \(negative set\)"):
        load(ASYM_YAML, "friction.drift={shape: sine, tau: 40, Fs: 0.7, Fc: 1.0}")
    # within the run's time it holds: accepted (t_end 1 s, tau 100 s)
    load(FIG413_YAML, "friction.drift={shape: warmup, tau: 100, Fs: 0.5}", "simulation.t_end=1")
    # the continuous exact stick/slip drifts too (tests/test_event_drift.py), but does not adapt yet
    assert load(ASYM_YAML, "friction.drift={tau: 10}").friction.law == "event"
    with pytest.raises(UserError, match="event treatment"):
        load(ASYM_YAML, "friction.drift={tau: 10}", "compensation.adapt={}")


# ----------------------------------------------------------------------------------- the adaptive law


def test_zero_gain_is_the_fixed_compensation_bit_for_bit():
    fixed = engine.simulate(load(FIG413_YAML, f"friction.drift={WARMUP}", "simulation.t_end=8"))
    inert = engine.simulate(load(FIG413_YAML, f"friction.drift={WARMUP}", "simulation.t_end=8",
                                 "compensation.adapt={gain: 0}"))
    assert inert.layout.names == ("x1", "x2", "xh", "eh", "theta.Fs", "theta.Fc")
    for name in ("t", "e", "u", "uc", "friction", "compensation", "mode"):
        assert np.array_equal(getattr(inert, name), getattr(fixed, name)), name
    assert np.array_equal(inert.x[:, :3], fixed.x)
    assert np.all(inert.x[:, 3:] == [0.0, 1.0, 1.0])


def test_adaptive_compensation_with_held_factors_is_the_scaled_fixed_compensation():
    """Zero gains with factors 0.9 at the start: the adaptive kernel's compensation (the regressor times the
    factors) is the fixed rule with levels 0.9 Fs, 0.9 Fc (compensation.model), to the integrators'
    accuracy (the adaptive run steps three more states, so its steps differ)."""
    fr = FIG413_YAML
    a = engine.simulate(load(fr, "compensation.adapt={gain: 0}", "simulation.x0=[1, 0, 0, 0, 0.9, 0.9]",
                             "simulation.t_end=10"))
    b = engine.simulate(load(fr, f"compensation.model={{Fs: {0.9 * 0.5429!r}, Fc: {0.9 * 0.3939!r}, vs: 0.0753}}",
                             "simulation.t_end=10"))
    assert np.all(a.x[:, 4:] == 0.9)
    assert abs(a.x[-1, 0] - b.x[-1, 0]) < 1e-7 and abs(a.x[-1, 2] - b.x[-1, 2]) < 1e-6


def test_exact_estimates_stay_put_with_constant_friction():
    """No drift, factors 1 and e(0) = 0: e stays at rounding level, so eh and the factors do too (the
    gradient is e times the regressor)."""
    tr = engine.simulate(load(SMOOTH_YAML, "compensation.adapt={gain: 50}", "simulation.x0=[1, 0, 0]",
                              "simulation.t_end=10"))
    assert np.max(np.abs(tr.state("eh"))) < 1e-10
    assert np.max(np.abs(tr.x[:, 4:] - 1.0)) < 1e-10


@pytest.fixture(scope="module")
def hunting():
    """The hunting loop of chapter 5 made by a compensation 25 % above the plant's levels (r = 1), with and
    without adaptation (its defaults)."""
    over = OVER
    fixed = experiment.run(load(FIG413_YAML, over, "simulation.t_end=120"))
    adapted = experiment.run(load(FIG413_YAML, over, "simulation.t_end=120", "compensation.adapt={}"))
    return fixed, adapted


def test_adaptation_stops_the_hunting_and_finds_the_levels(hunting):
    """The over-compensated loop hunts (a limit cycle); with adaptation the factors converge to the plant's
    levels over the compensation's, 0.8: Fs to 0.1 % (the hunting excites its regressor, the Stribeck
    peak, on every reversal), Fc to 5 % (its regressor, the sliding part, is excited only while the
    oscillation lasts, which the adaptation itself ends), and the position settles within 2 mrad."""
    fixed, adapted = hunting
    t = fixed.trajectory.t
    assert fixed.summary["classification"] == "periodic"
    assert np.ptp(fixed.trajectory.state("x1")[t > 60]) > 0.5
    tr = adapted.trajectory
    assert abs(tr.state("theta.Fs")[-1] - 0.8) < 1e-3
    assert abs(tr.state("theta.Fc")[-1] - 0.8) < 0.05
    assert np.max(np.abs(tr.state("x1")[tr.t > 90])) < 2e-3
    assert adapted.summary["classification"] != "periodic"


def test_projection_keeps_the_factors_in_their_bounds():
    """A lower bound above the plant's level: the factor stops at it, and the factors written (those the
    compensation uses) never leave the bounds."""
    over = OVER
    tr = engine.simulate(load(FIG413_YAML, over, "simulation.t_end=40",
                              "compensation.adapt={lower: 0.9, gain: 100}"))
    th = tr.x[:, 4:]
    assert th.min() >= 0.9 and th.max() <= 1.0
    assert np.any(th[:, 0] < 0.9 + 1e-6)  # it got there


def test_adapt_config_keys_and_refusals():
    cfg = load(FIG413_YAML, "compensation.adapt={gain_Fc: 3, bandwidth: 500}")
    assert cfg.simulation.x0 == [1.0, 0.0, 0.0, 0.0, 1.0, 1.0]
    p = P.from_config(cfg)
    # the default gain: the factors' rate 1/25 of the observer error's, (J L + b)(L + b/J) / (25 r^2 Fs^2)
    rule = (0.026 * 74 + 0.0809) * (74 + 0.0809 / 0.026) / (25 * 0.5429**2)
    assert p[P.GAMMA_S] == pytest.approx(rule, rel=1e-14) and 20 < rule < 22
    assert (p[P.GAMMA_C], p[P.ADAPT_LP]) == (3.0, 500.0)
    assert P.from_config(load(FIG413_YAML, "compensation.adapt={}"))[P.ADAPT_LP] == config.ADAPT_BANDWIDTH * 74
    with pytest.raises(UserError, match="lower"):
        load(FIG413_YAML, "compensation.adapt={lower: 1.2}")
    with pytest.raises(UserError, match="expected six numbers"):
        load(FIG413_YAML, "compensation.adapt={}", "simulation.x0=[1, 0, 0, 0]")
    with pytest.raises(UserError, match="event treatment"):
        load(ASYM_YAML, "compensation.adapt={}")


def test_result_file_holds_estimates_and_true_levels(tmp_path):
    cfg = load(FIG413_YAML, f"friction.drift={WARMUP}", "compensation.adapt={}", "simulation.t_end=5")
    run = experiment.run(cfg)
    path = tmp_path / "a.h5"
    fricobs.save(run, path)
    with h5py.File(path) as f:
        t = f["trajectory/t"][()]
        fs = f["friction_levels/Fs+"][()]
        np.testing.assert_allclose(fs, 0.5429 * (1 - 0.2 * -np.expm1(-t / 30)), rtol=1e-14)
        assert "theta.Fs" in f["trajectory/x"].attrs["states"]


# ----------------------------------------------------------------------------------- the digital loop


@pytest.mark.slow  # long: make test-slow (CI runs it), so that make test stays within 5 minutes
def test_sampled_drifting_adaptive_loop_equals_a_hand_written_one():
    """The digital loop (docs/model.md, 'The sampled-data loop', Euler observer) with a drifting plant and the
    adaptation discretized at the sample rate (docs/adaptive.md), written here sample by sample from the equations,
    the plant between samples by solve_ivp with u held: the samples agree to the integrators' accuracy (both at
    rtol 1e-11)."""
    cfg = load(SMOOTH_YAML, "friction.drift={shape: sine, tau: 1.5, Fs: 0.7, Fc: 0.8, b: 1.3}",
               "compensation.adapt={gain: 40, lower: 0.6}", "sampling={rate: 100, observer: euler}",
               "simulation.t_end=2", "simulation.rtol=1e-11", "simulation.atol=1e-13")
    tr = engine.simulate(cfg)
    fr, d = cfg.friction, cfg.friction.drift
    J, n1, n2, L, r = cfg.plant.J, cfg.controller.n1, cfg.controller.n2, cfg.observer.L, cfg.compensation.r
    bo, h = cfg.observer_b(), 0.01
    p = P.from_config(cfg)
    gs, a, lo, hi = p[P.GAMMA_S], p[P.ADAPT_LP], 0.6, 1.0

    def level(t, k):
        return 1 + (k - 1) * math.sin(2 * math.pi * t / d.tau)

    def stribeck(v, Fs, Fc):
        return Fc + (Fs - Fc) * math.exp(-abs(v) / fr.vs)

    def plant(t, x, u):
        f = 2 / math.pi * stribeck(x[1], fr.Fs * level(t, d.Fs), fr.Fc * level(t, d.Fc)) * math.atan(fr.eps * x[1])
        return [x[1], (u - fr.b * level(t, d.b) * x[1] - f) / J]

    x = np.array(cfg.simulation.x0[:2], float)
    z = cfg.simulation.x0[2] - L * x[0]
    ya, ths, thc = x[0], 1.0, 1.0
    rows = []
    for k in range(201):
        y = x[0]
        xh = z + L * y
        uc = -n1 * y - n2 * xh
        at, e = 2 / math.pi * math.atan(fr.eps * xh), math.exp(-abs(xh) / fr.vs)
        phs, phc = fr.Fs * e * at, fr.Fc * (1 - e) * at
        u = uc + r * (ths * phs + thc * phc)
        eh = a * (y - ya)
        rows.append([x[0], x[1], xh, eh, ths, thc])
        if k == 200:
            break
        x = solve_ivp(plant, (k * h, (k + 1) * h), x, args=(u,), method="DOP853", rtol=1e-11, atol=1e-13).y[:, -1]
        z = z + h * (-L * xh + (uc - bo * xh) / J)
        target = y + xh / a
        ya = target - (target - ya) * math.exp(-a * h)
        ths = min(max(ths - h * gs * r * phs * eh, lo), hi)
        thc = min(max(thc - h * gs * r * phc * eh, lo), hi)
    ref = np.array(rows)
    got = tr.samples["x"]
    assert tr.layout.names[3:] == ("eh", "theta.Fs", "theta.Fc")
    np.testing.assert_allclose(got, ref, atol=1e-8)
    assert np.ptp(ref[:, 4]) > 1e-3  # the factors moved: the comparison covers the law


def test_bounds_hold_on_the_noisy_digital_loop():
    """Quantization and noise make the factors drift with the continuous loop's settings (bandwidth 5 L, no dead
    zone; docs/adaptive.md, the study's noise question): they reach the lower bound and stay exactly on it or
    inside. The digital loop's defaults (bandwidth L, a dead zone of four noise deviations) keep them near 1."""
    path = config.project_configs("adaptive") / "sampled-noise.yaml"
    drifting = engine.simulate(config.load(path, ["simulation.t_end=60",
                                                  "compensation.adapt={bandwidth: 370, dead_zone: 0}"]))
    th = [drifting.layout.column(drifting.samples["x"], n) for n in ("theta.Fs", "theta.Fc")]
    for f in th:
        assert f.min() >= 0.5 and f.max() <= 1.0
    assert min(f.min() for f in th) == 0.5
    cfg = config.load(path, ["simulation.t_end=60"])
    assert P.from_config(cfg)[P.ADAPT_DEAD] == pytest.approx(4 * 74 * math.sqrt(2e-5**2 + 1e-8 / 12), rel=1e-12)
    kept = engine.simulate(cfg)
    assert min(kept.layout.column(kept.samples["x"], n).min() for n in ("theta.Fs", "theta.Fc")) > 0.95


def test_design_recommends_an_adaptive_alternative():
    """Beside the safe r, design recommends r = 1 with the adaptation bounded to [1 - drift, 1] at the default
    gain of the recommended L (the rule of docs/adaptive.md), and the config it prints validates."""
    from fricobs.analysis import design as dz

    cfg = load(FIG413_YAML)
    rec = dz.design(cfg, 0.1).recommended
    ad = rec["adapt"]
    L = rec["L"]
    assert ad["lower"] == pytest.approx(0.9) and ad["upper"] == 1.0 and ad["r"] == 1.0
    assert ad["gain"] == pytest.approx((0.026 * L + 0.0809) * (L + 0.0809 / 0.026) / (25 * 0.5429**2), rel=1e-12)
    adapted = load(FIG413_YAML, f"observer.L={L}", ad["yaml"].replace("compensation: ", "compensation="))
    assert adapted.compensation.adapt.lower == pytest.approx(0.9)


@pytest.mark.slow  # long: make test-slow (CI runs it), so that make test stays within 5 minutes
def test_quick_study_answers_each_question(tmp_path):
    """``make adaptive`` in its quick form: REPORT.md with one answer per question, each with a number, and the
    warm-up answer read off its own table (the adaptive run within the band, the fixed r = 1 run not)."""
    from fricobs.studies import adaptive as study

    path = study.run_all(tmp_path, quick=True, progress=lambda msg: None)
    text = path.read_text()
    rows = [line for line in text.splitlines() if line.startswith("| ") and "[" in line.split("|")[-2]]
    assert len(rows) == len(study.NAMES)
    for row in rows:
        assert any(ch.isdigit() for ch in row.split("|")[2])
    table = text[text.index("## warmup"):text.index("## gains")]
    cells = {line.split("|")[1].strip(): line.split("|") for line in table.splitlines() if line.startswith("| ")}
    assert float(cells["adaptive (adapt: {})"][3]) <= study.BAND < float(cells["fixed, r = 1"][3])
    assert (tmp_path / "warmup-adaptation.png").exists()


# ----------------------------------------------------------------------------------- arms, per joint


def _one_link_chain(text: str, *sets: str):
    """``text``'s link and the same link as a one-link chain (I + m lc^2 = J), with ``sets`` on both."""
    import yaml

    link = load(text, *sets)
    data = yaml.safe_load(text)
    data["plant"] = {"kind": "chain", "links": [{"m": 1.0, "l": 0.3, "lc": 0.1, "I": link.plant.J - 0.01}]}
    return link, load(yaml.safe_dump(data), *sets)


@pytest.mark.slow  # long: make test-slow (CI runs it), so that make test stays within 5 minutes
def test_one_link_chain_drifts_and_adapts_as_the_link():
    """The arm's drift (each joint's levels written into its record per evaluation) and adaptation (per joint,
    default gain by the rule with M_ii) on a one-link chain are the one-link loop's: the arm kernels (rigid-body
    terms, error coordinates) against the composed loop (estimate coordinates), both at rtol 1e-12: 1e-8 is
    hundreds of their error estimates, far below the motion (0.1 rad) and the factors' change (0.1)."""
    sets = (f"friction.drift={WARMUP}", "compensation.adapt={upper: 1.5}", "simulation.t_end=12",
            "simulation.output_dt=0.5", "simulation.rtol=1e-12", "simulation.atol=1e-14", "compensation.r=0.95")
    link, chain = _one_link_chain(SMOOTH_YAML, *sets)
    a, b = engine.simulate(link), engine.simulate(chain)
    assert b.layout.names == ("x1.j1", "x2.j1", "xh.j1", "eh.j1", "theta.Fs.j1", "theta.Fc.j1")
    assert np.array_equal(a.t, b.t)
    np.testing.assert_allclose(b.x, a.x, atol=1e-8)
    assert np.ptp(a.state("theta.Fs")) > 5e-3  # the factor moved (by 0.0099): the comparison covers the law
    np.testing.assert_allclose(b.friction[:, 0], a.friction, atol=1e-8)


def test_arm_with_zero_gain_is_the_fixed_arm_bit_for_bit():
    text = config.project_configs("arm") / "two-link.yaml"
    fixed = engine.simulate(config.load(text, ["simulation.t_end=2", f"friction.drift={WARMUP}"]))
    inert = engine.simulate(config.load(text, ["simulation.t_end=2", f"friction.drift={WARMUP}",
                                               "compensation.adapt={gain: 0}"]))
    assert inert.layout.names[6:] == ("eh.shoulder", "eh.elbow", "theta.Fs.shoulder", "theta.Fs.elbow",
                                      "theta.Fc.shoulder", "theta.Fc.elbow")
    assert np.array_equal(inert.x[:, :6], fixed.x) and np.array_equal(inert.u, fixed.u)
    assert np.all(inert.x[:, 6:8] == 0.0) and np.all(inert.x[:, 8:] == 1.0)


def test_arm_drift_validation_names_the_joint():
    text = (config.project_configs("arm") / "two-link.yaml").read_text()
    with pytest.raises(UserError, match=r"Fs < Fc \(joint elbow\) from t = "):
        load(text, "friction.joints={elbow: {drift: {tau: 10, Fs: 0.5}}}")


@pytest.mark.slow  # (compiles the sampled arm with its adaptation: about 90 s here)
def test_sampled_one_link_chain_adapts_as_the_sampled_link():
    """The digital arm's per-joint adaptation and drift (records' time origin per interval) on a one-link chain
    are the digital link's (Euler observer on both): the samples agree to the integrators' accuracy."""
    sets = (f"friction.drift={WARMUP}", "compensation.adapt={gain: 30}", "simulation.t_end=6",
            "sampling={rate: 200, observer: euler}", "simulation.rtol=1e-11", "simulation.atol=1e-13")
    link, chain = _one_link_chain(FIG413_YAML, *sets)
    a, b = engine.simulate(link), engine.simulate(chain)
    np.testing.assert_allclose(b.samples["x"], a.samples["x"], atol=1e-8)
    assert np.ptp(a.samples["x"][:, 4]) > 0.02


def test_sampled_event_treatment_drifts_like_the_switch_model():
    """The sampled loop's exact stick/slip with a drifting friction (the stick test at the drifted static level,
    the slip phases at the drifted curve) agrees with the switch model's band (eta = 1e-9) to 1e-8, and the
    drift matters (0.4 rad against the run without it)."""
    base = load(FIG413_YAML, "friction.treatment=event", "friction.eta=null", "sampling={rate: 1000}",
                "friction.drift={tau: 5, Fs: 0.8, Fc: 0.8}", "simulation.t_end=10")
    a = engine.simulate(base)
    b = engine.simulate(config.override(base, {"friction.treatment": "switch", "friction.eta": 1e-9}))
    c = engine.simulate(config.override(base, {"friction.drift": None}))
    assert np.max(np.abs(a.samples["x"][:, 0] - b.samples["x"][:, 0])) < 1e-8
    assert np.max(np.abs(a.samples["x"][:, 0] - c.samples["x"][:, 0])) > 0.1


# ----------------------------------------------------------------------------------- a table of measured levels

LEVELS_CSV = "t,Fs,Fc\n0,0.5429,0.3939\n2,0.50,0.37\n5,0.45,0.335\n30,0.44,0.33\n"


def test_table_drift_equals_an_integration_of_the_interpolated_levels(tmp_path, monkeypatch):
    """``shape: table``: the levels of a CSV interpolated linearly in time (held beyond its last row). The
    engine's chunks (2.5 s here) and the table's knots (2 s, 5 s) interleave; against solve_ivp on the same
    equations with numpy's interpolation of the raw table, both at rtol 1e-11."""
    monkeypatch.setattr(engine, "CHUNK_SPAN", 2.5)
    (tmp_path / "levels.csv").write_text(LEVELS_CSV)
    path = tmp_path / "table.yaml"
    path.write_text(SMOOTH_YAML)
    cfg = config.load(path, ["friction.drift={shape: table, file: levels.csv}", "simulation.t_end=8",
                             "simulation.output_dt=0.5", "simulation.rtol=1e-11", "simulation.atol=1e-13",
                             "compensation.r=0.9", "simulation.x0=[1.0, 0.0, 0.3]"])
    tr = engine.simulate(cfg)
    table = np.loadtxt(tmp_path / "levels.csv", delimiter=",", skiprows=1)
    fr = cfg.friction
    J, n1, n2, L, r, bo = cfg.plant.J, 0.4, 0.02, 74.0, 0.9, cfg.observer_b()

    def g(v, Fs, Fc):
        return Fc + (Fs - Fc) * math.exp(-abs(v) / fr.vs)

    def f(t, x):
        x1, x2, xh = x
        Fs, Fc = np.interp(t, table[:, 0], table[:, 1]), np.interp(t, table[:, 0], table[:, 2])
        uc = -n1 * x1 - n2 * xh
        u = uc + r * 2 / math.pi * g(xh, fr.Fs, fr.Fc) * math.atan(fr.eps * xh)
        dx2 = (u - fr.b * x2 - 2 / math.pi * g(x2, Fs, Fc) * math.atan(fr.eps * x2)) / J
        return [x2, dx2, (uc - bo * xh) / J + L * (x2 - xh)]

    ref = solve_ivp(f, (0, 8), cfg.simulation.x0, method="DOP853", rtol=1e-11, atol=1e-13, t_eval=tr.t)
    np.testing.assert_allclose(tr.x, ref.y.T, atol=1e-8)
    fs = np.interp(tr.t, table[:, 0], table[:, 1])
    expect = [2 / math.pi * g(v, a, np.interp(t, table[:, 0], table[:, 2])) * math.atan(fr.eps * v)
              for t, v, a in zip(tr.t, tr.state("x2"), fs, strict=True)]
    np.testing.assert_allclose(tr.friction, expect, rtol=1e-12, atol=1e-15)
    run = experiment.run(cfg)
    fricobs.save(run, tmp_path / "t.h5")
    with h5py.File(tmp_path / "t.h5") as h:
        np.testing.assert_allclose(h["friction_levels/Fs+"][()], np.interp(h["trajectory/t"][()], *table[:, :2].T),
                                   rtol=1e-14)


def test_sampled_table_drift_switches_pieces_at_the_samples(tmp_path):
    """The digital loop with a table whose knots lie on sample times: each chunk runs its piece, so the samples
    equal a run whose drift is one piece at a time written as the same table cut at the knot (the pause at a
    knot leaves the samples as one call gives them)."""
    (tmp_path / "levels.csv").write_text(LEVELS_CSV)
    path = tmp_path / "table.yaml"
    path.write_text(FIG413_YAML)
    sets = ["friction.drift={shape: table, file: levels.csv}", "simulation.t_end=6", "sampling={rate: 100}",
            "compensation.r=0.9"]
    a = engine.simulate(config.load(path, sets))
    # the same levels as a warm-up drift cannot be written; a table with a redundant knot between two must give
    # the same samples (the knot splits a chunk, the levels are the same line)
    (tmp_path / "levels.csv").write_text(LEVELS_CSV.replace("5,0.45,0.335\n", "3.5,0.475,0.3525\n5,0.45,0.335\n"))
    b = engine.simulate(config.load(path, sets))
    np.testing.assert_allclose(b.samples["x"], a.samples["x"], atol=1e-12)
    assert np.ptp(a.samples["x"][:, 0]) > 0.1


def test_table_drift_validation(tmp_path):
    (tmp_path / "bad.csv").write_text("t,Fs,Fc\n0,0.5429,0.3939\n0,0.5,0.37\n")
    (tmp_path / "cross.csv").write_text("t,Fs,Fc\n0,0.5429,0.3939\n4,0.39,0.3939\n")
    path = tmp_path / "c.yaml"
    path.write_text(FIG413_YAML)
    with pytest.raises(UserError, match="t must increase"):
        config.load(path, ["friction.drift={shape: table, file: bad.csv}"])
    with pytest.raises(UserError, match=r"Fs < Fc from t = 3\.8"):  # 0.5429 - 0.1529 t/4 = 0.3939 at t = 3.898
        config.load(path, ["friction.drift={shape: table, file: cross.csv}"])
    with pytest.raises(UserError, match="shape: table reads the levels from its file"):
        config.load(path, ["friction.drift={shape: table, file: bad.csv, tau: 3}"])
    with pytest.raises(UserError, match="cannot read"):
        config.load(path, ["friction.drift={shape: table, file: missing.csv}"])
