"""``fricobs sweep``: spec parsing and validation, known classifications, identical tables for every
executor, worker count and interruption (SIGKILL / SIGINT and --resume), the lock, journal conflicts."""

from __future__ import annotations

import contextlib
import json
import os
import signal
import sqlite3
import subprocess
import sys
import time
from pathlib import Path

import h5py
import numpy as np
import pytest
from typer.testing import CliRunner

import oracles
from conftest import FIG413_YAML
from fricobs import config
from fricobs.cli import app
from fricobs.sweep import journal as journal_mod
from fricobs.sweep import runner
from fricobs.sweep import spec as spec_mod

cli = CliRunner()

KNOWN = FIG413_YAML + """\
sweep:
  axes:
    compensation.r: [0.9, 1.05, 1.0]
    observer.L: [74, 73.5, 74]
    simulation.t_end: [150, 150, 150]
  zip: true
  initial_conditions:
    list: [[1.0, 0.0, 0.0], [0.2, 0.0, 0.0], [-0.3, 0.1, 0.0]]
  tail: 50
"""
# 15 points: r over the rest-set / origin / limit-cycle range, three seeded random initial states
SMALL = FIG413_YAML.replace("t_end: 20", "t_end: 120") + """\
sweep:
  axes:
    compensation.r: {start: 0.95, stop: 1.05, num: 5}
  initial_conditions:
    random: {n: 3, low: -0.5, high: 0.5, seed: 7}
  tail: 40
"""
# 48 limit-cycle points of about 20 ms each: long enough to be killed half way
SLOW = FIG413_YAML.replace("t_end: 20", "t_end: 150") + """\
sweep:
  axes:
    compensation.r: {start: 1.03, stop: 1.08, num: 6}
    observer.L: [73.5, 74]
  initial_conditions:
    random: {n: 4, low: -0.5, high: 0.5, seed: 3}
  tail: 40
"""


def invoke(*args):
    result = cli.invoke(app, [str(a) for a in args])
    if result.exception is not None and not isinstance(result.exception, SystemExit):
        raise result.exception
    return result


def write(tmp_path: Path, name: str, text: str) -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def csv_rows(path: Path) -> list[dict]:
    import csv

    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def h5_table(path: Path) -> dict[str, np.ndarray]:
    with h5py.File(path, "r") as f:
        return {k: v[()] for k, v in f["sweep"].items()}


def assert_same_outputs(a: Path, b: Path) -> None:
    assert a.with_suffix(".csv").read_bytes() == b.with_suffix(".csv").read_bytes()
    md = [p.with_suffix(".md").read_text().split("\n", 1)[1] for p in (a, b)]  # the title names the file
    assert md[0] == md[1]
    ta, tb = h5_table(a), h5_table(b)
    assert list(ta) == list(tb)
    for name in ta:
        np.testing.assert_array_equal(ta[name], tb[name], err_msg=name)


def run_cli(*args, cwd=None, **kw) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "fricobs", "sweep", *map(str, args)], cwd=cwd,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kw)


def wait_for_points(journal: Path, at_least: int, proc: subprocess.Popen, timeout: float = 180.0) -> int:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if journal.exists():
            try:
                with sqlite3.connect(f"file:{journal}?mode=ro", uri=True) as db:
                    n = db.execute("SELECT COUNT(*) FROM points").fetchone()[0]
                if n >= at_least:
                    return n
            except sqlite3.OperationalError:  # tables not created yet
                pass
        assert proc.poll() is None, proc.communicate()
        time.sleep(0.01)
    raise AssertionError("the sweep journaled too few points in time")


# ------------------------------------------------------------------ spec


