"""A full disk (the process's file-size limit, RLIMIT_FSIZE, fails a write with EFBIG as ENOSPC would) for the
commands that write figures, continuation results and reports (issue 21; simulate and sweep: test_hostile.py):
one message naming the file and the OS error, exit 1, no temporary file, the previous file untouched."""

from __future__ import annotations

import json
import resource
import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from fricobs import config, experiment, results
from fricobs.cli import app
from fricobs.thesis import chapters
from fricobs.thesis.checks import Chapter, Check

PREVIOUS = "the previous file"


def _file_size_limit(nbytes: int):
    def limit():
        import signal

        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # a write past the limit fails with EFBIG, as on a full disk
        resource.setrlimit(resource.RLIMIT_FSIZE, (nbytes, nbytes))
    return limit


def fricobs(args, limit: int, cwd=None):
    return subprocess.run([sys.executable, "-m", "fricobs", *map(str, args)], capture_output=True, text=True,
                          timeout=300, cwd=cwd, preexec_fn=_file_size_limit(limit))


def assert_one_message(proc, path: Path):
    assert proc.returncode == 1, (proc.returncode, proc.stdout, proc.stderr)
    lines = proc.stderr.strip().splitlines()
    assert "Traceback" not in proc.stderr and len(lines) == 1, proc.stderr
    assert f"{path}: cannot write: File too large" in lines[0], lines[0]


def assert_untouched(folder: Path, previous: dict[str, str]):
    """The previous files hold what they held, and nothing else (no temporary file) is in ``folder``."""
    for name, text in previous.items():
        assert (folder / name).read_text() == text, name
    assert not [p.name for p in folder.iterdir() if ".tmp-" in p.name]


@pytest.fixture(scope="module")
def result_file(tmp_path_factory):
    """A small simulation result to draw from."""
    path = tmp_path_factory.mktemp("sim") / "r.h5"
    cfg = config.load(None, ["simulation.t_end=5"])
    run = experiment.run(cfg)
    results.write_simulation(path, run.trajectory, cfg, run.summary, "test")
    return path


@pytest.mark.parametrize("suffix", [".png", ".pdf", ".svg"])
def test_plot_past_the_file_size_limit(tmp_path, result_file, suffix):
    figure = tmp_path / f"fig{suffix}"
    figure.write_text(PREVIOUS)
    proc = fricobs(["plot", result_file, "--kind", "states", "-o", figure], limit=4096)
    assert_one_message(proc, figure)
    assert_untouched(tmp_path, {figure.name: PREVIOUS})
    assert sorted(p.name for p in tmp_path.iterdir()) == [figure.name]


def test_plot_of_a_sweep_folder_past_the_limit_names_the_figure(tmp_path, result_file):
    """plot with several results (one figure of them all): the same."""
    figure = tmp_path / "many.png"
    figure.write_text(PREVIOUS)
    proc = fricobs(["plot", result_file, result_file, "-o", figure], limit=4096)
    assert_one_message(proc, figure)
    assert_untouched(tmp_path, {figure.name: PREVIOUS})


def test_continue_past_the_file_size_limit(tmp_path):
    """The branch's HDF5 file does not fit: refused before h5py writes (HDF5 does not survive a failed write)."""
    out = tmp_path / "branch.h5"
    out.write_text(PREVIOUS)
    (tmp_path / "branch.png").write_text(PREVIOUS)
    proc = fricobs(["continue", "--set", "friction.model=smooth", "--set", "friction.eps=1000",
                    "--set", "friction.treatment=null", "--set", "friction.eta=null",
                    "--max-points", "3", "--no-shooting", "-o", out], limit=256 * 1024)
    assert_one_message(proc, out)
    assert_untouched(tmp_path, {out.name: PREVIOUS, "branch.png": PREVIOUS})
    assert sorted(p.name for p in tmp_path.iterdir()) == ["branch.h5", "branch.png"]


def _chapter(number: int) -> Chapter:
    """A chapter without runs whose one check agrees (the report exits 0 when it is written)."""
    return Chapter(number, "A made-up chapter", (), (Check("Table 9.1", "agrees", "1.0", lambda o: 1.0, expect=1.0,
                                                         tol=1e-9),))


@pytest.fixture()
def chapter_results(tmp_path, monkeypatch):
    monkeypatch.setattr(chapters, "get", lambda n: _chapter(n))
    res = CliRunner().invoke(app, ["reproduce", "--chapter", "2", "--out", str(tmp_path), "--json"])
    assert res.exit_code == 0, res.output
    return tmp_path


