"""The loop composed from its blocks (issue 18, item 2) and the block that shows it: a first-order actuator lag.

Adding the actuator needed only model/ (its state in layout.BLOCK_STATES, model/actuator.py, one branch of
model/composed.py), its record entry (params.TAU_ACT) and its config section; the engine, the integrators,
result files, sweeps and plots run it unchanged (the end-to-end tests below).
"""

from __future__ import annotations

import csv
import json
import subprocess
import sys

import h5py
import numpy as np
import pytest

from conftest import FIG413_YAML, make_params
from fricobs import config, experiment
from fricobs import params as P
from fricobs.model import composed, kernels, loop
from fricobs.model.layout import BLOCK_STATES, compose

ACT = compose(*(BLOCK_STATES[b] for b in ("plant", "friction.static", "observer.reduced", "controller.pd",
                                            "actuator.lag")))
SMOOTH_YAML = FIG413_YAML.replace("{model: nonsmooth, treatment: switch, eta: 1.0e-9,", "{model: smooth, eps: 1.0e4,")


def fricobs(*args, check=True):
    return subprocess.run([sys.executable, "-m", "fricobs", *args], capture_output=True, text=True, check=check)


@pytest.mark.parametrize("law", ["smooth", "switch"])
def test_composed_thesis_blocks_equal_the_fused_loop(law, rng):
    """The composition of plant, observer and controller is the thesis's fused loop (estimate coordinates),
    to rounding: each block's rows, written once, make the same field."""
    p = P.frozen(make_params(law, eps=1e4, r=0.9))
    fused = kernels.loop_model(loop.ESTIMATE, p[P.MODEL])
    comp = composed.model(None, loop.LAYOUT, p[P.MODEL])
    a, b = np.empty(3), np.empty(3)
    for _ in range(200):
        y = rng.normal(scale=[0.5, 0.3, 0.3])
        kernels.rhs(0.0, y, p, fused, 0.0, a)
        kernels.rhs(0.0, y, p, comp, 0.0, b)
        np.testing.assert_allclose(b, a, rtol=1e-12, atol=1e-12 * np.max(np.abs(a)))


def test_composed_jacobian_matches_the_fused_analytic_one(rng):
    p = P.frozen(make_params("smooth", eps=1e3, r=0.9))
    fused = kernels.loop_model(loop.ESTIMATE, p[P.MODEL])
    comp = composed.model(None, loop.LAYOUT, p[P.MODEL])
    A, B = np.empty((3, 3)), np.empty((3, 3))
    for _ in range(50):
        y = rng.normal(scale=[0.5, 0.05, 0.05])
        kernels.jacobian(0.0, y, p, fused, 0.0, A)
        kernels.jacobian(0.0, y, p, comp, 0.0, B)
        np.testing.assert_allclose(B, A, rtol=1e-6, atol=1e-6 * np.max(np.abs(A)))


def test_actuator_linearisation_is_the_hand_derived_matrix():
    """At the origin of the smooth loop the composed Jacobian with the actuator is the linear system
    derived by hand: x2' = (ua - (b + f'(0)) x2)/J, xh' = -b1 x1 + L x2 - b4 xh,
    ua' = (-n1 x1 + (-n2 + r f'(0)) xh - ua)/tau, f'(0) = (2/pi) eps Fs."""
    tau, eps, r = 0.004, 1e3, 0.9
    rec = make_params("smooth", eps=eps, r=r)
    rec[P.TAU_ACT] = tau
    p = P.frozen(rec)
    J, n1, n2, L, b, Fs = p[P.J], p[P.N1], p[P.N2], p[P.L], p[P.POS + P.B], p[P.POS + P.FS]
    df = 2 / np.pi * eps * Fs
    b4 = (L * J + p[P.B_OBS] + n2) / J
    hand = np.array([[0, 1, 0, 0],
                     [0, -(b + df) / J, 0, 1 / J],
                     [-n1 / J, L, -b4, 0],
                     [-n1 / tau, 0, (-n2 + r * df) / tau, -1 / tau]])
    got = np.empty((4, 4))
    kernels.jacobian(0.0, np.zeros(4), p, composed.model(None, ACT, p[P.MODEL]), 0.0, got)
    np.testing.assert_allclose(got, hand, rtol=1e-6, atol=1e-9)