@pytest.mark.parametrize("text, values", [
    ("0.9,1.0,1.05", [0.9, 1.0, 1.05]),
    ("10:100:10", np.linspace(10, 100, 10).tolist()),
    ("1:100:3:log", [1.0, 10.0, 100.0]),
    ("range(10, 40, 10)", [10, 20, 30]),
    ("range(0.5, 1.0, 0.25)", [0.5, 0.75]),
    ("linspace(0, 1, 3)", [0.0, 0.5, 1.0]),
    ("geomspace(1, 100, 3)", [1.0, 10.0, 100.0]),
    ("logspace(1, 3, 3)", [10.0, 100.0, 1000.0]),  # numpy's logspace: exponents of 10
    ("switch,event", ["switch", "event"]),
    ("35", [35]),
])
def test_axis_syntax(text, values):
    axis = spec_mod.parse_axis_option(f"observer.L={text}")
    assert axis.key == "observer.L"
    assert axis.values == pytest.approx(values) if not isinstance(values[0], str) else axis.values == values


def test_points_order_and_ics():
    base = config.loads(FIG413_YAML)
    section = config.Section("sweep", {"axes": {"observer.L": [35, 74], "compensation.r": [0.9, 1.0]},
                                       "initial_conditions": {"grid": {"x1": [0.1, 0.2]}}}, "<t>", {}, set())
    spec = spec_mod.parse(section, base)
    points = spec.points(base)
    assert len(points) == spec.count(base) == 8
    assert points[0] == {"observer.L": 35, "compensation.r": 0.9, "simulation.x0": [0.1, 0.0, 0.0]}
    assert points[1]["simulation.x0"] == [0.2, 0.0, 0.0]  # initial states fastest
    assert points[2]["compensation.r"] == 1.0 and points[4]["observer.L"] == 74  # first axis slowest
    rnd = {"random": {"n": 4, "low": -0.5, "high": 0.5, "seed": 1}}
    a = spec_mod.initial_conditions(rnd, [0, 0, 0])
    assert a == spec_mod.initial_conditions(rnd, [0, 0, 0]) and len(a) == 4
    assert np.all(np.abs(a) <= 0.5)


