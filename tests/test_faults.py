"""Fault cases (issue 9): signals, interrupted writes, stale temporary files, output paths,
budgets, long runs, inputs that pass validation but would break later, error messages."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import h5py
import numpy as np
import pytest
from typer.testing import CliRunner

from conftest import FIG413_YAML
from fricobs import _files, config, engine, experiment
from fricobs.cli import app
from fricobs.errors import RunError

LONG = ["--set", "simulation.t_end=1e6", "--set", "compensation.r=1.05", "--set", "observer.L=73.5",
        "--set", "simulation.output_dt=0.5", "--set", "simulation.max_steps=1000000000000"]  # minutes of solving


def invoke(*args):
    return CliRunner().invoke(app, list(args))


def start(*args, cwd):
    return subprocess.Popen([sys.executable, "-m", "fricobs", *args], cwd=cwd, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)


# ------------------------------------------------------------------ signals


@pytest.mark.parametrize("sig,code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)], ids=["SIGINT", "SIGTERM"])
def test_signal_while_solving_exits_with_its_code_and_leaves_the_old_file(tmp_path, sig, code):
    out = tmp_path / "r.h5"
    out.write_bytes(b"previous result")
    # load the compiled kernels into the on-disk cache first, so the subprocess is solving when signalled
    engine.simulate(config.load(None, [a for a in LONG if a != "--set"][:1] + ["simulation.t_end=1"]))
    proc = start("simulate", "-o", str(out), "--json", *LONG, cwd=tmp_path)
    # the readiness marker: the run streams into its temporary file chunk by chunk, so once that file has grown
    # after its creation the command is solving (imports and cache load are over) and is deep in a 1e6 s run
    tmp = tmp_path / f".r.h5.tmp-{proc.pid}"
    deadline = time.monotonic() + 120.0
    first = None
    while True:
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, "the run never started streaming"
        try:  # (a probe of the output's folder may create and remove a file of that name first)
            size = tmp.stat().st_size
        except FileNotFoundError:
            size = None
        if size is not None and first is not None and size > first:
            break
        first = size if first is None else first
        time.sleep(0.02)
    proc.send_signal(sig)
    stdout, stderr = proc.communicate(timeout=60)
    assert proc.returncode == code, stderr
    assert "Traceback" not in stderr
    assert json.loads(stdout)["error"]["kind"] == "interrupted"
    assert out.read_bytes() == b"previous result"
    assert not [p for p in tmp_path.iterdir() if ".tmp-" in p.name]


def test_signal_during_a_write_is_held_until_the_write_is_done_and_nothing_is_replaced(tmp_path):
    target = tmp_path / "r.h5"
    target.write_bytes(b"previous")
    with pytest.raises(_files.Interrupted) as info:
        with _files.atomic_path(target) as tmp:
            tmp.write_bytes(b"half")
            os.kill(os.getpid(), signal.SIGINT)  # held back: the block goes on
            tmp.write_bytes(b"whole new content")
    assert info.value.signum == signal.SIGINT
    assert target.read_bytes() == b"previous"
    assert list(tmp_path.iterdir()) == [target]
    # handlers are restored: SIGINT raises KeyboardInterrupt again
    with pytest.raises(KeyboardInterrupt):
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(1.0)


def test_stale_temporary_files_of_dead_processes_are_removed(tmp_path):
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    stale = tmp_path / f".r.h5.tmp-{dead.pid}"
    stale.write_bytes(b"x" * 1000)
    alive = tmp_path / f".r.h5.tmp-{os.getppid()}"  # a running process: kept
    alive.write_bytes(b"y")
    res = invoke("simulate", "-o", str(tmp_path / "r.h5"), "--json")
    assert res.exit_code == 0, res.output
    assert not stale.exists() and alive.exists()
    with h5py.File(tmp_path / "r.h5") as f:
        assert "trajectory" in f


# ------------------------------------------------------------------ output paths, before any work


@pytest.mark.parametrize("target,piece", [
    ("/proc/fricobs-test.h5", "cannot write there"),
    ("DIR", "is a directory"),
    ("FILE/x.h5", "is a file, not a folder"),
    ("out.txt", "expected a .h5 or .hdf5 file name"),
])
def test_bad_output_paths_are_refused_before_the_run(tmp_path, monkeypatch, target, piece):
    from fricobs import engine

    def ran(*args, **kwargs):
        raise AssertionError("the run started before the output path was checked")

    monkeypatch.setattr(engine, "simulate", ran)  # refused before a 1e6 s run: the engine is never called
    (tmp_path / "FILE").write_text("a file")
    (tmp_path / "DIR.h5").mkdir()
    target = target.replace("DIR", str(tmp_path / "DIR.h5")).replace("FILE", str(tmp_path / "FILE"))
    if not target.startswith("/"):
        target = str(tmp_path / target)
    res = invoke("simulate", "-o", target, "--set", "simulation.t_end=1e6", "--json")
    assert res.exit_code == 2
    assert json.loads(res.stdout)["error"]["kind"] == "usage"
    assert piece in res.stderr if res.stderr else piece in res.output


def test_output_equal_to_an_input_is_refused(tmp_path):
    cfg = tmp_path / "c.h5"  # a config that happens to have an .h5 name
    cfg.write_text(FIG413_YAML)
    res = invoke("simulate", str(cfg), "-o", str(cfg))
    assert res.exit_code == 2 and "is also an input" in res.output
    assert cfg.read_text() == FIG413_YAML


def test_output_larger_than_the_limit_is_refused_with_its_size():
    res = invoke("simulate", "--set", "simulation.output_dt=1e-300", "--json")
    assert res.exit_code == 2
    err = json.loads(res.stdout)["error"]
    assert err["kind"] == "usage" and "MB" in err["message"] and "2e+301" in err["message"]
    res = invoke("simulate", "--set", "simulation.output_dt=1e-4", "--set", "simulation.max_output_mb=1")
    assert res.exit_code == 2 and "above the limit of 1 MB" in res.output


# ------------------------------------------------------------------ budgets and long runs


@pytest.mark.parametrize("treatment", [["friction.treatment=switch"], ["friction.treatment=event", "friction.eta=~"]],
                         ids=["switch", "event"])
def test_max_steps_holds_for_every_treatment(treatment):
    cfg = config.loads(FIG413_YAML, "c.yaml", [*treatment, "simulation.max_steps=1000", "compensation.r=1.05",
                                               "simulation.t_end=1000"])
    with pytest.raises(RunError, match="too many steps"):
        engine.simulate(cfg)
    cfg = config.override(cfg, {"simulation.t_end": 2.0, "simulation.max_steps": 10**6})
    assert engine.simulate(cfg).stats["steps"] <= 10**6


def test_limit_cycle_runs_past_the_time_resolution_of_a_global_clock():
    """r = 1.05, L = 73.5, switch model, default tolerances: this stopped at t = 1300.9 s with a step
    below the resolution of t; chunks in local time keep it going, on the same cycle."""
    cfg = config.loads(FIG413_YAML, "c.yaml", ["compensation.r=1.05", "observer.L=73.5", "simulation.t_end=1500"])
    tr = engine.simulate(cfg)
    assert tr.t[-1] == 1500.0
    late, early = tr.t > 1400, (tr.t > 100) & (tr.t < 200)
    amp_late, amp_early = np.max(np.abs(tr.x[late, 0])), np.max(np.abs(tr.x[early, 0]))
    assert amp_late == pytest.approx(amp_early, rel=1e-6)  # the same limit cycle
    assert np.all(np.diff(tr.t) > 0)


def test_limit_cycle_on_an_output_grid_is_periodic_with_the_every_step_period():
    """On a 0.05 s output grid the x2 = 0 section is spoiled by the stick/slip kink (and grid
    aliasing fakes three periods); the mid-level section of x1 gives the period of the run that keeps
    every step. Oracle: the every-step run's x2 = 0 section (about 2e4 rows per period)."""
    sets = ["compensation.r=1.05", "observer.L=73.5", "simulation.t_end=300"]
    every = experiment.run(config.loads(FIG413_YAML, "c.yaml", sets), tail=100.0).steady
    grid = experiment.run(config.loads(FIG413_YAML, "c.yaml", [*sets, "simulation.output_dt=0.05"]), tail=100.0)
    assert every.classification == grid.steady.classification == "periodic"
    assert len(grid.trajectory.t) == 6001
    # the grid's return times come from a cubic Hermite interpolant of x1: error O(dt^4) ~ 1e-6 s here
    assert grid.steady.period == pytest.approx(every.period, rel=1e-6)


