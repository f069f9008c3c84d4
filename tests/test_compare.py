"""``fricobs compare A B`` (issue 23): points matched by swept values and initial state, classes and metrics
compared within --rtol / --atol, points of one only, exit 0 / 4, --json and --junit."""

from __future__ import annotations

import csv
import json
import math
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
from typer.testing import CliRunner

from fricobs.cli import app
from fricobs.sweep import compare as compare_mod

ROOT = Path(__file__).resolve().parents[1]
CI = ROOT / "configs" / "ci" / "thesis-conclusions.yaml"
BASELINE = CI.with_name("thesis-conclusions-baseline.csv")
cli = CliRunner()
# a smaller sweep of the same loop: 3 r values x 2 initial states (rest in the set, at the origin, a cycle)
SMALL = ["--axis", "compensation.r=0.9,1.0,1.05", "--axis", "observer.L=80"]


def invoke(*args):
    result = cli.invoke(app, [str(a) for a in args])
    if result.exception is not None and not isinstance(result.exception, SystemExit):
        raise result.exception
    return result


def sweep(folder: Path, name: str, *extra) -> Path:
    res = invoke("sweep", CI, "-o", folder / f"{name}.h5", "--workers", "1", "--json", *SMALL, *extra)
    assert res.exit_code == 0, res.output
    return folder / f"{name}.h5"


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    folder = tmp_path_factory.mktemp("compare")
    return folder, sweep(folder, "a"), sweep(folder, "rerun"), sweep(folder, "gain", "--set", "controller.n1=0.404")


def differs(x: str, y: str) -> bool:
    if x == "" or y == "":
        return (x == "") != (y == "")
    x, y = float(x), float(y)
    return abs(x - y) > 1e-9 + 1e-6 * max(abs(x), abs(y))


def compare(*args):
    res = invoke("compare", *args, "--json")
    return res.exit_code, (json.loads(res.stdout) if res.stdout.strip().startswith("{") else None), res


def test_a_sweep_agrees_with_itself_and_its_csv(runs):
    _, a, _, _ = runs
    for other in (a, a.with_suffix(".csv")):
        code, data, res = compare(a, other)
        assert code == 0, res.output
        assert data["agree"] and data["points"] == {"a": 6, "b": 6, "common": 6, "only_a": 0, "only_b": 0}
        assert all(c["differ"] == 0 and c["compared"] == 6 for c in data["columns"].values())


def test_a_rerun_agrees_and_a_changed_gain_differs(runs):
    folder, a, rerun, gain = runs
    code, data, res = compare(rerun.with_suffix(".csv"), a.with_suffix(".csv"))
    assert code == 0 and data["agree"], res.output
    code, data, res = compare(gain.with_suffix(".csv"), a, "--junit", folder / "gain.xml")
    assert code == 4 and not data["agree"], res.output
    assert data["verdict"].startswith("gain.csv and a.h5 differ")
    # oracle: the differences the tables themselves show (read with the csv module, not the comparer; same spec,
    # so the same order)
    table = {p: list(csv.DictReader(open(p.with_suffix(".csv"), newline=""))) for p in (a, gain)}
    for column in ("x1_final", "x1_max_abs", "steady_state_error", "period"):
        expected = sum(1 for ra, rg in zip(table[a], table[gain], strict=True)
                       if ra["classification"] == rg["classification"] and differs(ra[column], rg[column]))
        assert data["columns"][column]["differ"] == expected, column
    assert data["columns"]["x1_max_abs"]["differ"] >= 4  # the rest positions and the cycle move with n1
    suite = ET.parse(folder / "gain.xml").getroot().find("testsuite")
    differing = [c for c, v in data["columns"].items() if v["differ"]]
    assert suite.get("tests") == "8" and suite.get("failures") == str(len(differing))
    failed = {c.get("name"): c.find("failure") for c in suite.findall("testcase") if c.find("failure") is not None}
    assert set(failed) == set(differing)
    assert "point 0 (compensation.r=0.9" in failed["x1_max_abs"].text


