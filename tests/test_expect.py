"""Sweep expectations (issue 23): the condition parser, the rules' validation before anything runs,
the check after the sweep (exit 4, --json, Markdown, JUnit), and the thesis-conclusion CI sweep."""

from __future__ import annotations

import csv
import json
import math
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st
from typer.testing import CliRunner

from fricobs import config
from fricobs.analysis import equilibria
from fricobs.cli import app
from fricobs.sweep import expect, runner

ROOT = Path(__file__).resolve().parents[1]
CI = ROOT / "configs" / "ci" / "thesis-conclusions.yaml"
cli = CliRunner()


def invoke(*args):
    result = cli.invoke(app, [str(a) for a in args])
    if result.exception is not None and not isinstance(result.exception, SystemExit):
        raise result.exception
    return result


# ------------------------------------------------------------------ the condition language


def holds(text: str, **env) -> bool:
    return expect.evaluate(expect.parse_condition(text), {k.replace("__", "."): v for k, v in env.items()})


def test_precedence_parentheses_not_and_chains():
    assert holds("a < 1 or a > 2 and b == 0", a=0.5, b=1)  # and binds tighter: a < 1 or (a > 2 and b == 0)
    assert not holds("(a < 1 or a > 2) and b == 0", a=0.5, b=1)
    assert holds("not a < 1", a=2) and not holds("not not a < 1", a=2)
    assert holds("0.9 <= compensation.r < 1", compensation__r=0.95)
    assert not holds("0.9 <= compensation.r < 1", compensation__r=1.0)
    assert holds("x0_1 == -0.5", x0_1=-0.5) and holds("x0_1 > -1e-3", x0_1=0.0)
    assert holds("friction.model == 'smooth'", friction__model="smooth")
    assert holds('friction.model != "smooth"', friction__model="nonsmooth")


def test_numbers_compare_within_a_relative_1e_9():
    r = 0.8 + 0.2 * (10 / 10)  # a linspace's 1.0 can be 1.0000000000000002
    assert holds("r == 1", r=1.0000000000000002) and holds("r <= 1", r=1.0000000000000002)
    assert not holds("r > 1", r=1.0000000000000002) and not holds("r < 1", r=0.9999999999999999)
    assert holds("r < 1", r=1 - 1e-6) and not holds("r == 1", r=1 - 1e-6)
    assert r == 1.0


@pytest.mark.parametrize("text", [
    "", "r <", "r < 1 and", "(r < 1", "r", "r === 1", "r < 1 r > 2", "r < 1;", "__import__('os').system('true')",
    "r.__class__ < 1 or", "lambda: 1", "r < [1]", "r in (1, 2)", "- r < 1",
])
def test_what_is_not_a_condition_is_refused(text):
    with pytest.raises(expect.RuleError):
        expect.parse_condition(text)


def test_text_against_numbers_is_refused():
    with pytest.raises(expect.RuleError, match="a number with text"):
        holds("r == 'a'", r=1.0)
    with pytest.raises(expect.RuleError, match="only with == and !="):
        holds("m < 'z'", m="a")


NAMES = ("a", "b", "c")
OPS = ("<", "<=", ">", ">=", "==", "!=")


@st.composite
def conditions(draw, depth=0):
    """Random conditions over a, b, c and small integers, as text both languages read alike."""
    kind = draw(st.sampled_from(["cmp", "cmp", "not", "and", "or", "paren"] if depth < 3 else ["cmp"]))
    if kind == "cmp":
        n = draw(st.integers(1, 3))
        operands = [draw(st.sampled_from(NAMES) | st.integers(-3, 3).map(str)) for _ in range(n + 1)]
        ops = [draw(st.sampled_from(OPS)) for _ in range(n)]
        return " ".join(x for pair in zip(operands, ops + [""], strict=True) for x in pair).strip()
    if kind == "not":
        return "not " + draw(conditions(depth + 1))
    if kind == "paren":
        return "(" + draw(conditions(depth + 1)) + ")"
    return f"{draw(conditions(depth + 1))} {kind} {draw(conditions(depth + 1))}"