def test_default_step_budget_grows_with_t_end():
    """The default budget lets a limit cycle (about 240 steps per second) run to 1e5 s; an explicit
    max_steps is kept as given."""
    sim = config.loads(FIG413_YAML, "c.yaml", ["simulation.t_end=1e5"]).simulation
    assert sim.max_steps is None and sim.step_budget >= 240 * 1e5 * 4
    assert config.loads(FIG413_YAML, "c.yaml", []).simulation.step_budget == config.DEFAULT_MIN_STEPS
    assert config.loads(FIG413_YAML, "c.yaml", ["simulation.max_steps=7"]).simulation.step_budget == 7


# ------------------------------------------------------------------ inputs and messages


@pytest.mark.parametrize("args,piece", [
    (["simulate", "--set", "simulation.max_steps=99999999999999999999"], "simulation.max_steps"),
    (["lyapunov-regions", "--L", "nan"], "finite"),
    (["lyapunov-regions", "--range", "inf"], "finite"),
    (["lyapunov-regions", "--points", "100000"], "--points"),
    (["equilibrium-set", "--map", "observer.L=10:20:3", "--map", "observer.L=30:40:3"], "different keys"),
    (["equilibrium-set", "--map", "observer.L=1:inf:3", "--map", "controller.n1=0.1:1:3"], "finite"),
    (["equilibrium-set", "--map", "observer.L=a:b:c", "--map", "controller.n1=0.1:1:3"], "observer.L=a:b:c"),
])
def test_inputs_that_would_break_later_get_one_line_and_exit_2(args, piece):
    res = invoke(*args, "--json")
    assert res.exit_code == 2, res.output
    assert "Traceback" not in res.output
    err = json.loads(res.stdout)["error"]
    assert piece in err["message"]


