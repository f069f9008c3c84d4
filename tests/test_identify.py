"""fricobs identify: the friction fit of section 2.4 (Table 2.1), its uncertainty, its data files, and the
virtual identification experiments.

Oracles: data generated from known parameters (noise-free: recovered to rounding; with noise: inside the
reported intervals, and a Monte Carlo check that the standard errors are the spread of the estimates and
the 95 % intervals cover the truth about 95 % of the time); the mean of the break-away ramps; Table 2.1
itself for the virtual experiments (noise-free encoder: inside the reported intervals; the thesis's
encoder: to the table's printed digits, in the chapter run and the slow test).
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from typer.testing import CliRunner

import fricobs
from conftest import NEGATIVE, POSITIVE
from fricobs import config
from fricobs.cli import app
from fricobs.errors import UserError
from fricobs.identify import data, fit, virtual

runner = CliRunner()
KEYS = fit.PARAMS
POS = dict(zip(KEYS, POSITIVE, strict=True))
NEG = dict(zip(KEYS, NEGATIVE, strict=True))


def invoke(*args):
    result = runner.invoke(app, [str(a) for a in args])
    if result.exception is not None and not isinstance(result.exception, SystemExit):
        raise result.exception
    return result


def synthetic(true: dict, v: np.ndarray, noise: float, rng) -> np.ndarray:
    return fit.model(v, true["Fs"], true["Fc"], true["vs"], true["b"], true["beta"]) + noise * rng.standard_normal(
        v.size)


def write_steady(path, pos, neg, v, noise=0.0, seed=0):
    rng = np.random.default_rng(seed)
    rows = [(x, t) for x, t in zip(v, synthetic(pos, v, noise, rng), strict=True)]
    rows += [(-x, -t) for x, t in zip(v, synthetic(neg, v, noise, rng), strict=True)]
    path.write_text("velocity,torque\n" + "".join(f"{float(x)!r},{float(t)!r}\n" for x, t in rows))
    return path


def test_default_config_is_table_2_1_average():
    """The packaged default's friction is the average column of Table 2.1 (the design examples start there)."""
    from conftest import AVERAGE

    pos, neg = config.load(None).friction.sides()
    assert pos.as_tuple() == neg.as_tuple() == AVERAGE
    assert all(abs(0.5 * (p + n) - a) <= 5.01e-5 for p, n, a in zip(POSITIVE, NEGATIVE, AVERAGE, strict=True))


@pytest.mark.parametrize("beta", [1.0, 1.6])
def test_noise_free_data_are_recovered_exactly(beta):
    true = {**POS, "beta": beta}
    v = np.geomspace(0.005, 2.0, 25)
    res = fit.fit_side(v, synthetic(true, v, 0.0, np.random.default_rng(0)), "positive")
    for k in KEYS:
        assert res.values[k] == pytest.approx(true[k], rel=1e-7, abs=1e-9), k
    assert res.rms_residual < 1e-10


def test_noisy_data_inside_the_reported_intervals(tmp_path):
    v = np.geomspace(0.005, 2.0, 30)
    path = write_steady(tmp_path / "steady.csv", POS, NEG, v, noise=0.002, seed=3)
    ident = fit.identify(data.read_steady(path))
    for s, true in ((ident.positive, POS), (ident.negative, NEG)):
        for k in KEYS:
            lo, hi = s.intervals[k]
            assert lo <= true[k] <= hi, (s.side, k, true[k], lo, hi)
        assert s.rms_residual == pytest.approx(0.002, rel=0.35)  # the residual estimates the noise level


def test_standard_errors_are_the_spread_of_the_estimates():
    """Monte Carlo: over 100 noisy data sets, the reported standard error matches the standard deviation of
    the estimates and the 95 % intervals cover the truth (an interior beta, all five parameters fitted)."""
    true = {**POS, "beta": 1.5}
    v = np.geomspace(0.005, 2.0, 24)
    rng = np.random.default_rng(20)
    est, se, cover = [], [], []
    for _ in range(100):
        s = fit.fit_side(v, synthetic(true, v, 0.003, rng), "positive")
        est.append([s.values[k] for k in KEYS])
        se.append([s.errors[k] for k in KEYS])
        cover.append([s.intervals[k][0] <= true[k] <= s.intervals[k][1] for k in KEYS])
    est, se, cover = np.array(est), np.array(se), np.array(cover)
    spread = est.std(axis=0, ddof=1)
    ratio = np.median(se, axis=0) / spread
    assert np.all((ratio > 0.75) & (ratio < 1.33)), dict(zip(KEYS, ratio, strict=True))
    # 95 % nominal; binomial sd for 100 draws is 2.2 %, so >= 85 % is three and a half sd below
    assert np.all(cover.mean(axis=0) >= 0.85), dict(zip(KEYS, cover.mean(axis=0), strict=True))
    assert np.all(np.abs(est.mean(axis=0) - [true[k] for k in KEYS]) < 3 * spread / 10 + 1e-12)