def test_different_axis_values_compare_the_common_points(runs, tmp_path):
    _, a, _, _ = runs
    other = sweep(tmp_path, "other", "--axis", "compensation.r=0.95,1.0,1.05")
    code, data, res = compare(a, other)
    assert code == 4, res.output
    assert data["points"] == {"a": 6, "b": 6, "common": 4, "only_a": 2, "only_b": 2}
    assert data["columns"]["classification"]["differ"] == 0 and data["metric_differences"] == 0
    assert {p["values"]["compensation.r"] for p in data["only_a"]} == {0.9}
    assert {p["values"]["compensation.r"] for p in data["only_b"]} == {0.95}
    res = invoke("compare", a, other)
    assert "only in A: point 0 (compensation.r=0.9" in res.stdout and "only in B: point 0 (compensation.r=0.95" in \
        res.stdout
    code, data, _ = compare(a, other, "--allow-missing")
    assert code == 0 and data["agree"]


def test_a_class_change_is_one_difference_not_seven(tmp_path):
    a = tmp_path / "a.csv"
    b = tmp_path / "b.csv"
    head = "index,compensation.r,ic,x0_1,x0_2,x0_3,status,classification,x1_final,xh_final,e_final,x1_max_abs," \
           "steady_state_error,period,steps,rhs_evals,message\n"
    a.write_text(head + "0,1.0,0,0.5,0.0,0.0,done,rest_origin,0.0,0.0,0.0,1e-13,0.0,,10,100,\n"
                        "1,1.05,0,0.5,0.0,0.0,done,periodic,0.1,0.0,0.0,0.2,,6.9,10,100,\n")
    b.write_text(head + "0,1.05,0,0.5,0.0,0.0,done,unresolved,0.1,0.0,0.0,0.2,,,10,100,\n"
                        "1,1.0,0,0.5,0.0,0.0,done,rest_origin,0.0,0.0,0.0,2e-13,0.0,,99,999,\n")
    result = compare_mod.compare(compare_mod.load(a), compare_mod.load(b))
    assert result.pairs == 2 and result.columns[0].differ == 1  # matched by r, not by index
    assert sum(c.differ for c in result.columns[1:]) == 0  # steps differ: solver effort is not a result
    d = result.columns[0].differences[0]
    assert (d.index_a, d.index_b, d.a, d.b) == (1, 0, "periodic", "unresolved")


@pytest.mark.parametrize("a, b, same", [
    (1.0, 1.0 + 0.9e-6, True), (1.0, 1.0 + 1.1e-6, False),  # rtol 1e-6 of the larger
    (0.0, 0.9e-9, True), (0.0, 1.1e-9, False),  # atol 1e-9 near zero
    (math.nan, math.nan, True), (math.nan, 0.0, False), (-2.0, 2.0, False),
])
def test_the_tolerance_rule(a, b, same):
    assert compare_mod.close(a, b, compare_mod.RTOL, compare_mod.ATOL) is same
    assert compare_mod.close(b, a, compare_mod.RTOL, compare_mod.ATOL) is same  # symmetric


def test_a_fresh_thesis_conclusion_sweep_matches_the_committed_baseline(tmp_path):
    """What make ci-sweeps checks: the committed baseline CSV is this code's table of configs/ci."""
    res = invoke("sweep", CI, "-o", tmp_path / "ci.h5", "--workers", "1", "--json")
    assert res.exit_code == 0, res.output
    code, data, res = compare(tmp_path / "ci.csv", BASELINE, "--junit", tmp_path / "c.xml")
    assert code == 0, res.output
    assert data["points"]["common"] == 20
    suite = ET.parse(tmp_path / "c.xml").getroot().find("testsuite")
    assert suite.get("tests") == "8" and suite.get("failures") == "0"


def test_bad_inputs_are_one_message_and_exit_2(runs, tmp_path):
    _, a, _, _ = runs
    not_sweep = tmp_path / "x.csv"
    not_sweep.write_text("a,b\n1,2\n")
    sim = tmp_path / "sim.h5"
    assert invoke("simulate", "--set", "simulation.t_end=0.1", "-o", sim).exit_code == 0
    for args, piece in (((a, tmp_path / "missing.csv"), "no such file"), ((a, not_sweep), "not a sweep table"),
                        ((a, sim), "not a sweep result"), ((a, CI), "expected a sweep's .h5 or .csv"),
                        ((a, a, "--rtol", "-1"), "--rtol"), ((a, a, "--junit", tmp_path / "r.txt"), ".xml")):
        res = invoke("compare", *args)
        assert res.exit_code == 2, (args, res.output)
        assert piece in res.stderr and "Traceback" not in res.output, (piece, res.stderr)
