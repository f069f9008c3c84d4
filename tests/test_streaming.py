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
EVENT = ["friction.treatment=event", "friction.eta=null"]
CASES = {
    "default": (None, []),
    "smooth": (SMOOTH_YAML, ["compensation.r=0.9", "simulation.t_end=10"]),
    "smooth-logerr": (SMOOTH_YAML, ["simulation.t_end=10", "simulation.x0=[1.0, 0.0, 0.1]"]),
    "smooth-long": (SMOOTH_YAML, ["compensation.r=1.05", "simulation.t_end=150", "simulation.output_dt=0.1"]),
    "long": (FIG413_YAML, LONG),
    "long-grid": (FIG413_YAML, [*LONG, "simulation.output_dt=0.05"]),
    "event": (ASYM_YAML, []),
    # the event treatment in chunks (issue 21): rest after one long stick phase, a limit cycle over three
    # chunks of 128 s, the same on an output grid, asymmetric friction over-compensated
    "event-rest": (None, [*EVENT, "compensation.r=0.9", "simulation.t_end=300"]),
    "event-cycle": (None, [*EVENT, *LONG]),
    "event-cycle-grid": (None, [*EVENT, *LONG, "simulation.output_dt=0.01"]),
    "event-asym": (ASYM_YAML, ["compensation.r=1.05", "simulation.t_end=200"]),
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


# --------------------------------------------------------------------------- event treatment in chunks

class Blocks:
    """A sink that keeps copies of the blocks it receives."""

    def __init__(self):
        self.blocks = []

    def write(self, cols):
        self.blocks.append({k: np.array(v) for k, v in cols.items()})

    def rows(self):
        return {k: np.concatenate([b[k] for b in self.blocks]) for k in engine.COLUMNS}


def unchunked(cfg, monkeypatch):
    """The event run in one kernel call: no chunk ends at a time or a row count (the driver as it was
    before chunks: every slip phase one integrator call with the run's whole step budget)."""
    with monkeypatch.context() as m:
        m.setattr(engine, "EVENT_CHUNK_ROWS", 10**12)
        m.setattr(engine, "CHUNK_SPAN", 1e12)
        return engine.simulate(cfg)


def assert_same_rows(a: dict, b: dict):
    for k in engine.COLUMNS:
        assert np.asarray(a[k]).dtype == np.asarray(b[k]).dtype, k
        assert np.asarray(a[k]).tobytes() == np.asarray(b[k]).tobytes(), k  # bit for bit


EVENT_CHUNKS = {
    "rest-grid": (None, [*EVENT, "compensation.r=0.9", "simulation.t_end=60", "simulation.output_dt=0.01"]),
    "cycle": (None, [*EVENT, "compensation.r=1.05", "observer.L=73.5", "simulation.t_end=40"]),
    # loose tolerances: many rejected steps, so chunks end right after a rejection (run again one attempt
    # further: without that the step sizes after the chunk's end differ from the unchunked run)
    "cycle-loose": (None, [*EVENT, "compensation.r=1.05", "observer.L=73.5", "simulation.t_end=100",
                           "simulation.rtol=1e-6", "simulation.atol=1e-8"]),
    "asym": (ASYM_YAML, ["compensation.r=1.05", "simulation.t_end=40"]),
    "estimate": (None, [*EVENT, "simulation.coordinates=estimate", "simulation.t_end=20"]),
}


@pytest.mark.parametrize("name", list(EVENT_CHUNKS))
@pytest.mark.parametrize("chunk_rows", [3, 11])
def test_event_chunks_change_no_step_and_no_row(monkeypatch, name, chunk_rows):
    text, sets = EVENT_CHUNKS[name]
    cfg = config.load(None, sets) if text is None else config.loads(text, "c.yaml", sets)
    whole = unchunked(cfg, monkeypatch)
    monkeypatch.setattr(engine, "EVENT_CHUNK_ROWS", chunk_rows)  # chunks end inside slip and stick phases
    monkeypatch.setattr(engine, "CHUNK_SPAN", 0.37)  # and at phase boundaries
    memory = engine.simulate(cfg)
    sink = Blocks()
    lean = engine.simulate(cfg, sink=sink)
    assert len(sink.blocks) > 5 and len(whole.t) > 20
    assert_same_rows(engine.trajectory_columns(memory), engine.trajectory_columns(whole))
    assert_same_rows(sink.rows(), engine.trajectory_columns(whole))
    assert_same_rows(engine.trajectory_columns(lean), engine.trajectory_columns(whole))  # no keep_from: all kept
    # the same steps, rejections, events and phases; a chunk that ends inside a slip phase evaluates its
    # first stage once more when it goes on (at most one per block)
    same = {k: v for k, v in whole.stats.items() if k != "rhs_evals"}
    for run in (memory, lean):
        assert {k: v for k, v in run.stats.items() if k != "rhs_evals"} == same
        assert whole.stats["rhs_evals"] <= run.stats["rhs_evals"] <= whole.stats["rhs_evals"] + len(sink.blocks)
    assert memory.stats == lean.stats and lean.extra["rows"] == len(whole.t)
    assert lean.extra["transitions"] == whole.transitions == memory.transitions
    np.testing.assert_array_equal(lean.final_state, whole.final_state)


def test_event_stream_keeps_the_first_row_and_the_window(monkeypatch):
    cfg = config.load(None, [*EVENT, "compensation.r=1.05", "observer.L=73.5", "simulation.t_end=300"])
    whole = unchunked(cfg, monkeypatch)
    sink = Blocks()
    lean = engine.simulate(cfg, sink=sink, keep_from=250.0)
    assert len(sink.blocks) >= 3  # a chunk per 128 s (at the phase boundary after it)
    assert_same_rows(sink.rows(), engine.trajectory_columns(whole))
    sel = whole.t >= 250.0 - 1e-6 * 300
    sel[0] = True
    assert len(lean.t) == sel.sum() < len(whole.t) / 4
    assert_same_rows(engine.trajectory_columns(lean), {k: getattr(whole, k)[sel] for k in engine.COLUMNS})
    assert lean.stats == whole.stats and lean.transitions == whole.transitions > 50


def test_a_failed_event_stream_stops_within_a_chunk_of_the_limit(tmp_path, monkeypatch):
    monkeypatch.setattr(engine, "EVENT_CHUNK_ROWS", 1000)
    base = [*EVENT, "compensation.r=1.05", "observer.L=73.5", "simulation.t_end=300"]
    limit_rows = 20_000
    cfg = config.load(None, [*base, f"simulation.max_output_mb={limit_rows * engine.BYTES_PER_ROW / 1e6}"])
    out = tmp_path / "r.h5"
    out.write_bytes(b"previous result")
    with pytest.raises(RunError, match="max_output_mb"):
        with results.SimulationWriter(out, cfg, "test") as sink:
            experiment.run(cfg, sink=sink)
    # one chunk is at most 2 x EVENT_CHUNK_ROWS rows (a chunk's rows, then the rest of a slip phase's share)
    assert limit_rows - 2000 < sink.rows <= limit_rows + 2 * 1000
    assert out.read_bytes() == b"previous result" and list(tmp_path.iterdir()) == [out]


MEMORY_SCRIPT = """
import resource, sys
from fricobs import config, engine, experiment, results

def peak_mb():
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # kB on Linux

sets = ["friction.treatment=event", "friction.eta=null", "compensation.r=1.05", "observer.L=73.5"]
engine.CHUNK_SPAN = 32.0  # smaller chunks than the default (the same rows): the fixed part of the bound
short = config.load(None, [*sets, "simulation.t_end=5"])
with results.SimulationWriter(sys.argv[1] + "/warm.h5", short, "test") as sink:  # compile, import, open a file
    run = experiment.run(short, tail=1.0, sink=sink)
    sink.finish(run.trajectory, run.summary)
cfg = config.load(None, [*sets, "simulation.t_end=" + sys.argv[2]])
base = peak_mb()
with results.SimulationWriter(sys.argv[1] + "/stream.h5", cfg, "test") as sink:
    run = experiment.run(cfg, sink=sink)  # the default window: the run's second half, read back from the file
    sink.finish(run.trajectory, run.summary)
streamed = peak_mb()
kept = len(run.trajectory.t)
summary = run.summary
run = experiment.run(cfg)  # the control: the same run held in memory
assert run.summary == summary, (run.summary, summary)
results.write_simulation(sys.argv[1] + "/memory.h5", run.trajectory, cfg, run.summary, "test")
print(sink.rows, kept, len(run.trajectory.t), streamed - base, peak_mb() - base)
"""


def test_a_long_streamed_event_run_keeps_its_memory_bounded(tmp_path):
    """Peak RSS of a real process: the streamed run (every step kept, 1600 s: about 360 000 rows, 29 MB of
    columns) grows the peak by less than 30 % of the trajectory's size, while the same run in memory grows
    it by more than the trajectory (so the measurement sees a trajectory-sized allocation). The window is the
    default, the run's second half: the classification reads it back from the file a block at a time, so the
    bound is the chunk, the writer's pending HDF5 chunk and a block read back, independent of the run's
    length and the window's; the summary is the in-memory run's. bench/streaming.py measures 1e5 s."""
    import subprocess
    import sys

    # Linux carries a process's peak RSS over an exec from its parent's size at the fork (this test
    # process, a few hundred MB): the script runs as the child of a small launcher process instead
    launch = [sys.executable, "-c", "import subprocess, sys; sys.exit(subprocess.run(sys.argv[1:]).returncode)"]
    # compile (or load) the kernels first in a process of its own: a compile's peak would hide the runs'
    # (an edit of the numerics meanwhile can force one again: the control below then shows no growth, and
    # the measurement is taken again)
    for _ in range(2):
        subprocess.run([sys.executable, "-c", MEMORY_SCRIPT.split("cfg = ")[0], str(tmp_path)], check=True,
                       capture_output=True, timeout=300)
        proc = subprocess.run([*launch, sys.executable, "-c", MEMORY_SCRIPT, str(tmp_path), "1600"],
                              capture_output=True, text=True, timeout=300)
        assert proc.returncode == 0, proc.stderr
        rows, kept, memory_rows, streamed_mb, memory_mb = proc.stdout.split()
        rows, kept, streamed_mb, memory_mb = int(rows), int(kept), float(streamed_mb), float(memory_mb)
        trajectory_mb = rows * engine.BYTES_PER_ROW / 1e6
        if memory_mb > trajectory_mb:
            break
    assert rows == int(memory_rows) > 300_000 and kept < rows / 50
    assert memory_mb > trajectory_mb, (memory_mb, trajectory_mb)
    assert streamed_mb < 0.3 * trajectory_mb, (streamed_mb, trajectory_mb)
    with h5py.File(tmp_path / "stream.h5", "r") as f:
        assert f["trajectory/t"].shape == (rows,)


def test_an_event_summary_run_keeps_only_the_window_with_the_same_result():
    """Sweep points (detail=False) of the event treatment keep the first row and the rows from the window
    on (chunk by chunk, without a sink): the same steps, steady state, final state and mode changes as
    with every row kept, and the same rows in the window."""
    cfg = config.load(None, [*EVENT, "compensation.r=1.05", "observer.L=73.5", "simulation.t_end=400"])
    full = experiment.run(cfg, tail=50.0)
    lean = experiment.run(cfg, tail=50.0, detail=False)
    assert lean.steady == full.steady and lean.steady.classification == "periodic"
    assert lean.trajectory.stats == full.trajectory.stats
    assert lean.summary == full.summary and lean.trajectory.transitions == full.trajectory.transitions > 50
    sel = full.trajectory.t >= 350.0 - 1e-6 * 400
    sel[0] = True
    assert len(lean.trajectory.t) == sel.sum() < 0.2 * len(full.trajectory.t)
    for k in ("t", "x", "e", "mode"):
        assert getattr(lean.trajectory, k).tobytes() == getattr(full.trajectory, k)[sel].tobytes(), k
    assert np.isnan(lean.trajectory.u).all()  # no torques without detail


# --------------------------------------------------------------------------- sampled-data runs in chunks

SMOOTH_SETS = ["friction.model=smooth", "friction.eps=1e4", "friction.treatment=null", "friction.eta=null"]
DIGITAL = ["sampling.quantization=3.835e-5", "sampling.noise=1e-5", "sampling.delay=1"]  # seeded noise
FULL_SETS = ["observer.kind=full", "observer.L=null", "observer.l1=150", "observer.l2=5625"]
LUGRE_SETS = ["friction.model=lugre", "friction.treatment=null", "friction.eta=null", "friction.sigma0=1e4"]
SAMPLED = {
    "smooth": [*SMOOTH_SETS, *DIGITAL, "sampling.rate=1000", "simulation.t_end=3"],
    # a limit cycle of the switch model, quantized, noisy, delayed and saturated
    "switch": [*DIGITAL, "sampling.rate=1000", "sampling.u_max=0.4", "compensation.r=1.05", "observer.L=73.5",
               "simulation.t_end=4"],
    "switch-grid": ["sampling.rate=500", "simulation.output_dt=0.003", "simulation.t_end=4"],
    "event": [*EVENT, *DIGITAL, "sampling.rate=1000", "compensation.r=0.9", "simulation.t_end=4"],
    "event-euler": [*EVENT, "sampling.rate=200", "sampling.observer=euler", "simulation.output_dt=0.002",
                    "simulation.t_end=4"],
    "full-integral": [*SMOOTH_SETS, *FULL_SETS, *DIGITAL, "controller.ni=0.1", "sampling.rate=2000",
                      "compensation.r=0.9", "simulation.x0=[1, 0, 0, 0, 0]", "simulation.t_end=2"],
    "lugre": [*LUGRE_SETS, *FULL_SETS, *DIGITAL, "controller.ni=0.1", "sampling.rate=1000",
              "simulation.x0=[1, 0, 0, 0, 0, 0]", "simulation.t_end=2"],
}


class SampleBlocks(Blocks):
    """A sink with ``write_samples``: keeps copies of the row and sample blocks it receives."""

    def __init__(self):
        super().__init__()
        self.sample_blocks = []

    def write_samples(self, block):
        assert set(block) == set(results.SAMPLE_UNITS) and len({len(v) for v in block.values()}) == 1
        self.sample_blocks.append({k: np.array(v) for k, v in block.items()})

    def samples(self):
        return {k: np.concatenate([b[k] for b in self.sample_blocks]) for k in results.SAMPLE_UNITS}


def one_call(cfg, monkeypatch):
    """The sampled run in one kernel call (no chunk ends at a sample count or a row count)."""
    with monkeypatch.context() as m:
        m.setattr(engine, "SAMPLED_CHUNK_SAMPLES", 10**12)
        m.setattr(engine, "EVENT_CHUNK_ROWS", 10**12)
        return engine.simulate(cfg)


def assert_same_samples(a: dict, b: dict):
    assert set(a) == set(b) == set(results.SAMPLE_UNITS)
    for k in a:
        assert np.asarray(a[k]).dtype == np.asarray(b[k]).dtype, k
        assert np.asarray(a[k]).tobytes() == np.asarray(b[k]).tobytes(), k  # bit for bit


def sampled_cfg(name):
    return config.load(None, SAMPLED[name])


@pytest.mark.parametrize("name", list(SAMPLED))
@pytest.mark.parametrize("chunk", [(3, 10**12), (7, 5)])
def test_sampled_chunks_change_no_step_no_row_and_no_sample(monkeypatch, name, chunk):
    """Chunks of 3 samples, or of 7 samples ending earlier at the first sample after 5 dense rows (inside a
    chunk's intervals), give every row, sample and counter of one kernel call, bit for bit, in memory and
    streamed; the sink receives every row and sample once, in order."""
    cfg = sampled_cfg(name)
    whole = one_call(cfg, monkeypatch)
    monkeypatch.setattr(engine, "SAMPLED_CHUNK_SAMPLES", chunk[0])
    monkeypatch.setattr(engine, "EVENT_CHUNK_ROWS", chunk[1])
    memory = engine.simulate(cfg)
    sink = SampleBlocks()
    lean = engine.simulate(cfg, sink=sink)
    n_samples = round(cfg.simulation.t_end * cfg.sampling.rate) + 1
    assert len(whole.samples["t"]) == n_samples and len(sink.sample_blocks) >= n_samples / 7 > 20
    assert len(sink.blocks) == len(sink.sample_blocks)
    for run in (memory, lean):
        assert run.stats == whole.stats  # every interval is its own integrator call: not one evaluation more
        np.testing.assert_array_equal(run.final_state, whole.final_state)
    assert_same_rows(engine.trajectory_columns(memory), engine.trajectory_columns(whole))
    assert_same_samples(memory.samples, whole.samples)
    assert_same_rows(sink.rows(), engine.trajectory_columns(whole))
    assert_same_samples(sink.samples(), whole.samples)
    assert lean.extra["rows"] == len(whole.t) and lean.extra["transitions"] == whole.transitions
    # the samples themselves: t_k = k h exactly, u_applied the computed u one sample later with delay 1
    s = whole.samples
    assert np.array_equal(s["t"], np.arange(n_samples) * (1.0 / cfg.sampling.rate))
    if cfg.sampling.delay:
        assert s["u_applied"][0] == 0.0 and np.array_equal(s["u_applied"][1:], s["u"][:-1])


@pytest.mark.parametrize("name", ["switch", "event", "lugre"])
def test_sampled_streamed_file_is_bit_identical(tmp_path, monkeypatch, name):
    """``fricobs simulate``'s streamed file of a sampled run (rows and samples written chunk by chunk, in
    HDF5 chunks of 1000 rows) holds the in-memory file's data bit for bit, with the same summary."""
    monkeypatch.setattr(engine, "SAMPLED_CHUNK_SAMPLES", 700)
    monkeypatch.setattr(results.SimulationWriter, "ROWS_PER_CHUNK", 1000)
    cfg = sampled_cfg(name)
    full = in_memory(cfg, tmp_path / "memory.h5")
    lean = streamed(cfg, tmp_path / "stream.h5")
    assert_same_file(tmp_path / "memory.h5", tmp_path / "stream.h5")
    assert lean.summary == full.summary
    with h5py.File(tmp_path / "stream.h5", "r") as f:
        assert f["samples/x"].chunks == (1000, len(full.trajectory.states))  # streamed, not written at the end
        assert f["samples/t"].shape == (len(full.trajectory.samples["t"]),)
    assert not [p for p in tmp_path.iterdir() if ".tmp-" in p.name]


def test_sampled_stream_keeps_the_first_row_and_sample_and_the_window(monkeypatch):
    monkeypatch.setattr(engine, "SAMPLED_CHUNK_SAMPLES", 500)
    cfg = sampled_cfg("event")
    whole = one_call(cfg, monkeypatch)
    sink = SampleBlocks()
    keep_from = 3.0
    lean = engine.simulate(cfg, sink=sink, keep_from=keep_from)
    assert len(sink.sample_blocks) == 8
    assert_same_rows(sink.rows(), engine.trajectory_columns(whole))
    assert_same_samples(sink.samples(), whole.samples)
    sel = whole.t >= keep_from - 1e-6 * cfg.simulation.t_end
    sel[0] = True
    assert len(lean.t) == sel.sum() < len(whole.t) / 3
    assert_same_rows(engine.trajectory_columns(lean), {k: getattr(whole, k)[sel] for k in engine.COLUMNS})
    s_sel = whole.samples["t"] >= keep_from - 1e-6 * cfg.simulation.t_end
    s_sel[0] = True
    assert_same_samples(lean.samples, {k: v[s_sel] for k, v in whole.samples.items()})
    assert lean.stats == whole.stats and lean.transitions == whole.transitions > 0


def test_a_sink_without_write_samples_gets_every_sample_in_the_trajectory(monkeypatch):
    monkeypatch.setattr(engine, "SAMPLED_CHUNK_SAMPLES", 500)
    cfg = sampled_cfg("switch")
    whole = one_call(cfg, monkeypatch)
    sink = Blocks()
    lean = engine.simulate(cfg, sink=sink, keep_from=3.0)
    assert len(sink.blocks) == 8 and len(lean.t) < len(whole.t)
    assert_same_rows(sink.rows(), engine.trajectory_columns(whole))
    assert_same_samples(lean.samples, whole.samples)


def test_a_failed_sampled_stream_stops_at_the_limit_and_leaves_the_previous_file(tmp_path, monkeypatch):
    monkeypatch.setattr(engine, "SAMPLED_CHUNK_SAMPLES", 200)
    base = SAMPLED["switch"]
    whole = engine.simulate(config.load(None, base))
    n_samples = len(whole.samples["t"])
    limit_rows = len(whole.t) // 2
    mb = (limit_rows * engine.BYTES_PER_ROW + n_samples * engine.BYTES_PER_SAMPLE) / 1e6
    cfg = config.load(None, [*base, f"simulation.max_output_mb={mb}"])
    with pytest.raises(RunError, match="max_output_mb") as in_memory_failure:
        engine.simulate(cfg)
    out = tmp_path / "r.h5"
    out.write_bytes(b"previous result")
    with pytest.raises(RunError, match="max_output_mb") as streamed_failure:
        with results.SimulationWriter(out, cfg, "test") as sink:
            experiment.run(cfg, sink=sink)
    # the same limit, checked before each interval, stops both at the same sample; the chunks before the
    # failing one had been streamed (a chunk: 200 samples, about 250 rows)
    assert str(streamed_failure.value) == str(in_memory_failure.value)
    assert limit_rows - 600 < sink.rows <= limit_rows and sink.samples > 0 and sink.samples % 200 == 0
    assert out.read_bytes() == b"previous result" and list(tmp_path.iterdir()) == [out]


SAMPLED_MEMORY_SCRIPT = """
import resource, sys
from fricobs import config, engine, experiment, results

def peak_mb():
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # kB on Linux

sets = ["sampling.rate=20000", "compensation.r=1.05", "observer.L=73.5"]
short = config.load(None, [*sets, "simulation.t_end=0.5"])
with results.SimulationWriter(sys.argv[1] + "/warm.h5", short, "test") as sink:  # compile, import, open a file
    run = experiment.run(short, tail=0.1, sink=sink)
    sink.finish(run.trajectory, run.summary)
cfg = config.load(None, [*sets, "simulation.t_end=" + sys.argv[2]])
base = peak_mb()
with results.SimulationWriter(sys.argv[1] + "/stream.h5", cfg, "test") as sink:
    run = experiment.run(cfg, tail=1.0, sink=sink)
    sink.finish(run.trajectory, run.summary)
streamed = peak_mb()
kept = len(run.trajectory.t) + len(run.trajectory.samples["t"])
run = experiment.run(cfg, tail=1.0)  # the control: the same run held in memory
results.write_simulation(sys.argv[1] + "/memory.h5", run.trajectory, cfg, run.summary, "test")
print(sink.rows, sink.samples, kept, len(run.trajectory.t), streamed - base, peak_mb() - base)
"""


def test_a_long_streamed_sampled_run_keeps_its_memory_bounded(tmp_path):
    """Peak RSS of a real process, as the event treatment's test: a 40 s run at 20 kHz (every step kept:
    about 960 000 rows and 800 000 samples, 130 MB of columns) streamed with a 1 s window grows the peak by
    less than 30 % of its size; in memory the same run grows it by more than its size. bench/streaming.py
    measures longer runs."""
    import subprocess
    import sys

    launch = [sys.executable, "-c", "import subprocess, sys; sys.exit(subprocess.run(sys.argv[1:]).returncode)"]
    for _ in range(2):  # compile first in a process of its own (see the event treatment's test)
        subprocess.run([sys.executable, "-c", SAMPLED_MEMORY_SCRIPT.split("cfg = ")[0], str(tmp_path)],
                       check=True, capture_output=True, timeout=300)
        proc = subprocess.run([*launch, sys.executable, "-c", SAMPLED_MEMORY_SCRIPT, str(tmp_path), "40"],
                              capture_output=True, text=True, timeout=300)
        assert proc.returncode == 0, proc.stderr
        rows, n_samples, kept, memory_rows, streamed_mb, memory_mb = proc.stdout.split()
        rows, n_samples, kept = int(rows), int(n_samples), int(kept)
        streamed_mb, memory_mb = float(streamed_mb), float(memory_mb)
        size_mb = (rows * engine.BYTES_PER_ROW + n_samples * engine.BYTES_PER_SAMPLE) / 1e6
        if memory_mb > size_mb:
            break
    assert n_samples == 40 * 20000 + 1 and rows == int(memory_rows) > n_samples and kept < rows / 20
    assert memory_mb > size_mb, (memory_mb, size_mb)
    assert streamed_mb < 0.3 * size_mb, (streamed_mb, size_mb)
    with h5py.File(tmp_path / "stream.h5", "r") as f:
        assert f["trajectory/t"].shape == (rows,) and f["samples/t"].shape == (n_samples,)


def test_simulate_command_streams_a_sampled_run_into_the_same_file(tmp_path, monkeypatch):
    monkeypatch.setattr(engine, "SAMPLED_CHUNK_SAMPLES", 300)  # the command runs in this process
    sets = SAMPLED["full-integral"]
    args = [a for s in sets for a in ("--set", s)]
    res = CliRunner().invoke(app, ["simulate", "-o", str(tmp_path / "cli.h5"), "--json", *args])
    assert res.exit_code == 0, res.output
    in_memory(config.load(None, sets), tmp_path / "memory.h5")
    assert_same_file(tmp_path / "memory.h5", tmp_path / "cli.h5")
    with h5py.File(tmp_path / "cli.h5", "r") as f:
        assert f["samples/x"].maxshape == (None, 5)  # streamed