def test_breakaway_gives_fs_and_beta_can_be_fixed(tmp_path):
    v = np.geomspace(0.005, 2.0, 20)
    steady = write_steady(tmp_path / "steady.csv", POS, NEG, v)
    torques = [0.57, 0.58, 0.5705, -0.51, -0.515, -0.512]
    ramps = tmp_path / "ramps.csv"
    ramps.write_text("direction,torque\n" + "".join(f"{1 if t > 0 else -1},{t}\n" for t in torques))
    ident = fit.identify(data.read_steady(steady), data.read_breakaway(ramps), beta=1.0)
    pos = np.array(torques[:3])
    assert ident.positive.values["Fs"] == pytest.approx(pos.mean(), abs=1e-15)
    assert ident.positive.errors["Fs"] == pytest.approx(pos.std(ddof=1) / math.sqrt(3), rel=1e-12)
    assert ident.negative.values["Fs"] == pytest.approx(0.512333333333, abs=1e-9)
    assert ident.positive.breakaway["ramps"] == 3
    assert ident.positive.breakaway["std"] == pytest.approx(pos.std(ddof=1), rel=1e-12)  # Table 2.1's sigma
    assert ident.positive.values["beta"] == 1.0 and ident.positive.errors["beta"] is None
    assert "Fs" not in ident.positive.fitted and "beta" not in ident.positive.fitted
    avg = ident.average()
    assert avg["Fc"] == pytest.approx(0.5 * (ident.positive.values["Fc"] + ident.negative.values["Fc"]))


def test_no_points_below_vs_is_reported_as_not_identifiable():
    v = np.geomspace(0.5, 2.0, 12)  # all far above vs = 0.0688
    s = fit.fit_side(v, synthetic(POS, v, 1e-4, np.random.default_rng(1)), "positive")
    assert any("not identifiable" in w for w in s.warnings), s.warnings
    v = np.geomspace(0.005, 2.0, 12)
    s = fit.fit_side(v, synthetic({**POS, "beta": 1.5}, v, 1e-5, np.random.default_rng(1)), "positive")
    assert not any("identifiable" in w for w in s.warnings), s.warnings


def test_cli_writes_a_config_that_simulates(tmp_path):
    v = np.geomspace(0.005, 2.0, 20)
    steady = write_steady(tmp_path / "steady.csv", POS, NEG, v, noise=1e-4, seed=5)
    out = tmp_path / "fitted.yaml"
    res = invoke("identify", "--steady", steady, "-o", out, "--json", "--plot")
    assert res.exit_code == 0, res.output
    payload = json.loads(res.stdout)
    assert set(payload) >= {"positive", "negative", "average", "rms_residual", "output", "figure"}
    for side in ("positive", "negative"):
        assert set(payload[side]) >= {f"{k}{suffix}" for k in KEYS for suffix in ("", "_error")}
    cfg = config.load(out)
    pos, neg = cfg.friction.sides()
    assert pos.Fc == pytest.approx(payload["positive"]["Fc"], rel=1e-15)
    assert neg.vs == pytest.approx(payload["negative"]["vs"], rel=1e-15)
    assert pos.Fc == pytest.approx(POS["Fc"], abs=3 * payload["positive"]["Fc_error"])
    res = fricobs.run(config.override(cfg, {"simulation.t_end": 0.5}))
    assert np.all(np.isfinite(res.trajectory.x))
    assert (tmp_path / "fitted.png").stat().st_size > 0


BAD = [
    ("missing column", "speed,torque\n0.1,0.4\n", ["bad.csv:1:", "missing column 'velocity'"]),
    ("not a number", "velocity,torque\n0.1,0.4\n0.2,abc\n", ["bad.csv:3:", "column 'torque'", "expected a number"]),
    ("nan", "velocity,torque\n0.1,0.4\nnan,0.5\n", ["bad.csv:3:", "column 'velocity'", "finite number"]),
    ("empty value", "velocity,torque\n0.1,\n", ["bad.csv:2:", "column 'torque'", "missing value"]),
    ("one sign", "velocity,torque\n" + "".join(f"{v},{0.4 + v}\n" for v in (0.1, 0.2, 0.3, 0.5, 0.8, 1.0)),
     ["bad.csv:", "column 'velocity'", "every velocity is positive", "negative side"]),
    ("few points", "velocity,torque\n" + "".join(f"{v},{0.4 + v}\n-{v},-{0.4 + v}\n" for v in (0.1, 0.2, 0.3)),
     ["bad.csv:", "3 points at positive velocity", "fewer than"]),
    ("zero velocity", "velocity,torque\n0,0.4\n", ["bad.csv:2:", "neither side"]),
    ("wrong sign", "velocity,torque\n" + "".join(f"{v},{0.4 + v}\n-{v},-{0.4 + v}\n" for v in (0.1, 0.2, 0.3, 0.5, 0.7))
     + "0.9,-0.1\n", ["bad.csv:12:", "column 'torque'", "must be positive"]),
    ("empty file", "", ["bad.csv: empty file"]),
]


