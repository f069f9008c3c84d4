"""Sampled-data experiments (docs/model.md, 'The sampled-data loop'): oracle tests from facts that do not
depend on the implementation."""

from __future__ import annotations

import json
import math

import h5py
import numpy as np
import pytest
from typer.testing import CliRunner

from conftest import FIG413_YAML
from fricobs import config, engine, modes, results
from fricobs.cli import app
from fricobs.errors import UserError

Q = 3.835e-5  # rad per encoder count at the link (thesis chapter 6)
EVENT = ["friction.treatment=event", "friction.eta=~"]


def cfg(*sets):
    return config.loads(FIG413_YAML, "cfg.yaml", list(sets))


def run(*sets):
    return engine.simulate(cfg(*sets))


def test_without_sampling_nothing_changes():
    a = run()
    assert a.samples is None and a.method == "dop853"  # auto for the switch model at rtol 1e-10
    assert cfg().resolved() == config.loads(FIG413_YAML, "cfg.yaml").resolved()
    assert "sampling" not in cfg().resolved()


@pytest.mark.parametrize("treatment", [[], EVENT], ids=["switch", "event"])
def test_plant_at_rest_below_the_static_level_stays_exactly_frozen(treatment):
    """No compensation (r = 0), x1 = 0.1: |u| = |n1 y + n2 xh| < Fs all along, so the plant
    never moves: x1 is frozen to the last bit and x2 = 0 (switch model: inside the band)."""
    tr = run(*treatment, "sampling.rate=500", "compensation.r=0", "simulation.x0=[0.1, 0.0, 0.0]",
             "simulation.t_end=2")
    s = tr.samples
    assert np.all(np.abs(s["u_applied"]) < 0.5429)
    assert np.all(s["x"][:, 0] == 0.1) and np.all(tr.x[:, 0] == 0.1)
    assert np.all(s["x"][:, 1] == 0.0) and np.all(tr.x[:, 1] == 0.0)
    if treatment:
        assert np.all(tr.mode == modes.STICK)


def test_zoh_observer_is_the_exact_discretization_with_y_held():
    """Plant frozen (x2 = 0, y constant): the continuous observer xh' = -b1 y - b4 xh has the
    closed form xh(t) = xs + (xh0 - xs) exp(-b4 t), xs = -b1 y / b4; the zoh observer must hit it at
    every sample to rounding, Euler only to O(h)."""
    J, n1, n2, L, b = 0.026, 0.4, 0.02, 74.0, 0.0809
    b1, b4 = n1 / J, (L * J + b + n2) / J
    sets = ["sampling.rate=200", "compensation.r=0", "simulation.x0=[0.1, 0.0, 0.3]", "simulation.t_end=0.5"]
    s = run(*sets).samples
    xs = -b1 * 0.1 / b4
    exact = xs + (0.3 - xs) * np.exp(-b4 * s["t"])
    np.testing.assert_allclose(s["x"][:, 2], exact, rtol=1e-12, atol=1e-15)
    euler = run(*sets, "sampling.observer=euler").samples["x"][:, 2]
    assert np.max(np.abs(euler - exact)) > 1e-3  # b4 h = 0.37: Euler is visibly off
    assert np.max(np.abs(euler - exact)) < 0.3


def test_quantized_measurement_is_a_multiple_of_the_resolution():
    tr = run("sampling.rate=1000", f"sampling.quantization={Q}", "simulation.t_end=3")
    y = tr.samples["y"]
    np.testing.assert_array_equal(y, Q * np.rint(y / Q))  # y = q n with n an integer, as computed
    np.testing.assert_allclose(y / Q, np.rint(y / Q), rtol=1e-15, atol=0)
    assert np.all(np.abs(tr.samples["y"] - tr.samples["x"][:, 0]) <= Q / 2 * (1 + 1e-12))


def test_same_seed_same_run_other_seed_other_run():
    sets = ["sampling.rate=1000", "sampling.noise=1e-5", "simulation.t_end=2"]
    a, b = run(*sets, "sampling.seed=3"), run(*sets, "sampling.seed=3")
    c = run(*sets, "sampling.seed=4")
    np.testing.assert_array_equal(a.samples["y"], b.samples["y"])
    np.testing.assert_array_equal(a.x, b.x)
    assert not np.array_equal(a.samples["y"], c.samples["y"])
    # the noise is exactly the contract's: default_rng(seed).standard_normal(), in sample order
    n = np.random.default_rng(3).standard_normal(len(a.samples["t"]))
    # (y - x1) recovers the noise to the rounding of y = x1 + noise (|x1| <= 1: 2.2e-16)
    np.testing.assert_allclose(a.samples["y"] - a.samples["x"][:, 0], 1e-5 * n, rtol=0, atol=5e-16)


