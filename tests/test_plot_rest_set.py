"""The figure of an arm's rest set (issue 29): ``fricobs plot OUT.h5`` on a file of ``fricobs equilibrium-set ARM
-o OUT.h5`` draws, per joint, the interval of its position error at rest from the file's extremes, and for two
joints the set's map in the plane of the position errors. Two files are written by the command: the two-link arm
with r = 0.8 at the elbow (a map) and the three-link vertical arm (no map), about 2 s each.
"""

from __future__ import annotations

import json
from pathlib import Path

import h5py
import numpy as np
import pytest
from typer.testing import CliRunner

from fricobs import plots
from fricobs.cli import app

CONFIGS = Path(__file__).resolve().parents[1] / "configs"
CASES = {"two-link": (str(CONFIGS / "arm" / "two-link.yaml"), ["compensation.joints.elbow.r=0.8"]),
         "three-link": (str(CONFIGS / "arm" / "three-link-vertical.yaml"), [])}
runner = CliRunner()


def invoke(*args: str):
    result = runner.invoke(app, [str(a) for a in args])
    if result.exception is not None and not isinstance(result.exception, SystemExit):
        raise result.exception
    assert result.exit_code == 0, (args, result.stdout, result.stderr)
    return result


@pytest.fixture(scope="module")
def rest_sets(tmp_path_factory):
    """``{case: (file, the command's --json)}``, written by the command."""
    folder = tmp_path_factory.mktemp("rest-set")
    out = {}
    for name, (cfg, sets) in CASES.items():
        path = folder / f"{name}.h5"
        args = [a for s in sets for a in ("--set", s)]
        out[name] = (path, json.loads(invoke("equilibrium-set", cfg, *args, "-o", path, "--json").stdout))
    return out


def file_extremes(path: Path) -> dict:
    """The file's per-joint extremes, read with h5py (not through fricobs)."""
    with h5py.File(path, "r") as f:
        g = f["extremes"]
        joints = [j.decode() if isinstance(j, bytes) else str(j) for j in g["joint"][()]]
        return {"joints": joints, "error_min": g["error_min"][()], "error_max": g["error_max"][()],
                "q_ref": g["q_ref"][()], "rest": f["rest_points/x1"][()], "map": "map" in f}


def test_rest_set_is_the_default_and_only_kind_of_its_file(rest_sets):
    assert plots.KINDS["rest_set"] == ("rest_set",)
    path, _ = rest_sets["two-link"]
    assert plots.kinds_for(path) == ["rest_set"]
    listed = json.loads(invoke("plot", path, "--list-kinds", "--json").stdout)
    assert listed["kinds"] == ["rest_set"] and listed["default"] == "rest_set"


@pytest.mark.parametrize("case", list(CASES))
def test_plot_writes_a_png_beside_the_file(rest_sets, case):
    path, _ = rest_sets[case]
    shown = json.loads(invoke("plot", path, "--json").stdout)
    figure = Path(shown["figure"])
    assert shown["kind"] == "rest_set" and figure == path.with_suffix(".png")
    data = figure.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 20_000


@pytest.mark.parametrize("case", list(CASES))
def test_the_intervals_drawn_are_the_files_extremes(rest_sets, case, tmp_path):
    path, payload = rest_sets[case]
    ext = file_extremes(path)
    joints = ext["joints"]
    assert joints == list(payload["error_min"])  # the file's joints are the command's, in order
    # the helper: exactly the file's numbers, which are the command's
    iv = plots.rest_set_intervals(plots.load(path))
    assert iv["joints"] == joints
    np.testing.assert_array_equal(iv["error_min"], ext["error_min"])
    np.testing.assert_array_equal(iv["error_max"], ext["error_max"])
    np.testing.assert_array_equal(iv["error_min"], [payload["error_min"][j] for j in joints])
    np.testing.assert_array_equal(iv["error_max"], [payload["error_max"][j] for j in joints])
    np.testing.assert_array_equal(iv["rest_errors"], ext["rest"] - ext["q_ref"])
    # the figure: one bar per joint from error_min to error_max, labelled with the joint's name
    fig = plots.plot(path, output=tmp_path / "rest.png").figure
    bars = [p for ax in fig.axes for p in ax.patches if p.get_gid() == "intervals"]
    assert len(bars) == len(joints)
    for k, bar in enumerate(bars):
        assert bar.get_x() == ext["error_min"][k]
        assert bar.get_x() + bar.get_width() == pytest.approx(ext["error_max"][k], rel=0, abs=1e-15)
    intervals = next(ax for ax in fig.axes if any(p.get_gid() == "intervals" for p in ax.patches))
    assert [t.get_text() for t in intervals.get_yticklabels()] == joints
    lo, hi = intervals.get_xlim()
    assert lo < min(ext["error_min"].min(), 0.0) and hi > max(ext["error_max"].max(), 0.0)
    # two joints: the map beside it, the extremes as lines at the same values; more joints: no map
    assert ext["map"] == (len(joints) == 2)
    assert len(fig.axes) == (2 if ext["map"] else 1)
    if ext["map"]:
        ax = next(a for a in fig.axes if a is not intervals)
        lines = {line.get_gid(): line for line in ax.get_lines() if line.get_gid()}
        for k, (j, data) in enumerate(zip(joints, ("get_xdata", "get_ydata"), strict=True)):
            for side in ("min", "max"):
                assert set(getattr(lines[f"extreme-{j}-{side}"], data)()) == {ext[f"error_{side}"][k]}
        assert "shoulder" in ax.get_xlabel() and "elbow" in ax.get_ylabel()


def test_the_title_gives_each_joints_own_values(rest_sets, tmp_path):
    path, _ = rest_sets["two-link"]
    title = plots.figure(path).figure._suptitle.get_text()
    assert "$r$ = 1 / 0.8" in title and "(shoulder / elbow)" in title
    assert "0.47754 (elbow)" in title  # the file's note
