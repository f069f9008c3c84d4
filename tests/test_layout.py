"""Named state layouts (issue 18, item 1): every reader looks a state up by name, never by position."""

from __future__ import annotations

import dataclasses
import json
import re
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest

from conftest import FIG413_YAML
from fricobs import config, experiment, plots, results
from fricobs.analysis.steady_state import classify
from fricobs.model import controller, friction, kernels, loop, observer, plant
from fricobs.model.layout import INTERNAL, Layout, State, compose, from_names

SRC = Path(__file__).resolve().parent.parent / "src" / "fricobs"
Z = State("z", "rad", INTERNAL, "$z$", "a state between x2 and xh (a test block's)")


def test_the_thesis_loop_is_its_blocks_states_in_order():
    assert loop.LAYOUT.names == ("x1", "x2", "xh")
    assert loop.LAYOUT == compose(plant.STATES, friction.STATES, observer.STATES, controller.STATES)
    assert plant.LAYOUT.names == ("x1", "x2")
    assert [s.role for s in loop.LAYOUT] == ["position", "velocity", "velocity estimate"]
    assert loop.LAYOUT.units == "rad, rad/s, rad/s"
    # the kernels' buffers are sized by the layouts
    assert kernels.nstates(kernels.loop_model(loop.ERROR, 1.0)) == len(loop.LAYOUT)
    assert kernels.nstates(kernels.PLANT_SLIP_POS) == len(plant.LAYOUT)


def test_layout_lookups_and_their_errors():
    lay = Layout([*plant.STATES, Z, *observer.STATES])
    x = np.arange(12.0).reshape(3, 4)
    assert lay.index("xh") == 3
    np.testing.assert_array_equal(lay.column(x, "xh"), x[:, 3])
    assert lay.final(x, "z") == 10.0
    assert lay.as_dict(x[1]) == {"x1": 4.0, "x2": 5.0, "z": 6.0, "xh": 7.0}
    np.testing.assert_array_equal(lay.vector(xh=1, x1=2, z=3, x2=4), [2, 4, 3, 1])
    np.testing.assert_array_equal(lay.stack(xh=x[:, 3], x1=x[:, 0], z=x[:, 2], x2=x[:, 1]), x)
    with pytest.raises(KeyError, match=r"no state 'q' in the layout \[x1, x2, z, xh\]"):
        lay.index("q")
    with pytest.raises(KeyError, match="missing"):
        lay.vector(x1=1, x2=2)
    with pytest.raises(ValueError, match="expected 4 states"):
        lay.column(np.zeros((2, 3)), "x1")
    with pytest.raises(ValueError, match="each state once"):
        Layout([*plant.STATES, *plant.STATES])
    assert from_names(["x1", "x2", "z9"]).state("z9").role == INTERNAL


def test_classification_reads_states_by_name_not_position():
    """A fourth state inserted before xh changes nothing: the classification reads x1, x2 and xh by name."""
    cfg = config.loads(FIG413_YAML, "fig413.yaml", ["simulation.t_end=5"])
    tr = experiment.run(cfg).trajectory
    base = classify(tr.t, tr.x, tr.e)
    lay = Layout([*plant.STATES, Z, *observer.STATES])
    x4 = lay.stack(x1=tr.state("x1"), x2=tr.state("x2"), xh=tr.state("xh"), z=np.full(len(tr.t), 123.0))
    four = classify(tr.t, x4, tr.e, layout=lay)
    assert four == base
    assert base.xh_final == tr.x[-1, 2] and base.x1_final == tr.x[-1, 0]