def test_bad_axis_value_names_axis_value_and_field(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    cfg = write(tmp_path, "s.yaml", FIG413_YAML + "sweep:\n  axes:\n    controller.n1: [0.4, -1.0]\n")
    res = invoke("sweep", cfg, "-o", "out.h5")
    assert res.exit_code == 2, res.output
    assert "s.yaml:10: sweep.axes.controller.n1: value -1.0: controller.n1: " in res.stderr, res.stderr
    assert "greater than 0" in res.stderr
    res = invoke("sweep", cfg, "-o", "out.h5", "--axis", "observer.L=-5,10")
    assert res.exit_code == 2
    assert "--axis observer.L: value -5: observer.L: " in res.stderr, res.stderr
    res = invoke("sweep", cfg, "-o", "out.h5", "--axis", "observer.LL=1,2")
    assert res.exit_code == 2 and "observer.LL" in res.stderr and "did you mean observer.L" in res.stderr
    # the engine's own checks too: a band narrower than the tolerance
    res = invoke("sweep", cfg, "-o", "out.h5", "--axis", "friction.eta=1e-9,1e-12")
    assert res.exit_code == 2 and "--axis friction.eta: value 1e-12: simulation.atol" in res.stderr, res.stderr
    assert not list(tmp_path.glob("out*")), "nothing may start before every point is valid"


@pytest.mark.parametrize("section, pieces", [
    ("  axes:\n    observer.L: {start: 10, stop: 20}\n", ["s.yaml:10:", "sweep.axes.observer.L", "missing num"]),
    ("  axes:\n    observer.L: {start: 10, stop: 20, num: 2.5}\n", ["sweep.axes.observer.L", "num", "integer"]),
    ("  axes:\n    observer.L: '1:2'\n", ["sweep.axes.observer.L", "start:stop:num"]),
    ("  axes:\n    observer.L: [1, 2]\n  tail: -1\n", ["s.yaml:11:", "sweep.tail", "> 0"]),
    ("  axes:\n    observer.L: [1, 2]\n  tial: 5\n", ["s.yaml:11:", "sweep.tial", "unknown key"]),
    ("  initial_conditions:\n    list: [[1, 2]]\n", ["sweep.initial_conditions", "three numbers"]),
    ("  initial_conditions:\n    random: {n: 3, low: 0, high: 1}\n", ["sweep.initial_conditions", "missing: seed"]),
    ("  axes:\n    observer.L: [1, 2]\n    compensation.r: [1]\n  zip: true\n", ["zip", "equal lengths"]),
    ("  axes:\n    simulation.x0: [1, 2]\n", ["simulation.x0", "initial_conditions"]),
    ("  tail: 5\n", ["nothing to sweep"]),
])
def test_bad_spec(tmp_path, section, pieces):
    cfg = write(tmp_path, "s.yaml", FIG413_YAML + "sweep:\n" + section)
    res = invoke("sweep", cfg, "-o", tmp_path / "out.h5")
    assert res.exit_code == 2, res.output
    assert "Traceback" not in res.output
    for piece in pieces:
        assert piece in res.stderr, (piece, res.stderr)


def test_dry_run(tmp_path):
    cfg = write(tmp_path, "s.yaml", SMALL)
    res = invoke("sweep", cfg, "-o", tmp_path / "out.h5", "--dry-run", "--json")
    assert res.exit_code == 0, res.output
    data = json.loads(res.stdout)
    assert data["points"] == 15 and len(data["first"]) == 5
    assert data["first"][1]["compensation.r"] == 0.95
    res = invoke("sweep", cfg, "-o", tmp_path / "out.h5", "--dry-run", "--axis", "observer.L=35,74")
    assert res.exit_code == 0 and res.stdout.startswith("30 points")
    assert not list(tmp_path.glob("out*"))


# ------------------------------------------------------------------ results


def test_known_classifications(tmp_path):
    cfg = write(tmp_path, "known.yaml", KNOWN)
    out = tmp_path / "known.h5"
    res = invoke("sweep", cfg, "-o", out, "--workers", "1", "--json")
    assert res.exit_code == 0, res.output
    payload = json.loads(res.stdout)
    assert {k: payload[k] for k in ("points", "done", "ran", "failed")} == {"points": 9, "done": 9, "ran": 9,
                                                                            "failed": 0}
    assert payload["output"] == str(out)
    rows = csv_rows(out.with_suffix(".csv"))
    assert [r["classification"] for r in rows] == ["rest_set"] * 3 + ["periodic"] * 3 + ["rest_origin"] * 3
    # the r = 1.05 rows: the cycle of a plain solve_ivp integration of (4.4) with the switch model's band
    # crossings as events (tests/oracles.py, tolerances there)
    ref = oracles.settled_cycle(1.05, 73.5, "switch")
    for r in rows[3:6]:
        assert float(r["period"]) == pytest.approx(ref.period, abs=oracles.PERIOD)
        assert float(r["x1_max_abs"]) == pytest.approx(ref.x1_max, abs=oracles.X1)
    assert all(r["period"] == "" for r in rows[:3] + rows[6:])
    assert {"index", "compensation.r", "observer.L", "x0_1", "x0_2", "x0_3", "status", "classification",
            "x1_final", "xh_final", "e_final", "x1_max_abs", "period", "steps", "message"} <= set(rows[0])
    with h5py.File(out, "r") as f:
        for key in ("fricobs_version", "created", "command", "config_yaml", "config_sha256"):
            assert key in f.attrs
        assert f.attrs["kind"] == "sweep"
        assert "sweep" not in f.attrs["config_yaml"]
        assert json.loads(f["sweep"].attrs["axes"]) == ["compensation.r", "observer.L", "simulation.t_end"]
        assert f["timing/wall_s"].shape == (9,)
        assert list(f["sweep/classification"].asstr()[()]) == [r["classification"] for r in rows]
    assert "| 1.05 | 73.5 | 150 | 3 |" in out.with_suffix(".md").read_text()
    assert not journal_mod.journal_path(out).exists() and not journal_mod.lock_path(out).exists()
    for kind in ("bifurcation", "coexistence"):
        res = invoke("plot", out, "--kind", kind, "--json")
        assert res.exit_code == 0, res.output
        assert Path(json.loads(res.stdout)["figure"]).stat().st_size > 10_000


def test_workers_1_and_2_identical(tmp_path):
    cfg = write(tmp_path, "s.yaml", SMALL)
    one, two = tmp_path / "one.h5", tmp_path / "two.h5"
    assert invoke("sweep", cfg, "-o", one, "--workers", "1", "--json").exit_code == 0
    res = invoke("sweep", cfg, "-o", two, "--workers", "2", "--json")
    assert res.exit_code == 0 and json.loads(res.stdout)["workers"] == 2
    assert_same_outputs(one, two)
    kinds = {r["classification"] for r in csv_rows(one.with_suffix(".csv"))}
    assert {"rest_set", "rest_origin", "periodic"} <= kinds


def test_failed_points_recorded_and_exit_3(tmp_path):
    cfg = write(tmp_path, "s.yaml", FIG413_YAML + "sweep:\n  axes:\n    simulation.max_steps: [5, 5000000]\n")
    out = tmp_path / "f.h5"
    res = invoke("sweep", cfg, "-o", out, "--workers", "1", "--json")
    assert res.exit_code == 3, res.output
    assert json.loads(res.stdout)["failed"] == 1
    failed, ok = csv_rows(out.with_suffix(".csv"))
    assert (failed["status"], failed["classification"], failed["steps"]) == ("failed", "failed", "-1")
    assert "step" in failed["message"] and failed["x1_final"] == ""
    assert (ok["status"], ok["classification"]) == ("done", "rest_origin")


# ------------------------------------------------------------------ journal, lock, resume


def test_kill_and_resume_identical(tmp_path):
    cfg = write(tmp_path, "slow.yaml", SLOW)
    out, ref = tmp_path / "out.h5", tmp_path / "ref.h5"
    proc = run_cli(cfg, "-o", out, "--workers", "1")
    killed_at = wait_for_points(journal_mod.journal_path(out), 5, proc)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    with sqlite3.connect(journal_mod.journal_path(out)) as db:
        journaled = db.execute("SELECT COUNT(*) FROM points").fetchone()[0]
    assert killed_at <= journaled < 48, "killed too late to test anything"
    assert not out.exists() and not out.with_suffix(".csv").exists()
    res = invoke("sweep", cfg, "-o", out, "--workers", "2")
    assert res.exit_code == 2 and "--resume" in res.stderr and f"{journaled} of 48 points" in res.stderr
    res = invoke("sweep", cfg, "-o", out, "--workers", "2", "--resume", "--json")
    assert res.exit_code == 0, res.output
    payload = json.loads(res.stdout)
    assert (payload["ran"], payload["done"], payload["resumed"]) == (48 - journaled, 48, journaled)
    assert invoke("sweep", cfg, "-o", ref, "--workers", "2").exit_code == 0
    assert_same_outputs(out, ref)
    assert not journal_mod.journal_path(out).exists()


@pytest.mark.parametrize("workers, signum, after", [("2", signal.SIGINT, 8), ("1", signal.SIGINT, 3),
                                                     ("1", signal.SIGTERM, 3)], ids=["pool-INT", "in-process-INT",
                                                                                     "in-process-TERM"])
def test_a_signal_stops_the_sweep_with_exit_130_and_resume_finishes_it(tmp_path, workers, signum, after):
    """In-process (--workers 1) the signal arrives in the main thread, often inside numba's dispatcher, where
    it surfaces as a SystemError caused by the KeyboardInterrupt; it is still the signal (exit 130, journal
    intact), as with the process pool."""
    cfg = write(tmp_path, "slow.yaml", SLOW)
    out = tmp_path / "out.h5"
    proc = run_cli(cfg, "-o", out, "--workers", workers)
    wait_for_points(journal_mod.journal_path(out), after, proc)
    proc.send_signal(signum)
    _, stderr = proc.communicate(timeout=30)
    assert proc.returncode == 130, stderr
    assert "interrupted" in stderr and "--resume" in stderr and "Traceback" not in stderr
    res = invoke("sweep", cfg, "-o", out, "--workers", "1", "--resume", "--json")
    assert res.exit_code == 0, res.output
    assert json.loads(res.stdout)["resumed"] >= after


def test_lock_refuses_a_second_sweep(tmp_path):
    cfg = write(tmp_path, "s.yaml", SMALL)
    out = tmp_path / "out.h5"
    with journal_mod.OutputLock(out):
        res = invoke("sweep", cfg, "-o", out, "--workers", "1")
    assert res.exit_code == 2
    assert "another sweep is writing this output" in res.stderr and f"pid {os.getpid()}" in res.stderr
    assert not out.exists() and not journal_mod.journal_path(out).exists()


def test_resume_with_changed_spec_or_config_refused(tmp_path):
    cfg = write(tmp_path, "s.yaml", SMALL)
    out = tmp_path / "out.h5"
    base, sections = config.load_with_sections(cfg, [], ("sweep",))
    spec = spec_mod.parse(sections["sweep"], base)
    journal_mod.Journal.create(journal_mod.journal_path(out), runner.metadata(base, spec, out)).close()
    res = invoke("sweep", cfg, "-o", out, "--resume", "--axis", "compensation.r=0.9,1.0")
    assert res.exit_code == 2
    assert "cannot resume" in res.stderr and "sweep axis compensation.r: 5 values" in res.stderr, res.stderr
    res = invoke("sweep", cfg, "-o", out, "--resume", "--set", "observer.L=80")
    assert res.exit_code == 2 and "base config observer.L: 74.0 -> 80.0" in res.stderr, res.stderr
    res = invoke("sweep", cfg, "-o", out, "--axis", "compensation.r=0.9,1.0")
    assert res.exit_code == 2 and "different sweep" in res.stderr and "--fresh" in res.stderr
    res = invoke("sweep", cfg, "-o", out, "--axis", "compensation.r=0.9,1.0", "--fresh", "--workers", "1")
    assert res.exit_code == 0, res.output
    assert len(csv_rows(out.with_suffix(".csv"))) == 6


def test_dask_local_cluster_identical(tmp_path):
    from distributed import Client, LocalCluster  # a dependency of fricobs: a broken install fails here

    cluster = LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None)
    Client(cluster).close()
    cfg = write(tmp_path, "s.yaml", SMALL)
    local, dask, remote = tmp_path / "local.h5", tmp_path / "dask.h5", tmp_path / "remote.h5"
    axis = ("--axis", "compensation.r=0.98,1.04")  # 2 x 2 = 4 points
    args = ("--set", "sweep.initial_conditions.random.n=2", *axis)
    assert invoke("sweep", cfg, "-o", local, "--workers", "1", *args).exit_code == 0
    with cluster:  # a running scheduler, reached by its address
        res = invoke("sweep", cfg, "-o", remote, "--scheduler", cluster.scheduler_address, "--json", *args)
    assert res.exit_code == 0, res.output
    res = invoke("sweep", cfg, "-o", dask, "--scheduler", "local", "--workers", "2", "--json", *args)
    assert res.exit_code == 0, res.output
    assert json.loads(res.stdout)["executor"] == "dask"
    assert_same_outputs(local, dask)
    assert_same_outputs(local, remote)