@pytest.mark.parametrize("case,text,pieces", BAD, ids=[b[0] for b in BAD])
def test_bad_data_exit_2_with_one_message(tmp_path, monkeypatch, case, text, pieces):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "bad.csv").write_text(text)
    res = invoke("identify", "--steady", "bad.csv")
    assert res.exit_code == 2, res.output
    lines = [line for line in res.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("error: "), res.stderr
    for piece in pieces:
        assert piece in lines[0], (piece, lines[0])
    assert "Traceback" not in res.output


def test_bad_breakaway_and_options_exit_2(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    write_steady(tmp_path / "s.csv", POS, NEG, np.geomspace(0.005, 2.0, 10))
    (tmp_path / "r.csv").write_text("direction,torque\n2,0.5\n")
    cases = [(("--breakaway", "r.csv"), "r.csv:2: column 'direction': expected +1 or -1"),
             (("--beta", "0.5"), "--beta 0.5"), (("--side", "up"), "--side 'up'"),
             (("-o", "out.txt"), "-o out.txt"), (("--breakaway", "none.csv"), "none.csv: no such file")]
    for extra, piece in cases:
        res = invoke("identify", "--steady", "s.csv", *extra)
        assert res.exit_code == 2, (extra, res.output)
        assert piece in res.stderr, (piece, res.stderr)


def test_virtual_experiments_recover_table_2_1(tmp_path):
    """A reduced run of the protocol (6 velocities per side, 2 ramp positions) on Table 2.1's model with a
    noise-free encoder: identifying its files recovers both columns inside the reported intervals (Fs: the
    ramp resolution, the torque step of one sample)."""
    out = tmp_path / "virtual"
    res = invoke("identify", "--virtual", config.project_configs("thesis") / "table2.1.yaml", "-o", out, "--quick",
                 "--json")
    assert res.exit_code == 0, res.output
    res = invoke("identify", "--steady", out / "steady.csv", "--breakaway", out / "breakaway.csv", "--json")
    assert res.exit_code == 0, res.output
    got = json.loads(res.stdout)
    for side, true in (("positive", POS), ("negative", NEG)):
        for k in KEYS:
            lo, hi = got[side][f"{k}_interval"]
            assert lo - 1e-12 <= true[k] <= hi + 1e-12, (side, k, true[k], lo, hi)
        assert 0 < got[side]["Fs"] - true["Fs"] <= virtual.RAMP_RATE / virtual.DEFAULT_RATE * (1 + 1e-9)


def test_virtual_constant_velocity_torque_is_the_friction():
    """Noise-free, the loop holds the reference velocity exactly after settling, so the mean torque over a
    revolution is g(v) + b v of the side (an independent closed form)."""
    cfg = config.load(config.project_configs("thesis") / "table2.1.yaml")
    ex = virtual.run(cfg, refs=np.array([0.02, 0.5]), positions=1)
    for v, tq in zip(ex.velocity, ex.torque, strict=True):
        s = POS if v > 0 else NEG
        assert tq == pytest.approx(math.copysign(fit.model(abs(v), *(s[k] for k in KEYS)), v), abs=1e-9)
    for d, ba in zip(ex.direction, ex.breakaway, strict=True):
        level = POS["Fs"] if d > 0 else NEG["Fs"]
        assert 0 < d * ba - level <= virtual.RAMP_RATE / virtual.DEFAULT_RATE + 1e-15


def test_virtual_refuses_a_file_as_folder(tmp_path):
    (tmp_path / "f").write_text("")
    res = invoke("identify", "--virtual", config.project_configs("thesis") / "table2.1.yaml", "-o", tmp_path / "f")
    assert res.exit_code == 2 and "is a file" in res.stderr


@pytest.mark.slow
def test_virtual_experiments_with_the_thesis_encoder_match_table_2_1(tmp_path):
    """The full protocol with the setup's encoder (3.835e-5 rad, section 6) and noise: Table 2.1 to its printed
    digits (half a unit of the fourth decimal), beta fitted (printed as 1: within 0.01)."""
    from fricobs.thesis.ch2 import virtual_identification

    got = virtual_identification(tmp_path)
    for side, true in (("positive", POS), ("negative", NEG)):
        for k in ("Fs", "Fc", "vs", "b"):
            assert got[side][k] == pytest.approx(true[k], abs=5e-5), (side, k)
        assert abs(got[side]["beta"] - 1.0) < 0.01


def test_user_error_is_raised_in_the_library(tmp_path):
    with pytest.raises(UserError, match="no such file"):
        data.read_steady(tmp_path / "none.csv")