def _error_against_continuous(rate, sets):
    cont = run(*sets, "simulation.output_dt=0.01")
    smp = run(*sets, f"sampling.rate={rate}")
    k = np.searchsorted(smp.samples["t"], cont.t)
    k = np.clip(k, 0, len(smp.samples["t"]) - 1)
    sel = np.isclose(smp.samples["t"][k], cont.t, rtol=0, atol=1e-9)
    return np.max(np.abs(smp.samples["x"][k[sel], :2] - cont.x[sel, :2]))


def test_high_rate_converges_to_the_continuous_loop_at_first_order():
    """Zero-order hold of the torque: the sampled loop differs from the continuous one by O(h).

    Smooth friction (eps = 1e3) and a short horizon (the loop is not yet near stick/slip), no
    quantization: doubling the rate must halve the difference."""
    sets = ["friction.model=smooth", "friction.eps=1000", "friction.treatment=~", "friction.eta=~",
            "simulation.t_end=0.6", "simulation.x0=[0.2, 0.0, 0.0]", "simulation.rtol=1e-11",
            "simulation.atol=1e-13"]
    errs = [_error_against_continuous(rate, sets) for rate in (2000, 4000, 8000)]
    ratios = [errs[0] / errs[1], errs[1] / errs[2]]
    assert all(1.7 < q < 2.3 for q in ratios), (errs, ratios)
    assert errs[-1] < 1e-3


def test_delay_and_saturation():
    tr = run("sampling.rate=100", "sampling.delay=1", "sampling.u_max=0.3", "simulation.t_end=1")
    s = tr.samples
    assert s["u_applied"][0] == 0.0
    np.testing.assert_array_equal(s["u_applied"][1:], s["u"][:-1])
    assert np.max(np.abs(s["u"])) == pytest.approx(0.3)
    assert np.all(np.abs(s["u"]) <= 0.3)
    # no torque on the first interval: the plant starting at rest stays put until t_1
    assert np.all(tr.x[tr.t <= 0.01, 0] == 1.0)


def test_event_treatment_stick_slip_is_exact_at_the_samples():
    tr = run(*EVENT, "sampling.rate=1000", "compensation.r=0.9", "observer.L=73.5", "simulation.t_end=10")
    assert tr.stats["events"] >= 1
    stuck = tr.mode == modes.STICK
    assert np.any(stuck) and np.all(tr.x[stuck, 1] == 0.0)
    assert tr.final_state[1] == 0.0  # at rest in the equilibrium set, x2 exactly 0


def test_result_file_has_the_samples_group_and_final_state(tmp_path):
    c = cfg("sampling.rate=1000", f"sampling.quantization={Q}", "simulation.t_end=2")
    tr = engine.simulate(c)
    path = results.write_simulation(tmp_path / "s.h5", tr, c, {"classification": "x"}, "test")
    with h5py.File(path) as f:
        for name in ("t", "x", "y", "u", "uc", "compensation"):
            assert name in f["samples"]
        assert f["samples/x"].shape == (2001, 3)
        np.testing.assert_array_equal(f["samples/x"][-1], tr.final_state)
        assert f["samples"].attrs["rate"] == 1000.0
        assert "trajectory" in f


@pytest.mark.parametrize("bad,field", [("sampling.rate=0", "sampling.rate"), ("sampling.delay=2", "sampling.delay"),
                                       ("sampling.quantization=-1", "sampling.quantization"),
                                       ("sampling.observer=tustin", "sampling.observer"),
                                       ("sampling.rte=5", "sampling.rte")])
def test_bad_sampling_values_name_the_key(bad, field):
    sets = [bad] if bad.startswith("sampling.rate") else ["sampling.rate=1000", bad]
    with pytest.raises(UserError) as info:
        cfg(*sets)
    assert f"{field}:" in info.value.lines[0]


def test_cli_simulate_and_every_plot_kind_on_a_sampled_run(tmp_path):
    runner = CliRunner()
    out = tmp_path / "s.h5"
    yaml_path = tmp_path / "c.yaml"
    yaml_path.write_text(FIG413_YAML + "sampling: {rate: 1000, quantization: 3.835e-5}\n")
    res = runner.invoke(app, ["simulate", str(yaml_path), "-o", str(out), "--json", "--set", "simulation.t_end=2"])
    assert res.exit_code == 0, res.output
    payload = json.loads(res.stdout)
    assert payload["solver"]["samples"] == 2001
    with h5py.File(out) as f:
        assert payload["final_state"] == f["samples/x"][-1].tolist()
    for kind in ("states", "friction", "torque", "phase", "mode", "projection"):
        res = runner.invoke(app, ["plot", str(out), "--kind", kind, "-o", str(tmp_path / f"{kind}.png")])
        assert res.exit_code == 0, res.output
    other = tmp_path / "c.h5"
    runner.invoke(app, ["simulate", str(yaml_path), "-o", str(other), "--json", "--set", "simulation.t_end=2",
                        "--set", "observer.L=35"])
    res = runner.invoke(app, ["plot", str(out), str(other), "-o", str(tmp_path / "p.png"), "--json"])
    assert res.exit_code == 0, res.output
    assert json.loads(res.stdout)["kind"] == "projection"
    assert math.isfinite(payload["wall_s"])
