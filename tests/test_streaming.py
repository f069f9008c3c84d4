"""Streamed simulation results (issue 9): ``simulate`` with a sink writes the trajectory chunk by chunk,
bit-identical to the in-memory file, with the same summary, and keeps only the classification's rows."""

from __future__ import annotations

import h5py
import numpy as np
import pytest
from typer.testing import CliRunner

from conftest import ASYM_YAML, FIG413_YAML
from fricobs import config, engine, experiment, results
from fricobs.cli import app
from fricobs.errors import RunError

SMOOTH_YAML = FIG413_YAML.replace("model: nonsmooth, treatment: switch, eta: 1.0e-9", "model: smooth, eps: 1000")
assert SMOOTH_YAML != FIG413_YAML
LONG = ["compensation.r=1.05", "observer.L=73.5", "simulation.t_end=300"]  # 3 chunks of 128 s, a limit cycle
CASES = {
    "default": (None, []),
    "smooth": (SMOOTH_YAML, ["compensation.r=0.9", "simulation.t_end=10"]),
    "smooth-logerr": (SMOOTH_YAML, ["simulation.t_end=10", "simulation.x0=[1.0, 0.0, 0.1]"]),
    "smooth-long": (SMOOTH_YAML, ["compensation.r=1.05", "simulation.t_end=150", "simulation.output_dt=0.1"]),
    "long": (FIG413_YAML, LONG),
    "long-grid": (FIG413_YAML, [*LONG, "simulation.output_dt=0.05"]),
    "event": (ASYM_YAML, []),
    "sampled": (FIG413_YAML, ["sampling.rate=200", "compensation.r=0", "simulation.x0=[0.1, 0.0, 0.3]",
                              "simulation.t_end=0.5"]),
}
TIMING = {"created", "command", "wall_s", "compile_s"}  # differ between any two runs


def load(name):
    text, sets = CASES[name]
    return config.load(None, sets) if text is None else config.loads(text, "c.yaml", sets)


def in_memory(cfg, path):
    run = experiment.run(cfg)
    results.write_simulation(path, run.trajectory, cfg, run.summary, "test")
    return run


def streamed(cfg, path):
    with results.SimulationWriter(path, cfg, "test") as sink:
        run = experiment.run(cfg, sink=sink)
        sink.finish(run.trajectory, run.summary)
    return run


def assert_same_file(a, b):
    with h5py.File(a, "r") as fa, h5py.File(b, "r") as fb:
        def same(ga, gb, where):
            assert sorted(ga.attrs) == sorted(gb.attrs), where
            for key in ga.attrs:
                if key not in TIMING:
                    va, vb = ga.attrs[key], gb.attrs[key]
                    assert np.array_equal(va, vb, equal_nan=np.asarray(va).dtype.kind == "f"), (where, key)
            assert sorted(ga) == sorted(gb), where
            for key in ga:
                if isinstance(ga[key], h5py.Group):
                    same(ga[key], gb[key], f"{where}/{key}")
                    continue
                da, db = ga[key], gb[key]
                assert da.dtype == db.dtype and da.shape == db.shape, (where, key)
                va, vb = da[()], db[()]
                assert np.array_equal(va, vb, equal_nan=va.dtype.kind == "f"), (where, key)
                # bit for bit (also NaN payloads and signed zeros)
                assert va.tobytes() == vb.tobytes(), (where, key)
                same_attrs = {k: da.attrs[k] for k in da.attrs}, {k: db.attrs[k] for k in db.attrs}
                assert same_attrs[0] == same_attrs[1], (where, key)

        same(fa, fb, "")


@pytest.mark.parametrize("name", list(CASES))
def test_streamed_file_is_bit_identical_and_summary_the_same(tmp_path, name):
    cfg = load(name)
    full = in_memory(cfg, tmp_path / "memory.h5")
    lean = streamed(cfg, tmp_path / "stream.h5")
    assert_same_file(tmp_path / "memory.h5", tmp_path / "stream.h5")
    assert lean.summary == full.summary
    skip = {"wall_s", "compile_s", "solver", "output"}
    assert {k: v for k, v in lean.as_json().items() if k not in skip} == \
           {k: v for k, v in full.as_json().items() if k not in skip}
    assert not [p for p in tmp_path.iterdir() if ".tmp-" in p.name]
    with h5py.File(tmp_path / "stream.h5", "r") as f:
        assert f.attrs["kind"] == "simulation" and f["summary"].attrs["transitions"] == full.trajectory.transitions


