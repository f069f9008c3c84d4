"""Results as xarray Datasets and pandas DataFrames, progress bars (issue 33, deliverables 2 and 3).

``fricobs.open(path)`` of a file equals what the run returned (values bit for bit, the same attributes), for a
one-link run, an arm (a ``joint`` dimension), a sampled run with drifting friction and adaptation, a sweep and
a branch; tables have typed columns; large trajectories open lazily; a missing xarray or pandas says what to
install; ``progress=True`` shows rich's bar in a terminal and an HTML bar in a notebook, a callable stays a
callback. Short runs keep the file to about 20 s.
"""

from __future__ import annotations

import json
import sys
import time
import tracemalloc
import types
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import xarray as xr

import fricobs
from fricobs import frames
from fricobs import progress as progress_mod
from fricobs.errors import UserError

CONFIGS = Path(__file__).resolve().parents[1] / "configs"


@pytest.fixture(autouse=True)
def in_tmp(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    return tmp_path


def assert_same(a: xr.Dataset, b: xr.Dataset) -> None:
    """Identical Datasets, every variable bit for bit (dtype and bytes), the same attributes."""
    xr.testing.assert_identical(a, b)
    assert list(a.variables) == list(b.variables)
    for name in a.variables:
        va, vb = np.asarray(a[name].values), np.asarray(b[name].values)
        assert va.dtype == vb.dtype, name
        if va.dtype != object:
            assert va.tobytes() == vb.tobytes(), name
        assert a[name].attrs == b[name].attrs, name
    assert set(a.attrs) == set(b.attrs)


def same_attrs(a: dict, b: dict) -> bool:
    return set(a) == set(b) and all(a[k] == b[k] or (a[k] != a[k] and b[k] != b[k]) for k in a)


# ------------------------------------------------------------------ trajectories


def test_a_run_round_trips_through_its_file():
    cfg = fricobs.load_config(None, {"simulation.t_end": 2})
    run = fricobs.run(cfg)
    path = fricobs.save(run, "run.h5")
    ds = fricobs.to_dataset(run)
    assert_same(fricobs.open(path), ds)
    lazy = fricobs.open(path, lazy=True)
    assert type(lazy.x1.data).__name__ == "Array"  # dask: nothing read yet
    assert_same(lazy.load(), ds)
    lazy.close()
    # one variable per state, the error and torques, with units; the config and summary as attributes
    assert ds.sizes == {"t": len(run.trajectory.t)}
    assert [n for n in ds.data_vars][:3] == list(run.trajectory.states) == ["x1", "x2", "xh"]
    assert np.array_equal(ds.xh.values, run.trajectory.state("xh")) and np.array_equal(ds.e.values, run.trajectory.e)
    assert ds.x1.attrs["units"] == "rad" and ds.x2.attrs["units"] == "rad/s" and ds.u.attrs["units"] == "Nm"
    assert ds.t.attrs["units"] == "s" and ds.mode.dtype == np.int8
    assert ds.attrs["config_yaml"] == cfg.to_yaml() and ds.attrs["kind"] == "simulation"
    assert ds.attrs["classification"] == run.steady.classification
    assert ds.attrs["x1_final"] == run.steady.x1_final and json.loads(ds.attrs["states"]) == ["x1", "x2", "xh"]
    assert ds.attrs["solver.method"] == run.trajectory.method
    opened = fricobs.open(path)
    assert opened.encoding["source"] == str(path) and opened.encoding["command"] == "fricobs.save"
    assert "created" in opened.encoding and "created" not in opened.attrs


def test_simulate_result_reads_its_whole_trajectory():
    """``SimulationResult.to_dataset()`` is the file (every row), equal to the same config's run in memory."""
    sim = fricobs.simulate(None, {"simulation.t_end": 2}, output="sim.h5", command="fricobs.save")
    ds = sim.to_dataset()
    run = fricobs.run(sim.config)
    mem = fricobs.to_dataset(run)
    for name in ("x1", "x2", "xh", "e", "u", "mode"):
        assert np.array_equal(ds[name].values, mem[name].values), name
    assert ds.attrs["classification"] == sim.classification == mem.attrs["classification"]
    xr.testing.assert_identical(sim.open(), ds)


def test_an_arm_has_a_joint_dimension():
    run = fricobs.run(fricobs.load_config(CONFIGS / "arm" / "two-link.yaml", {"simulation.t_end": 0.3}))
    path = fricobs.save(run, "arm.h5")
    ds = fricobs.to_dataset(run)
    assert_same(fricobs.open(path), ds)
    assert list(ds.joint.values) == ["shoulder", "elbow"] and ds.attrs["kind"] == "arm"
    n = len(run.trajectory.t)
    for name in ("x1", "x2", "xh", "e", "u", "uc", "friction", "compensation", "mode"):
        assert ds[name].dims == ("t", "joint") and ds[name].shape == (n, 2), name
    assert np.array_equal(ds.x2.sel(joint="elbow").values, run.trajectory.state("x2.elbow"))
    assert ds.x1.attrs["units"] == "rad" and ds.xh.attrs["units"] == "rad/s"


def test_samples_drift_and_adaptation_round_trip():
    cfg = fricobs.load_config(CONFIGS / "adaptive" / "warmup-adaptive.yaml",
                              {"simulation.t_end": 1, "sampling.rate": 500})
    run = fricobs.run(cfg)
    path = fricobs.save(run, "adaptive.h5")
    ds = fricobs.to_dataset(run)
    assert_same(fricobs.open(path), ds)
    assert {"eh", "theta.Fs", "theta.Fc", "Fs+", "b-", "sample_x1", "sample_y", "sample_u_applied"} <= set(ds)
    assert ds["sample_xh"].dims == ("t_sample",) and ds.sizes["t_sample"] == 501
    assert ds["Fs+"].attrs["units"] == "Nm" and ds["b+"].attrs["units"] == "Nms/rad"
    assert ds.attrs["sampling.rate"] == 500


def test_large_trajectories_open_lazily():
    """A 500 001-row file: opened lazily (dask arrays over the file) in a fraction of the memory a full read
    takes; reductions and .load() read it (measured: 0.11 s and 8 MB against 0.30 s and 45 MB)."""
    sim = fricobs.simulate(None, {"simulation.t_end": 50, "simulation.output_dt": 1e-4}, output="big.h5")
    fricobs.open(sim.output, lazy=True).close()  # imports (xarray, dask) out of the measurement
    peaks, times = {}, {}
    for lazy in (True, False):
        tracemalloc.start()
        t0 = time.perf_counter()
        ds = fricobs.open(sim.output, lazy=lazy)
        times[lazy] = time.perf_counter() - t0
        peaks[lazy] = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
        if lazy:
            assert all(type(ds[n].data).__name__ == "Array" for n in ("x1", "x2", "xh", "e", "u", "mode"))
            assert float(ds.x1.max()) == float(np.max(fricobs.open(sim.output, lazy=False).x1.values))
            eager = ds.load()
        ds.close()
    assert ds.sizes["t"] == 500_001
    assert peaks[True] < peaks[False] / 3, peaks
    assert_same(eager, fricobs.open(sim.output, lazy=False))
    # the default reads small files whole and large datasets lazily
    assert isinstance(fricobs.open(sim.output).x1.data, np.ndarray)


# ------------------------------------------------------------------ tables


def test_a_sweep_as_a_typed_dataframe():
    sw = fricobs.sweep(None, {"simulation.t_end": 1}, axes={"compensation.r": [0.9, 1.0]}, workers=1,
                       output="r2.h5")
    df = sw.to_frame()
    opened = fricobs.open("r2.h5")
    assert isinstance(opened, pd.DataFrame) and df.equals(opened) and same_attrs(df.attrs, opened.attrs)
    pd.testing.assert_frame_equal(df, opened, check_exact=True)
    assert list(df.columns) == sw.table.columns and len(df) == sw.points
    for name in ("index", "ic", "steps", "rhs_evals"):
        assert df[name].dtype == np.int64, name
    for name in ("compensation.r", "x0_1", "x1_final", "period"):
        assert df[name].dtype == np.float64, name
    assert isinstance(df["classification"].dtype, pd.CategoricalDtype)
    from fricobs.sweep.worker import CLASSES

    assert tuple(df["classification"].cat.categories) == CLASSES == frames.CLASSES
    assert list(df["classification"].astype(str)) == sw.table.data["classification"]
    assert isinstance(df["status"].dtype, pd.CategoricalDtype) and df["message"].dtype == "string"
    assert df.attrs["kind"] == "sweep" and json.loads(df.attrs["axes"]) == ["compensation.r"]
    assert fricobs.to_frame(sw.table).equals(df)


def test_a_branch_as_a_dataframe():
    br = fricobs.continue_branch(str(CONFIGS / "table-5.2.yaml"), max_points=6, output="branch.h5")
    df = br.to_frame()
    res = fricobs.open("branch.h5")
    assert isinstance(res, frames.ResultFile) and res.kind == "branch"
    assert set(res) == {"branch", "special", "orbits", "origin"}
    pd.testing.assert_frame_equal(df, res.branch, check_exact=True)
    assert same_attrs(df.attrs, res["branch"].attrs)
    assert len(df) == br.points and df["value"].dtype == np.float64 and df["stable"].dtype == bool
    assert df["unstable"].dtype == np.int64 and df["intervals"].dtype == np.int64
    assert [c for c in df if c.startswith("multiplier_")] == ["multiplier_1", "multiplier_2", "multiplier_3"]
    assert df["multiplier_1"].dtype == np.complex128
    mult = br.analysis.tables()[0]["branch"]["multipliers"]
    assert np.array_equal(df["multiplier_2"].to_numpy(), mult[:, 1, 0] + 1j * mult[:, 1, 1])
    assert res.special["kind"].dtype == "string" and res.special["kind"].iloc[0] == "hopf"
    assert res.orbits.x1.dims == ("orbit", "tau") and res.orbits.sizes["tau"] == 200
    assert "branch: DataFrame" in repr(res)
    assert fricobs.to_frame("branch.h5").equals(df)


def test_grids_open_as_datasets():
    gm = fricobs.gain_map(None, axes=["observer.L=40:80:3", "compensation.r=0.8:1.0:4"], output="map.h5")
    ds = gm.open()
    assert ds.x1_max.dims == ("observer.L", "compensation.r") and ds.x1_max.shape == (3, 4)
    assert np.allclose(ds["observer.L"].values, [40, 60, 80]) and ds.x1_max.attrs["units"] == "rad"
    ly = fricobs.lyapunov_regions(None, L="35,80", points=21, output="ly.h5")
    reg = fricobs.open(ly.output)
    assert reg.vdot.dims == ("L", "xh", "x2") and reg.vdot.shape == (2, 21, 21) and reg.positive.dtype == bool


# ------------------------------------------------------------------ errors


def test_missing_packages_say_what_to_install(monkeypatch):
    run = fricobs.run(fricobs.load_config(None, {"simulation.t_end": 0.2}))
    fricobs.save(run, "small.h5")
    monkeypatch.setitem(sys.modules, "xarray", None)  # import xarray raises ImportError
    for call in (lambda: fricobs.to_dataset(run), lambda: fricobs.open("small.h5")):
        with pytest.raises(UserError, match=r"install fricobs\[notebook\]: pip install 'fricobs\[notebook\]'"):
            call()
    monkeypatch.setitem(sys.modules, "pandas", None)
    table = types.SimpleNamespace(columns=["index"], arrays=lambda: {"index": np.arange(2)})
    with pytest.raises(UserError, match=r"pandas; install fricobs\[notebook\]"):
        fricobs.to_frame(table)


def test_bad_inputs_are_user_errors(in_tmp):
    with pytest.raises(UserError, match="no such result file"):
        fricobs.open("missing.h5")
    (in_tmp / "text.h5").write_text("not hdf5")
    with pytest.raises(UserError, match="not a readable HDF5 result file"):
        fricobs.open("text.h5")
    with pytest.raises(UserError, match="expected a run"):
        fricobs.to_dataset(42)
    with pytest.raises(UserError, match="wrote no result file"):
        fricobs.critical_gain().open()


# ------------------------------------------------------------------ progress


def test_progress_true_shows_rich_in_a_terminal(capsys):
    fricobs.sweep(None, {"simulation.t_end": 0.5}, axes={"compensation.r": [0.9, 1.0]}, workers=1,
                  output="p.h5", progress=True)
    err = capsys.readouterr().err
    assert "sweep" in err and "100%" in err
    fricobs.run(fricobs.load_config(None, {"simulation.t_end": 0.5}), progress=True)
    assert "run" in capsys.readouterr().err


def test_progress_true_shows_an_html_bar_in_a_notebook(monkeypatch):
    shown = []

    class Handle:
        def update(self, obj):
            shown.append(obj.data)

    display_mod = types.ModuleType("IPython.display")
    display_mod.HTML = lambda text: types.SimpleNamespace(data=text)
    display_mod.display = lambda obj, display_id=False: (shown.append(obj.data), Handle())[1]
    ipython = types.ModuleType("IPython")
    ipython.display = display_mod

    class ZMQInteractiveShell:
        config: dict = {}

    ipython.get_ipython = lambda: ZMQInteractiveShell()
    monkeypatch.setitem(sys.modules, "IPython", ipython)
    monkeypatch.setitem(sys.modules, "IPython.display", display_mod)
    assert progress_mod.in_notebook()
    fricobs.simulate(None, {"simulation.t_end": 1}, output="nb.h5", progress=True)
    assert shown and "<progress" in shown[-1] and "100%" in shown[-1] and "t = 1 s" in shown[-1]
    assert "simulate" in shown[0]


def test_progress_callables_stay_callbacks(capsys):
    seen = []
    fricobs.sweep(None, {"simulation.t_end": 0.5}, axes={"compensation.r": [0.9, 1.0]}, workers=1,
                  output="c.h5", progress=lambda done, total: seen.append((done, total)))
    assert seen[-1] == (2, 2) and capsys.readouterr().err == ""
    with pytest.raises(UserError, match="expected a callable, True"):
        fricobs.simulate(None, {"simulation.t_end": 0.5}, output="x.h5", progress="yes")
    assert not progress_mod.in_notebook()


def test_reproduce_reports_its_runs(monkeypatch):
    """``reproduce(progress=...)`` counts the chapter's runs (one message of run_chapter each)."""
    from fricobs.thesis import chapters, runner

    ch = chapters.get(2)

    def fake_run_chapter(chapter, out, quick, force, workers, notify):
        for run in chapter.runs:
            notify(f"  {run.name} cached")
        return types.SimpleNamespace(as_dict=lambda: {"counts": {}, "rows": []}, folder=out, rows=[], runs=[])

    monkeypatch.setattr(runner, "run_chapter", fake_run_chapter)
    monkeypatch.setattr("fricobs.thesis.report.failure_message", lambda data: None)
    seen = []
    fricobs.reproduce(2, out="out", progress=lambda done, total: seen.append((done, total)))
    assert seen[0] == (0, len(ch.runs)) and seen[-1] == (len(ch.runs), len(ch.runs)) and len(seen) == len(ch.runs) + 1
