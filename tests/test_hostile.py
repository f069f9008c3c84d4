"""Hostile configs (issue 21): alias bombs, self-referential aliases and deep nesting are refused before
anything is built from them, with one message and exit 2, in bounded memory."""

from __future__ import annotations

import json
import resource
import subprocess
import sys

import pytest

from conftest import FIG413_YAML
from fricobs import config
from fricobs.errors import UserError


def bomb(levels: int = 9, fan: int = 9) -> str:
    """Nested anchors, each level aliasing the one below ``fan`` times: ``fan ** levels`` values."""
    lines = ["a0: &a0 [" + ", ".join(["x"] * fan) + "]"]
    lines += [f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * fan) + "]" for i in range(1, levels + 1)]
    return "\n".join(lines) + "\n"


HOSTILE = {
    "alias bomb": (bomb(), "expands to more than 100,000 values"),
    "self-referential alias": ("a: &a [*a]\n", "refers to its own anchor"),
    "5000 brackets deep": ("a: " + "[" * 5000 + "]" * 5000 + "\n", "nested deeper than 32 levels"),
    "a mapping nested deeper than 32": ("".join("  " * i + f"k{i}:\n" for i in range(40)) + "  " * 40 + "v: 1\n",
                                        "nested deeper than 32 levels"),
}


def _limit_memory():
    # 400 MB of address space: an expanded bomb (GBs) would fail with MemoryError, i.e. a traceback and exit 1
    resource.setrlimit(resource.RLIMIT_AS, (400 * 2**20, 400 * 2**20))


@pytest.mark.parametrize("name", list(HOSTILE))
def test_hostile_config_is_refused_by_a_real_process_in_bounded_memory(tmp_path, name):
    text, message = HOSTILE[name]
    path = tmp_path / "hostile.yaml"
    path.write_text(text)
    out = subprocess.run([sys.executable, "-m", "fricobs", "validate", str(path), "--json"], capture_output=True,
                         text=True, timeout=60, preexec_fn=_limit_memory)
    assert out.returncode == 2, out.stderr
    assert "Traceback" not in out.stderr and message in out.stderr
    assert len(out.stderr.strip().splitlines()) == 1
    assert json.loads(out.stdout)["valid"] is False


def test_a_deep_set_value_is_one_message():
    with pytest.raises(UserError, match="nested deeper than 32 levels"):
        config.loads(FIG413_YAML, "a.yaml", ["simulation.x0=" + "[" * 100 + "]" * 100])


def test_anchors_in_moderation_still_load():
    """One friction side aliased as the other: an ordinary use of anchors."""
    text = FIG413_YAML.replace(
        "friction: {model: nonsmooth, treatment: switch, eta: 1.0e-9,\n           Fs: 0.5429, Fc: 0.3939, vs: 0.0753, "
        "b: 0.0809, beta: 1}",
        "friction:\n  model: nonsmooth\n  treatment: switch\n  eta: 1.0e-9\n"
        "  positive: &side {Fs: 0.5429, Fc: 0.3939, vs: 0.0753, b: 0.0809, beta: 1}\n  negative: *side")
    cfg = config.loads(text, "anchors.yaml")
    assert cfg.friction.positive == cfg.friction.negative


def test_the_limits_leave_room_for_real_configs():
    """Just inside the limit (four levels: about 66,000 values with the aliases expanded) the shape check
    lets a document through, one level more (about 600,000) it refuses it: the limit refuses what no config
    needs, not large sweeps written out by hand."""
    assert config._check_shape(bomb(levels=4)) is None
    assert config._check_shape(bomb(levels=5)) is not None


# ------------------------------------------------------------- validate reads every config the tool reads