def test_several_chunks_are_streamed_and_only_the_window_is_kept(tmp_path):
    cfg = load("long")
    full = engine.simulate(cfg)
    blocks = []

    class Sink:
        def write(self, cols):
            assert set(cols) == set(engine.COLUMNS) and len({len(v) for v in cols.values()}) == 1
            blocks.append({k: np.array(v) for k, v in cols.items()})

    keep_from = 200.0
    lean = engine.simulate(cfg, sink=Sink(), keep_from=keep_from)
    assert len(blocks) >= 3  # one per 128 s chunk (and the closing row, if any)
    rows = {k: np.concatenate([b[k] for b in blocks]) for k in engine.COLUMNS}
    for k in engine.COLUMNS:
        assert np.array_equal(rows[k], getattr(full, k), equal_nan=True), k
    # the returned trajectory: the first row and the rows from keep_from on, nothing else
    sel = (full.t >= keep_from - 1e-6 * cfg.simulation.t_end)
    sel[0] = True
    assert len(lean.t) == sel.sum() < len(full.t) / 2
    for k in engine.COLUMNS:
        assert np.array_equal(getattr(lean, k), getattr(full, k)[sel], equal_nan=True), k
    assert lean.extra["rows"] == len(full.t)
    assert lean.extra["transitions"] == full.transitions > 0
    assert lean.stats == full.stats and lean.restarts == full.restarts
    np.testing.assert_array_equal(lean.final_state, full.final_state)


def test_experiment_with_a_sink_keeps_the_classification_window(tmp_path):
    cfg = load("long-grid")
    with results.SimulationWriter(tmp_path / "r.h5", cfg, "test") as sink:
        run = experiment.run(cfg, tail=50.0, sink=sink)
        sink.finish(run.trajectory, run.summary)
    t = run.trajectory.t
    assert t[0] == 0.0 and t[1] >= 250.0 - 1e-3 and t[-1] == 300.0
    assert sink.rows == 300 / 0.05 + 1 and len(t) < 0.2 * sink.rows
    assert run.summary == experiment.run(cfg, tail=50.0).summary


def test_a_failed_streamed_run_leaves_the_previous_file_and_no_temporary(tmp_path):
    out = tmp_path / "r.h5"
    out.write_bytes(b"previous result")
    # keeps every step: stops at max_output_mb (about 1.5 chunks) after the first chunk was streamed
    first = config.override(load("long"), {"simulation.t_end": engine.CHUNK_SPAN})
    chunk = len(engine.simulate(first, detail=False).t)  # the rows of the first chunk
    limit = 1.5 * chunk * engine.BYTES_PER_ROW / 1e6
    cfg = config.loads(FIG413_YAML, "c.yaml", [*LONG, f"simulation.max_output_mb={limit}"])
    with pytest.raises(RunError, match="max_output_mb"):
        with results.SimulationWriter(out, cfg, "test") as sink:
            experiment.run(cfg, sink=sink)
    assert sink.rows > 0  # something had been streamed
    assert out.read_bytes() == b"previous result"
    assert list(tmp_path.iterdir()) == [out]


def test_simulate_command_streams_the_same_file(tmp_path):
    sets = [*LONG, "simulation.output_dt=0.1", "simulation.t_end=260"]
    args = [a for s in sets for a in ("--set", s)]
    res = CliRunner().invoke(app, ["simulate", "-o", str(tmp_path / "cli.h5"), "--json", *args])
    assert res.exit_code == 0, res.output
    in_memory(config.load(None, sets), tmp_path / "memory.h5")
    assert_same_file(tmp_path / "memory.h5", tmp_path / "cli.h5")
    assert not [p for p in tmp_path.iterdir() if ".tmp-" in p.name]


def test_blocks_split_across_many_hdf5_chunks_give_the_same_file(tmp_path, monkeypatch):
    monkeypatch.setattr(results.SimulationWriter, "ROWS_PER_CHUNK", 1000)  # blocks of 2560 rows: split, carried
    cfg = load("long-grid")
    in_memory(cfg, tmp_path / "memory.h5")
    streamed(cfg, tmp_path / "stream.h5")
    assert_same_file(tmp_path / "memory.h5", tmp_path / "stream.h5")
    with h5py.File(tmp_path / "stream.h5", "r") as f:
        assert f["trajectory/x"].chunks == (1000, 3) and f["trajectory/x"].maxshape == (None, 3)