@given(conditions(), st.integers(-3, 3), st.integers(-3, 3), st.integers(-3, 3))
def test_the_parser_agrees_with_python_on_integer_conditions(text, a, b, c):
    """Oracle: Python's own grammar has the same precedence (not > and > or) and chained comparisons; on
    integers the relative tolerance of == changes nothing, so both must give the same truth value."""
    env = {"a": a, "b": b, "c": c}
    python = eval(text, {"__builtins__": {}}, dict(env))  # the test's independent second method, not the product's
    assert expect.evaluate(expect.parse_condition(text), env) == bool(python), text


# ------------------------------------------------------------------ rules against a table


def table(rows: list[dict]) -> dict:
    columns = ["index", "compensation.r", "ic", "x0_1", "x0_2", "x0_3", "classification", "x1_final", "xh_final",
               "e_final", "x1_max_abs", "steady_state_error", "period", "steps", "rhs_evals"]
    return {c: [row.get(c, math.nan) for row in rows] for c in columns}


def test_check_classification_bounds_and_missing_values():
    data = table([
        {"index": 0, "compensation.r": 0.9, "ic": 0, "x0_1": 0.1, "x0_2": 0.0, "x0_3": 0.0,
         "classification": "rest_set", "x1_max_abs": 0.05, "steady_state_error": 0.05},
        {"index": 1, "compensation.r": 1.1, "ic": 0, "x0_1": 0.1, "x0_2": 0.0, "x0_3": 0.0,
         "classification": "periodic", "x1_max_abs": 0.3, "period": 6.5},
        {"index": 2, "compensation.r": 1.1, "ic": 1, "x0_1": -0.1, "x0_2": 0.0, "x0_3": 0.0,
         "classification": "unresolved", "x1_max_abs": 0.4},
    ])
    rules = [expect.parse_rule(0, {"where": "compensation.r < 1", "classification": ["rest_set", "rest_origin"],
                                   "max": {"steady_state_error": 0.1}}),
             expect.parse_rule(1, {"where": "compensation.r > 1", "classification": "periodic",
                                   "min": {"period": 6.0}, "max": {"x1_max_abs": 0.35}}),
             expect.parse_rule(2, {"max": {"steady_state_error": 0.1}, "name": "all rest"})]
    out = expect.check(rules, data, ["compensation.r"], 3)
    assert [(o.points, o.violated) for o in out] == [(1, 0), (2, 1), (3, 2)]
    index, values, why = out[1].violations[0]
    assert index == 2 and values == {"compensation.r": 1.1, "x0_1": -0.1, "x0_2": 0.0, "x0_3": 0.0}
    assert "classification unresolved, expected periodic" in why and "period has no value" in why
    assert "x1_max_abs = 0.4, expected <= 0.35" in why
    assert [v[0] for v in out[2].violations] == [1, 2]  # a bound on a value the point does not have fails
    summary = expect.summary(out)
    assert summary["checked"] == 3 and summary["violated"] == 2
    assert summary["rules"][1]["first_violations"][0]["index"] == 2
    json.dumps(summary, allow_nan=False)  # NaN-free: the values are plain


# ------------------------------------------------------------------ before anything runs

BASE = CI.read_text().split("sweep:")[0].replace("t_end: 150", "t_end: 5")


def spec_file(tmp_path: Path, rules: str) -> Path:
    path = tmp_path / "s.yaml"
    path.write_text(BASE + "sweep:\n  axes:\n    compensation.r: [0.9, 1.1]\n  expect:\n" + rules)
    return path


