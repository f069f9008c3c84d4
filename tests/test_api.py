"""The flat Python API of ``fricobs/__init__.py`` (issue 18, item 3), as a notebook uses it."""

from __future__ import annotations

import re

import numpy as np
import pytest

import fricobs
from fricobs.errors import UserError


def test_the_docstring_example_runs_as_written(tmp_path, monkeypatch):
    """The module docstring's example, executed line by line (paths under a temporary folder)."""
    code = re.search(r"::\n\n((?:    .*\n|\n)+)", fricobs.__doc__).group(1)
    code = "\n".join(line[4:] for line in code.splitlines())
    monkeypatch.chdir(tmp_path)
    (tmp_path / "configs").mkdir()
    (tmp_path / "configs" / "default.yaml").write_text(fricobs.load_config().to_yaml())
    scope: dict = {}
    exec(compile(code, "fricobs.__doc__", "exec"), scope)  # noqa: S102
    run, data = scope["run"], scope["data"]
    assert run.config.observer.L == 35 and run.trajectory.t[-1] == 60.0
    # read back: the very bits of the run, with the states named
    np.testing.assert_array_equal(data["groups"]["trajectory"]["data"]["x"], run.trajectory.x)
    assert data["groups"]["trajectory"]["layout"].names == run.trajectory.states == ("x1", "x2", "xh")


def test_run_default_config_reaches_the_origin_as_figure_4_13():
    """L = 74 above L_c = 73 (3.13) with exact compensation: the packaged default settles at the origin."""
    run = fricobs.run(fricobs.load_config())
    assert run.steady.classification == "rest_origin"
    np.testing.assert_array_equal(run.trajectory.state("x1"), run.trajectory.x[:, 0])


def test_bad_override_is_one_user_error():
    with pytest.raises(UserError, match="observer.L"):
        fricobs.load_config(None, {"observer.L": -1})
    cfg = fricobs.load_config()
    assert fricobs.override(cfg, {"compensation.r": 0.9}).compensation.r == 0.9 and cfg.compensation.r == 1.0