def test_result_files_name_their_states_and_plots_read_them(tmp_path):
    """``trajectory/x`` has the attribute ``states``; a file of a four-state layout plots x1, x2 and xh by name."""
    cfg = config.loads(FIG413_YAML, "fig413.yaml", ["simulation.t_end=2"])
    run = experiment.run(cfg)
    out = results.write_simulation(tmp_path / "a.h5", run.trajectory, cfg, run.summary, "test")
    with h5py.File(out) as f:
        assert json.loads(f["trajectory/x"].attrs["states"]) == ["x1", "x2", "xh"]
        assert f["trajectory/x"].attrs["units"] == "rad, rad/s, rad/s"
        assert json.loads(f["summary"].attrs["states"]) == ["x1", "x2", "xh"]
    data = results.read(out)
    assert results.layout_of(data["groups"]["trajectory"]) == loop.LAYOUT

    tr = run.trajectory
    lay = Layout([*plant.STATES, Z, *observer.STATES])
    x4 = lay.stack(x1=tr.state("x1"), x2=tr.state("x2"), xh=tr.state("xh"), z=np.full(len(tr.t), 1e6))
    four = dataclasses.replace(tr, x=x4, layout=lay)
    out4 = results.write_simulation(tmp_path / "b.h5", four, cfg, run.summary, "test")
    d4 = results.read(out4)
    assert results.layout_of(d4["groups"]["trajectory"]).names == ("x1", "x2", "z", "xh")
    for kind in ("states", "phase", "projection", "mode"):
        fig3, fig4 = plots.figure(out, kind).figure, plots.figure(out4, kind).figure
        # the same lines: z (1e6, drawn by none of these kinds) is neither plotted nor read as xh
        lines3 = [ln.get_ydata() for ax in fig3.axes for ln in ax.get_lines()]
        lines4 = [ln.get_ydata() for ax in fig4.axes for ln in ax.get_lines()]
        assert len(lines3) == len(lines4) > 0
        for a, b in zip(lines3, lines4, strict=True):
            np.testing.assert_array_equal(np.asarray(a, float), np.asarray(b, float))


def test_simulate_json_lists_the_states(tmp_path):
    out = subprocess.run([sys.executable, "-m", "fricobs", "simulate", "--set", "simulation.t_end=1", "--json",
                          "-o", str(tmp_path / "s.h5")], capture_output=True, text=True, check=True)
    res = json.loads(out.stdout)
    assert res["states"] == ["x1", "x2", "xh"] and len(res["final_state"]) == 3


def test_sampled_runs_name_the_states_of_their_samples(tmp_path):
    cfg = config.loads(FIG413_YAML, "fig413.yaml", ["simulation.t_end=0.5", "sampling.rate=200"])
    run = experiment.run(cfg)
    out = results.write_simulation(tmp_path / "s.h5", run.trajectory, cfg, run.summary, "test")
    with h5py.File(out) as f:
        assert json.loads(f["samples/x"].attrs["states"]) == ["x1", "x2", "xh"]
    np.testing.assert_array_equal(run.trajectory.final_state, run.trajectory.samples["x"][-1])


POSITIONAL = re.compile(r"\[\s*:\s*,\s*[0-9]\s*\]|\[\s*-1\s*,\s*[0-9]\s*\]|\[\s*\.\.\.\s*,\s*[0-9]\s*\]")
ALLOWED = {
    # the shooting method's phase condition fixes the *first component* of any model's kernel state
    # (van der Pol's y as well as the loop's x1): an algorithm's convention, not a state looked up
    ("analysis/continuation/shooting.py", "k = int(np.argmax(y[:, 0]))"),
}


def test_no_positional_state_index_outside_the_model():
    """``x[:, 2]``, ``x[-1, 0]``, ``x[..., 1]`` appear only in model/ and integrate/ (the kernels' own states)."""
    found = []
    for path in SRC.rglob("*.py"):
        rel = path.relative_to(SRC).as_posix()
        if rel.startswith(("model/", "integrate/")):
            continue
        for line in path.read_text().splitlines():
            if POSITIONAL.search(line) and (rel, line.strip()) not in ALLOWED:
                found.append(f"{rel}: {line.strip()}")
    assert not found, "\n".join(found)