@pytest.mark.parametrize("rules, pieces", [
    ('    - {where: "compensation.r < 1 and", classification: rest_set}\n', ["s.yaml:22:", "sweep.expect[0]",
                                                                            "where: expected"]),
    ('    - {where: "observer.L > 1", classification: rest_set}\n', ["sweep.expect[0]", "'observer.L' is not a swept",
                                                                   "compensation.r, ic, x0_1"]),
    ('    - {where: "compensation.r < 1", max: {x1_maxabs: 1}}\n', ["sweep.expect[0]", "max.x1_maxabs",
                                                                    "unknown metric"]),
    ('    - {where: "compensation.r < 1", classification: [resting]}\n', ["unknown class 'resting'"]),
    ('    - {where: "compensation.r < 1", colour: red}\n', ["unknown key(s) colour"]),
    ('    - {where: "compensation.r < 1"}\n', ["says nothing to check"]),
    ('    - {where: "compensation.r > 2", classification: periodic}\n', ["holds at none of the 2 points"]),
    ('    - {where: "compensation.r == \'x\'", classification: periodic}\n', ["a number with text"]),
    ('    - {classification: periodic}\n    - {where: "eval(1)", classification: periodic}\n',
     ["s.yaml:23:", "sweep.expect[1]"]),
])
def test_bad_rules_exit_2_before_any_point_runs(tmp_path, monkeypatch, rules, pieces):
    def never(*args, **kwargs):
        raise AssertionError("the sweep ran")

    monkeypatch.setattr(runner, "run", never)
    res = invoke("sweep", spec_file(tmp_path, rules), "-o", tmp_path / "out.h5", "--workers", "1")
    assert res.exit_code == 2, res.output
    assert "Traceback" not in res.output
    for piece in pieces:
        assert piece in res.stderr, (piece, res.stderr)
    res = invoke("validate", spec_file(tmp_path, rules))  # validate reads the rules too
    assert res.exit_code == 2 and pieces[-1] in res.stderr


def test_expect_outside_the_points_keeps_the_journal_spec(tmp_path):
    """The rules are not part of the points: changing them does not change what --resume compares."""
    from fricobs.sweep import spec as spec_mod

    cfg = spec_file(tmp_path, '    - {where: "compensation.r < 1", classification: rest_set}\n')
    base, sections = config.load_with_sections(cfg, [], ("sweep",))
    with_rules = spec_mod.parse(sections["sweep"], base)
    base, sections = config.load_with_sections(cfg, ["sweep.expect=null"], ("sweep",))
    without = spec_mod.parse(sections["sweep"], base)
    assert len(with_rules.expect) == 1 and not without.expect
    assert with_rules.sha256(base) == without.sha256(base)


# ------------------------------------------------------------------ the thesis-conclusion CI sweep


@pytest.fixture(scope="module")
def ci_run(tmp_path_factory):
    folder = tmp_path_factory.mktemp("ci")
    res = invoke("sweep", CI, "-o", folder / "ci.h5", "--workers", "1", "--json", "--junit", folder / "ci.xml")
    return folder, res


def test_the_thesis_conclusion_sweep_passes_its_expectations(ci_run):
    folder, res = ci_run
    assert res.exit_code == 0, res.output
    data = json.loads(res.stdout)
    exp = data["expectations"]
    assert exp["checked"] == 3 and exp["violated"] == 0
    assert [r["points"] for r in exp["rules"]] == [8, 8, 4]  # r < 1: 2 r x 2 L x 2 states; r > 1 the same; r = 1
    md = (folder / "ci.md").read_text()
    assert "## Expectations" in md and "3 rules, 0 violated." in md
    suite = ET.parse(folder / "ci.xml").getroot().find("testsuite")
    assert suite.get("tests") == "4" and suite.get("failures") == "0"