def test_zip_pairs_the_axes_instead_of_their_product(tmp_path):
    cfg = write(tmp_path, "s.yaml", SMALL)
    args = ("--axis", "compensation.r=0.9,1.0,1.05", "--axis", "observer.L=35,74,100", "--dry-run", "--json")
    product = json.loads(invoke("sweep", cfg, *args).stdout)
    zipped = json.loads(invoke("sweep", cfg, *args, "--zip").stdout)
    n_ic = zipped["initial_conditions"]
    assert product["points"] == 9 * n_ic and zipped["points"] == 3 * n_ic
    pairs = [(p["compensation.r"], p["observer.L"]) for p in zipped["first"][::n_ic]]
    assert pairs == [(0.9, 35), (1.0, 74), (1.05, 100)][:len(pairs)]


@pytest.mark.slow
def test_an_unreachable_scheduler_is_one_message_and_exit_2(tmp_path):
    cfg = write(tmp_path, "s.yaml", SMALL)
    proc = run_cli(cfg, "-o", tmp_path / "out.h5", "--scheduler", "tcp://127.0.0.1:9")  # nothing listens on 9
    _, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 2, stderr
    assert "cannot connect to the Dask scheduler" in stderr and "Traceback" not in stderr
    assert not (tmp_path / "out.h5").exists()