def test_a_fast_actuator_approaches_the_loop_without_it_at_first_order():
    """r = 0.9 (under-compensation, an equilibrium off the origin): the final position with an actuator of
    time constant tau differs from the loop without it by O(tau)."""
    base = config.loads(SMOOTH_YAML, "smooth.yaml", ["compensation.r=0.9", "simulation.t_end=8",
                                                      "simulation.coordinates=estimate"])
    ref = experiment.run(base).trajectory
    errs = []
    for tau in (1e-3, 1e-4):
        cfg = config.override(base, {"actuator.tau": tau, "simulation.x0": [1.0, 0.0, 0.0, 0.0]})
        tr = experiment.run(cfg).trajectory
        assert tr.states == ("x1", "x2", "xh", "ua")
        errs.append(abs(tr.state("x1")[-1] - ref.state("x1")[-1]))
    assert errs[1] < 0.2 * errs[0]  # first order: a tenth of tau, about a tenth of the difference
    assert errs[1] < 1e-3


def test_x0_without_the_actuator_state_is_refused_and_a_missing_x0_is_padded():
    with pytest.raises(Exception, match=r"simulation.x0: expected four numbers \[x1, x2, xh, ua\]"):
        config.loads(FIG413_YAML, "a.yaml", ["actuator.tau=0.01"])
    text = FIG413_YAML.replace(", x0: [1.0, 0.0, 0.0]", "")
    assert config.loads(text, "a.yaml", ["actuator.tau=0.01"]).simulation.x0 == [0.0, 0.0, 0.0, 0.0]


@pytest.mark.parametrize("extra, message", [
    (["friction.treatment=event", "friction.eta=~"], "event treatment"),
    (["sampling.rate=1000"], "sampled-data loop"),
])
def test_combinations_the_engine_cannot_run_are_refused(extra, message):
    out = fricobs("validate", "--set", "actuator.tau=0.01", "--set", "simulation.x0=[1, 0, 0, 0]",
                  *[a for e in extra for a in ("--set", e)], check=False)
    assert out.returncode == 2 and message in out.stderr and "Traceback" not in out.stderr


def test_analyses_of_the_thesis_loop_say_so():
    out = fricobs("critical-gain", "--set", "actuator.tau=0.01", "--set", "simulation.x0=[1, 0, 0, 0]", check=False)
    assert out.returncode == 2 and "the plant feels ua" in out.stderr and "simulate or sweep" in out.stderr


@pytest.mark.slow  # long: make test-slow (CI runs it), so that make test stays within 5 minutes
def test_the_actuator_runs_through_simulate_sweep_and_plot(tmp_path):
    sets = ["--set", "actuator.tau=0.005", "--set", "simulation.x0=[1, 0, 0, 0]", "--set", "simulation.t_end=4"]
    res = json.loads(fricobs("simulate", *sets, "--json", "-o", str(tmp_path / "a.h5")).stdout)
    assert res["states"] == ["x1", "x2", "xh", "ua"] and len(res["final_state"]) == 4
    with h5py.File(tmp_path / "a.h5") as f:
        assert f["trajectory/x"].shape[1] == 4
        assert json.loads(f["trajectory/x"].attrs["states"]) == ["x1", "x2", "xh", "ua"]
    for kind in ("states", "phase", "torque", "mode"):
        fricobs("plot", str(tmp_path / "a.h5"), "--kind", kind, "-o", str(tmp_path / f"{kind}.png"))
        assert (tmp_path / f"{kind}.png").stat().st_size > 0

    spec = tmp_path / "sweep.yaml"
    spec.write_text(FIG413_YAML.replace("x0: [1.0, 0.0, 0.0]", "x0: [1.0, 0.0, 0.0, 0.0]").replace(
        "t_end: 20", "t_end: 4") + "actuator: {tau: 0.005}\n"
        "sweep:\n  axes:\n    actuator.tau: [0.001, 0.005]\n"
        "  initial_conditions:\n    list: [[0.2, 0.0, 0.0, 0.0], [-0.1, 0.0, 0.0, 0.3]]\n")
    out = json.loads(fricobs("sweep", str(spec), "-o", str(tmp_path / "s.h5"), "--workers", "1", "--json").stdout)
    assert out["points"] == 4 and out["failed"] == 0
    with open(tmp_path / "s.csv") as f:
        rows = list(csv.DictReader(f))
    assert {"x0_1", "x0_2", "x0_3", "x0_4"} <= set(rows[0]) and rows[1]["x0_4"] == "0.3"
    fricobs("plot", str(tmp_path / "s.h5"), "--kind", "coexistence", "-o", str(tmp_path / "c.png"))
