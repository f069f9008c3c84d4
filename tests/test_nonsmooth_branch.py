"""Stable limit cycles of the non-smooth loop for r > 1 by Poincare shooting (figures 5.9, 5.10),
checked against long simulations (the attractor the engine settles on) and against the cycles of plain
solve_ivp integrations of (4.4) with events, switch and exact stick/slip (tests/oracles.py, no fricobs kernel)."""

from __future__ import annotations

import json

import numpy as np
import pytest
from typer.testing import CliRunner

import oracles
from conftest import ASYM_YAML, FIG413_YAML
from fricobs import config, experiment
from fricobs.analysis.continuation import nonsmooth as N
from fricobs.cli import app


def base(text=FIG413_YAML, *sets):
    return config.loads(text, "c.yaml", ["observer.L=73.5", *sets])


@pytest.mark.parametrize("r", [1.05, 1.01])
def test_shooting_cycle_is_the_attractor_a_long_simulation_settles_on(r):
    cfg = base()
    z0 = N.start_from_simulation(cfg, r)
    pt = N.cycle(cfg, r, z0)
    sim = experiment.run(config.override(cfg, {"compensation.r": r, "simulation.t_end": 400.0}), tail=100.0)
    assert sim.steady.classification == "periodic"
    # shooting and simulation integrate the same switch model with the same kernels: they agree to the
    # shooting's Newton tolerance and the classification's interpolation (measured 3e-11 s, 5e-14 rad)
    assert pt.period == pytest.approx(sim.steady.period, abs=1e-8)
    assert pt.x1_max == pytest.approx(sim.steady.x1_max_abs, abs=1e-10)
    assert pt.stable  # the simulation converges to it
    # the independent references (tests/oracles.py, plain solve_ivp with events): the switch model's cycle, and
    # the exact stick/slip model's, which the band eta = 1e-9 moves by 4.6e-7 s, 5.1e-9 rad at r = 1.01
    ref, exact = oracles.settled_cycle(r, 73.5, "switch"), oracles.settled_cycle(r, 73.5, "exact")
    assert pt.period == pytest.approx(ref.period, abs=oracles.PERIOD)
    assert pt.x1_max == pytest.approx(ref.x1_max, abs=oracles.X1)
    assert pt.period == pytest.approx(exact.period, abs=oracles.BAND_PERIOD)
    assert pt.x1_max == pytest.approx(exact.x1_max, abs=oracles.BAND_X1)


def test_branch_reaches_far_closer_to_r_1_than_the_thesis_and_shrinks_to_zero():
    br = N.follow(base(), 1.05, 1e-6, 0.25)
    rs = np.array([p.r for p in br.points])
    amp = np.array([p.x1_max for p in br.points])
    assert rs.min() - 1.0 < 1e-5  # the thesis: "could only be followed until r = 1 + 1e-5"
    assert np.all(np.diff(amp) < 0)  # cycles shrink monotonically as r -> 1
    assert amp[-1] < 1e-3 and all(p.stable for p in br.points)


def test_asymmetric_friction_branch_of_figure_5_10():
    cfg = config.loads(ASYM_YAML, "c.yaml", ["friction.treatment=switch", "friction.eta=1e-9", "observer.L=73.5"])
    br = N.follow(cfg, 1.05, 1e-3, 0.25)
    assert len(br.points) >= 3 and all(p.stable for p in br.points)


def test_cli_continue_on_a_nonsmooth_config(tmp_path):
    res = CliRunner().invoke(app, ["continue", "--set", "observer.L=73.5", "-o", str(tmp_path / "b.h5"), "--json"])
    assert res.exit_code == 0, res.output
    out = json.loads(res.stdout)
    assert {"output", "points", "hopf", "folds"} <= set(out) and out["points"] >= 5
    assert out["hopf"] == [] and out["folds"] == []
    res = CliRunner().invoke(app, ["continue", "--set", "friction.treatment=event", "--set", "friction.eta=~"])
    assert res.exit_code == 2