def test_report_past_the_file_size_limit(chapter_results):
    out = chapter_results
    ok = fricobs(["report", "--out", out, "--json"], limit=2**30)  # the report as it is, written without a limit
    assert ok.returncode == 0, ok.stderr
    sizes = {name: (out / name).stat().st_size for name in ("REPORT.md", "REPORT.html")}
    (out / "REPORT.md").write_text(PREVIOUS)
    (out / "REPORT.html").write_text(PREVIOUS)
    before = sorted(p.name for p in out.iterdir())
    # the Markdown page does not fit
    proc = fricobs(["report", "--out", out], limit=sizes["REPORT.md"] // 2)
    assert_one_message(proc, out / "REPORT.md")
    assert_untouched(out, {"REPORT.md": PREVIOUS, "REPORT.html": PREVIOUS})
    # the Markdown page fits, the HTML page does not: neither replaces its previous file
    assert sizes["REPORT.html"] > sizes["REPORT.md"]
    proc = fricobs(["report", "--out", out, "--json"], limit=(sizes["REPORT.md"] + sizes["REPORT.html"]) // 2)
    assert_one_message(proc, out / "REPORT.html")
    assert json.loads(proc.stdout)["error"]["kind"] == "run"
    assert_untouched(out, {"REPORT.md": PREVIOUS, "REPORT.html": PREVIOUS})
    assert sorted(p.name for p in out.iterdir()) == before


def test_reproduce_past_the_file_size_limit_leaves_the_chapter_report(chapter_results):
    out = chapter_results / "chapter2"
    previous = {"REPORT.md": (out / "REPORT.md").read_text(), "chapter.json": (out / "chapter.json").read_text()}
    proc = subprocess.run([sys.executable, "-c", "import sys; from fricobs.thesis import chapters; "
                           "sys.path.insert(0, sys.argv[1]); import test_full_disk as t; "
                           "chapters.get = t._chapter; from fricobs.cli import main; "
                           "sys.argv = ['fricobs', 'reproduce', '--chapter', '2', '--out', sys.argv[2]]; main()",
                           str(Path(__file__).parent), str(chapter_results)],
                          capture_output=True, text=True, timeout=300, preexec_fn=_file_size_limit(64))
    assert proc.returncode == 1, proc.stderr
    errors = [line for line in proc.stderr.splitlines() if line.startswith("error:")]  # (and the chapter's title)
    assert "Traceback" not in proc.stderr and len(errors) == 1, proc.stderr
    assert f"error: {out / 'chapter.json'}: cannot write: File too large" in errors[0]
    assert_untouched(out, previous)


class _Full:
    """``os.statvfs`` of a full disk."""

    f_bavail = 0
    f_frsize = 4096


def test_report_on_a_full_disk_in_process(chapter_results, monkeypatch):
    """The free-space side of the check (ENOSPC, which RLIMIT_FSIZE cannot produce): the same message and
    exit, and both pages keep their previous content."""
    out = chapter_results
    (out / "REPORT.md").write_text(PREVIOUS)
    (out / "REPORT.html").write_text(PREVIOUS)
    from fricobs import _files

    monkeypatch.setattr(_files.os, "statvfs", lambda path: _Full())
    res = CliRunner().invoke(app, ["report", "--out", str(out)])
    assert res.exit_code == 1, res.output
    errors = [line for line in res.stderr.splitlines() if line.strip()]
    assert len(errors) == 1 and f"{out / 'REPORT.md'}: cannot write: No space left on device" in errors[0], errors
    assert "MB free" in errors[0]
    assert_untouched(out, {"REPORT.md": PREVIOUS, "REPORT.html": PREVIOUS})


def test_plot_on_a_full_disk_in_process(tmp_path, result_file, monkeypatch):
    figure = tmp_path / "fig.png"
    figure.write_text(PREVIOUS)
    from fricobs import _files

    monkeypatch.setattr(_files.os, "statvfs", lambda path: _Full())
    res = CliRunner().invoke(app, ["plot", str(result_file), "--kind", "phase", "-o", str(figure)])
    assert res.exit_code == 1, res.output
    assert f"{figure}: cannot write: No space left on device" in res.stderr
    assert_untouched(tmp_path, {figure.name: PREVIOUS})