def test_rest_points_lie_in_the_analytic_equilibrium_set(ci_run):
    """Oracle for the config's bound (steady_state_error <= 0.33): every simulated rest point of
    under-compensation lies in the band of (5.8)-(5.10) computed analytically for its own r and L,
    and the widest band (r = 0.9, L = 80) is 0.3202 < 0.33."""
    folder, _ = ci_run
    with open(folder / "ci.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    base, _ = config.load_with_sections(CI, [], ("sweep",))
    widest = 0.0
    rest = [r for r in rows if float(r["compensation.r"]) < 1]
    assert rest and all(r["classification"] == "rest_set" for r in rest)
    for row in rest:
        cfg = config.override(base, {"compensation.r": float(row["compensation.r"]),
                                     "observer.L": float(row["observer.L"])})
        band = equilibria.equilibrium_set(cfg)
        widest = max(widest, band.x1_max_abs)
        # the simulation stops at rest within its tolerance of the set: 1e-9 rad
        assert band.x1_min - 1e-9 <= float(row["x1_final"]) <= band.x1_max + 1e-9, row
    assert 0.31 < widest < 0.33


def test_over_compensation_in_a_rule_exits_4_naming_the_points(tmp_path):
    """Issue 23, done when: the first rule's range moved into over-compensation (r < 1.1) must fail exactly at
    the points with 1 <= r < 1.1, found here from the table independently of the checker."""
    text = CI.read_text().replace('where: "compensation.r < 1"', 'where: "compensation.r < 1.1"')
    cfg = tmp_path / "over.yaml"
    cfg.write_text(text)
    res = invoke("sweep", cfg, "-o", tmp_path / "over.h5", "--workers", "1", "--json", "--junit", tmp_path / "o.xml")
    assert res.exit_code == 4, res.output
    with open(tmp_path / "over.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    expected = [int(r["index"]) for r in rows if float(r["compensation.r"]) < 1.1
                and not (r["classification"] == "rest_set" and r["steady_state_error"]
                         and float(r["steady_state_error"]) <= 0.33)]
    assert expected == list(range(8, 16))  # r = 1 rests at the origin, r = 1.05 oscillates
    rule = json.loads(res.stdout)["expectations"]["rules"][0]
    assert rule["violated"] == 8 and [v["index"] for v in rule["first_violations"]] == expected[:5]
    for index in expected:
        assert f"point {index} (compensation.r=" in res.stderr
    assert "over.yaml:26: sweep.expect[0]" in res.stderr and "1 of 3 expectations violated" in res.stderr
    suite = ET.parse(tmp_path / "o.xml").getroot().find("testsuite")
    assert suite.get("tests") == "4" and suite.get("failures") == "1"
    cases = suite.findall("testcase")
    assert all(c.get("name") and c.get("classname") for c in cases)
    failure = cases[0].find("failure")
    assert failure is not None and "8 of 16 points" in failure.get("message")
    assert all(f"point {i} " in failure.text for i in expected)
    assert all(c.find("failure") is None for c in cases[1:])
    assert "### Violations" in (tmp_path / "over.md").read_text()


def test_failed_points_take_exit_3_and_fail_their_junit_case(tmp_path):
    cfg = spec_file(tmp_path, '    - {classification: [rest_set, periodic, rest_origin, unresolved]}\n')
    res = invoke("sweep", cfg, "-o", tmp_path / "f.h5", "--workers", "1", "--set", "simulation.max_steps=20",
                 "--junit", tmp_path / "f.xml")
    assert res.exit_code == 3, res.output
    suite = ET.parse(tmp_path / "f.xml").getroot().find("testsuite")
    assert suite.get("failures") == "2"  # the rule (class failed) and the finished-points case


def test_junit_holds_any_message_as_valid_xml(tmp_path):
    """A solver message with control characters (an ANSI colour, a NUL) must not make the report unreadable."""
    from fricobs.sweep import junit

    path = junit.write(tmp_path / "r.xml", "suite <&>", [
        junit.Case("ok", "fricobs.sweep.x"),
        junit.Case("bad\x00case", "fricobs.sweep.x", "2 points failed", "point 1: \x1b[31mstep budget\x07 & <more>")])
    root = ET.parse(path).getroot()
    suite = root.find("testsuite")
    assert (root.tag, suite.get("name"), suite.get("tests"), suite.get("failures")) == \
        ("testsuites", "suite <&>", "2", "1")
    failure = suite.findall("testcase")[1].find("failure")
    assert failure.get("message") == "2 points failed" and "step budget" in failure.text and "& <more>" in failure.text