def test_validate_accepts_every_thesis_config_and_says_what_it_is_for():
    from pathlib import Path

    from typer.testing import CliRunner

    from fricobs.cli import app

    cli = CliRunner()
    kinds = {}
    for path in sorted((Path(__file__).resolve().parent.parent / "configs" / "thesis").glob("*.yaml")):
        res = cli.invoke(app, ["validate", str(path), "--json"])
        assert res.exit_code == 0, (path.name, res.output)
        out = json.loads(res.stdout)
        kinds[path.name] = (out["kind"], out.get("points"))
    assert len(kinds) == 36
    assert kinds["fig6.8.yaml"][0] == "sweep" and kinds["fig6.8.yaml"][1] > 1
    assert kinds["fig4.13.yaml"] == ("simulation", None)


def test_validate_refuses_a_bad_sweep_point_naming_the_axis(tmp_path):
    from typer.testing import CliRunner

    from fricobs.cli import app

    path = tmp_path / "s.yaml"
    path.write_text(FIG413_YAML + "sweep:\n  axes:\n    observer.L: [35, -1]\n")
    res = CliRunner().invoke(app, ["validate", str(path), "--json"])
    assert res.exit_code == 2
    out = json.loads(res.stdout)
    assert out["valid"] is False and any("observer.L" in e["msg"] for e in out["errors"])


# ------------------------------------------------------------- a second signal while the first is reported


def test_once_a_signal_is_taken_further_ones_cannot_interrupt_its_message():
    """``timeout`` signals a command and its process group, so a second SIGTERM can arrive while the first
    one's message is printed (a traceback, exit 1 instead of 143): the command ignores further signals
    from the moment it takes the first."""
    import signal

    import typer

    from fricobs._files import Interrupted
    from fricobs.cli import options

    before = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}

    @options.command
    def stopped(json_out: bool = False):
        raise Interrupted(signal.SIGTERM)

    try:
        with pytest.raises(typer.Exit) as exit_:
            stopped()
        assert exit_.value.exit_code == 143
        assert signal.getsignal(signal.SIGTERM) == signal.SIG_IGN and signal.getsignal(signal.SIGINT) == signal.SIG_IGN
    finally:
        for signum, handler in before.items():
            signal.signal(signum, handler)


# ------------------------------------------------------------- a full disk or a file-size limit


def _file_size_limit(nbytes: int):
    def limit():
        import signal

        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)  # a write past the limit fails with EFBIG, as on a full disk
        resource.setrlimit(resource.RLIMIT_FSIZE, (nbytes, nbytes))
    return limit


def test_simulate_past_the_file_size_limit_is_one_message_and_leaves_the_old_file(tmp_path):
    """HDF5 does not survive a failed write (an h5py traceback, then a segmentation fault): the writer checks
    the room before each block, stops with exit 1 and one message, removes its temporary file, and the
    previous result stays as it was."""
    out = tmp_path / "big.h5"
    out.write_text("the previous result")
    run = subprocess.run([sys.executable, "-m", "fricobs", "simulate", "--set", "simulation.t_end=2000",
                          "--set", "compensation.r=1.05", "--set", "observer.L=73.5", "-o", str(out)],
                         capture_output=True, text=True, timeout=300, preexec_fn=_file_size_limit(8 * 2**20))
    assert run.returncode == 1, run.stderr
    assert "Traceback" not in run.stderr and len(run.stderr.strip().splitlines()) == 1
    assert f"{out}: cannot write: File too large" in run.stderr
    assert out.read_text() == "the previous result"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["big.h5"]


def test_a_sweep_whose_journal_cannot_grow_stops_with_one_message(tmp_path):
    cfg = tmp_path / "s.yaml"
    cfg.write_text(FIG413_YAML.replace("t_end: 20", "t_end: 2")
                   + "sweep:\n  axes:\n    compensation.r: {start: 0.9, stop: 1.05, num: 40}\n")
    run = subprocess.run([sys.executable, "-m", "fricobs", "sweep", str(cfg), "-o", str(tmp_path / "s.h5"),
                          "--workers", "1"], capture_output=True, text=True, timeout=300,
                         preexec_fn=_file_size_limit(40 * 1024))
    assert run.returncode == 1, run.stderr
    assert "Traceback" not in run.stderr and "s.journal.sqlite: cannot write" in run.stderr
    assert not (tmp_path / "s.h5").exists() and not list(tmp_path.glob(".*tmp*"))