def test_json_failure_is_one_object_with_kind_message_field():
    res = invoke("simulate", "--set", "observer.L=-1", "--json")
    assert res.exit_code == 2
    obj = json.loads(res.stdout)
    assert set(obj["error"]) == {"kind", "message", "field"} and obj["error"]["field"] == "observer.L"
    res = invoke("simulate", "--set", "simulation.max_steps=5", "--json")
    assert res.exit_code == 1
    assert json.loads(res.stdout)["error"]["kind"] == "run"


def test_no_markup_or_emoji_in_user_text():
    res = invoke("validate", "--set", "observer.L=[bold]:b:x")
    assert res.exit_code == 2
    assert "[bold]:b:x" in res.output


def test_real_process_no_traceback_on_a_missing_config(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "fricobs", "simulate", str(tmp_path / "none.yaml")],
                          capture_output=True, text=True, cwd=tmp_path)
    assert proc.returncode == 2 and proc.stderr.startswith("error: ") and "Traceback" not in proc.stderr
    assert not Path(tmp_path / "results").exists()


@pytest.mark.parametrize("sets", [[], ["friction.treatment=event", "friction.eta=~"], ["sampling.rate=10"]],
                         ids=["switch", "event", "sampled"])
def test_output_of_every_accepted_step_is_bounded_while_running(sets):
    """Without output_dt the size is not known in advance: the run stops once it passes the limit."""
    cfg = config.loads(FIG413_YAML, "c.yaml", [*sets, "compensation.r=1.05", "observer.L=73.5",
                                               "simulation.t_end=400", "simulation.max_output_mb=0.5"])
    with pytest.raises(RunError, match="max_output_mb"):
        engine.simulate(cfg)
    # the same run to a short end time fits and is unchanged by the limit
    short = config.override(cfg, {"simulation.t_end": 2.0})
    unlimited = config.override(short, {"simulation.max_output_mb": 1e4})
    np.testing.assert_array_equal(engine.simulate(short).x, engine.simulate(unlimited).x)


@pytest.mark.parametrize("args", [["simulate", "--bogus"], ["simulate", "a.yaml", "b.yaml"],
                                  ["lyapunov-regions", "--points", "abc"], ["no-such-command"]])
def test_real_process_usage_errors_are_one_line_and_exit_2(tmp_path, args):
    proc = subprocess.run([sys.executable, "-m", "fricobs", *args, "--json"], capture_output=True, text=True,
                          cwd=tmp_path)
    assert proc.returncode == 2
    assert proc.stderr.startswith("error: ") and proc.stderr.count("\n") == 1, proc.stderr
    assert "Traceback" not in proc.stderr and "Usage:" not in proc.stderr
    assert json.loads(proc.stdout)["error"]["kind"] == "usage"


def test_steps_below_the_resolution_of_local_time_start_a_new_chunk():
    """Tight tolerances on the switch band (L = 35, figure 4.7's oscillation) need steps near 1e-13 s,
    below the resolution of t = 70 s: this failed there ("step size fell below the floating-point
    resolution of t"); the engine now goes on in a new chunk of local time from the last step."""
    cfg = config.loads(FIG413_YAML, "c.yaml", ["observer.L=35", "simulation.x0=[0.001, 0.001, 0.002]",
                                               "simulation.t_end=100", "simulation.rtol=1e-12",
                                               "simulation.atol=1e-14"])
    tr = engine.simulate(cfg)
    # steps below the spacing of doubles near t = 76 s (1.4e-14 s) can share one global time value:
    # the output times never decrease, and the run ends at t_end
    assert tr.t[-1] == 100.0 and np.all(np.diff(tr.t) >= 0)
    # the same motion as at the default tolerances, to their accuracy (the oscillation persists)
    loose = engine.simulate(config.override(cfg, {"simulation.rtol": 1e-10, "simulation.atol": 1e-12}))
    assert np.max(np.abs(tr.x[tr.t > 50, 0])) == pytest.approx(np.max(np.abs(loose.x[loose.t > 50, 0])), rel=1e-3)
