"""Papercuts of issue 21: what a new user sees first."""

from __future__ import annotations

import threading
import time

from fricobs import report


class _FakeBar:
    def stop(self):
        pass


def _record(monkeypatch):
    labels = []

    def start(self, *columns, **task):
        labels.append(task["label"])
        self.bar = _FakeBar()

    monkeypatch.setattr(report._LazyBar, "start", start)
    monkeypatch.setattr(report._LazyBar, "update", lambda self, **values: labels.append(values["label"]))
    return labels


def _wait_for(condition, what, timeout=30.0):
    """Poll ``condition`` until it holds (a readiness marker, not a guessed duration); fail after ``timeout`` s."""
    deadline = time.monotonic() + timeout
    while not condition():
        assert time.monotonic() < deadline, f"timed out waiting for {what}"
        time.sleep(0.01)


def _timers():
    return [t for t in threading.enumerate() if isinstance(t, threading.Timer)]


def test_the_bar_says_compiling_until_the_run_reports_a_time(monkeypatch):
    """The first command after an install compiles for seconds before the run reports t: the bar says so
    instead of standing at t = 0, then turns into the simulation's bar."""
    labels = _record(monkeypatch)
    with report.progress_bar(10.0, delay=0.05) as update:
        _wait_for(lambda: labels, "the bar's timer to show it")  # compiling: no time reported yet
        update(1.0)
    assert labels[0] == report.COMPILING and labels[-1] == "simulating"


def test_a_warm_run_shows_only_the_simulation(monkeypatch):
    labels = _record(monkeypatch)
    with report.progress_bar(10.0, delay=0.2) as update:
        update(0.0)  # the run started at once (kernels loaded from the cache), before the delay: no bar yet
        timers = _timers()
        assert timers and not labels
        for timer in timers:  # the delay's timer has fired, and shown nothing: the run had reported a time
            timer.join(timeout=30.0)
            assert not timer.is_alive()
        assert not labels
        update(2.0)
    assert labels and set(labels) == {"simulating"}


def test_help_lists_the_commands_in_workflow_order():
    from typer.testing import CliRunner

    from fricobs.cli import app
    from fricobs.cli.options import WORKFLOW

    out = CliRunner().invoke(app, ["--help"]).stdout
    listed = [line.split()[0] for line in out.split("Commands:")[1].splitlines() if line.startswith("  ")]
    assert listed == list(WORKFLOW)  # every command has its place (a new one is added to WORKFLOW)


def test_figure_titles_stay_inside_the_figure(tmp_path):
    """A long parameter line (chapter 4's seeded random states) is wrapped, not cut off at both edges."""
    from fricobs import config, experiment, plots, results

    cfg = config.load(None, ["simulation.t_end=1", "simulation.x0=[0.0917371, -0.0472183, 0.0436827]",
                             "friction.eta=1.234567e-9", "observer.L=35.123456", "compensation.r=0.987654"])
    run = experiment.run(cfg)
    path = results.write_simulation(tmp_path / "long-title-run.h5", run.trajectory, cfg, run.summary, "test")
    for kind in ("states", "phase", "mode"):
        fig = plots.figure(path, kind).figure
        fig.canvas.draw()
        box = fig._suptitle.get_window_extent(fig.canvas.get_renderer())
        assert box.x0 >= 0 and box.x1 <= fig.bbox.width, (kind, fig._suptitle.get_text())


def test_the_simulation_table_shows_the_names_of_the_states(tmp_path):
    """Brackets in a table cell are text: rich took "[x1, x2, xh]" for a style tag and dropped it."""
    import os
    import subprocess
    import sys

    out = subprocess.run([sys.executable, "-m", "fricobs", "simulate", "--set", "simulation.t_end=1", "-o",
                          str(tmp_path / "s.h5")], capture_output=True, text=True, env={**os.environ, "COLUMNS": "200"})
    assert out.returncode == 0, out.stderr
    assert "final state [x1, x2, xh]" in out.stdout


def test_a_chosen_cache_folder_is_keyed_by_the_numerics_too(tmp_path):
    """With NUMBA_CACHE_DIR set the compiled copies go to <dir>/<source hash>: a copy compiled from other
    numerics is never loaded (the folder used to be taken as it was)."""
    import os
    import subprocess
    import sys

    from fricobs import _jit

    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache")}
    out = subprocess.run([sys.executable, "-c", "import numba, fricobs._jit; print(numba.config.CACHE_DIR)"],
                         capture_output=True, text=True, env=env, check=True)
    assert out.stdout.strip() == str(tmp_path / "cache" / _jit.source_hash())