# ------------------------------------------------------------- a real Dask cluster on this machine


def _dask(*args, **kw) -> subprocess.Popen:
    """``dask scheduler`` / ``dask worker`` of this environment, in a process group of its own (a worker's
    nanny and its worker process die together)."""
    return subprocess.Popen([str(Path(sys.executable).with_name("dask")), *map(str, args)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True, **kw)


def _kill(proc: subprocess.Popen) -> None:
    with contextlib.suppress(ProcessLookupError):
        os.killpg(proc.pid, signal.SIGKILL)
    proc.wait(timeout=30)


@pytest.mark.slow
def test_a_real_cluster_survives_a_killed_worker_and_a_killed_scheduler_is_resumed_locally(tmp_path):
    """A scheduler and two workers started with the dask commands on 127.0.0.1: one worker SIGKILLed mid-run,
    the sweep still finishes with the table of --workers 1; then the scheduler SIGKILLed mid-run: exit 1,
    and --resume on the local pool finishes with the same table."""
    cfg = write(tmp_path, "slow.yaml", SLOW.replace("t_end: 150", "t_end: 1500"))  # about 0.2 s a point
    local = tmp_path / "local.h5"
    assert invoke("sweep", cfg, "-o", local, "--workers", "2").exit_code == 0
    address_file = tmp_path / "scheduler.json"
    scheduler = _dask("scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard",
                      "--scheduler-file", address_file)
    workers = []
    try:
        deadline = time.monotonic() + 60
        while not address_file.exists() and time.monotonic() < deadline:
            time.sleep(0.1)
        address = json.loads(address_file.read_text())["address"]
        workers = [_dask("worker", address, "--nworkers", "1", "--nthreads", "1", "--no-dashboard")
                   for _ in range(2)]
        out = tmp_path / "cluster.h5"
        proc = run_cli(cfg, "-o", out, "--scheduler", address)
        wait_for_points(journal_mod.journal_path(out), 8, proc)
        assert proc.poll() is None  # still running: the killed worker has a batch in flight
        _kill(workers[0])  # its batch in flight goes to the other worker
        _, stderr = proc.communicate(timeout=600)
        assert proc.returncode == 0, stderr
        assert_same_outputs(local, out)

        again = tmp_path / "again.h5"
        proc = run_cli(cfg, "-o", again, "--scheduler", address)
        wait_for_points(journal_mod.journal_path(again), 8, proc)
        assert proc.poll() is None
        _kill(scheduler)
        _, stderr = proc.communicate(timeout=600)
        assert proc.returncode == 1, stderr
        assert "Traceback" not in stderr and "--resume" in stderr
        res = invoke("sweep", cfg, "-o", again, "--workers", "2", "--resume", "--json")
        assert res.exit_code == 0, res.output
        assert json.loads(res.stdout)["resumed"] >= 8
        assert_same_outputs(local, again)
    finally:
        for p in [*workers, scheduler]:
            _kill(p)
