"""The command line: bad input gives exit code 2 and one clear message, never a traceback.

Most tests use ``typer.testing.CliRunner`` on ``fricobs.cli.app`` (fast, in-process); a handful run
the real ``python -m fricobs`` in a subprocess.
"""

from __future__ import annotations

import json
import subprocess
import sys
from importlib.metadata import version

import pytest
import yaml
from typer.testing import CliRunner

import fricobs
from conftest import ASYM_YAML, FIG413_YAML
from fricobs import config
from fricobs.cli import app

DEFAULT = FIG413_YAML
ASYMMETRIC = ASYM_YAML
CONTRACT_KEYS = {"L_c", "L_c_positive", "L_c_negative", "eta_beta", "L", "margin", "observer_error_stable"}

runner = CliRunner()


def edit(text: str, old: str, new: str) -> str:
    assert text.count(old) == 1, old
    return text.replace(old, new)


def invoke(*args: str):
    """Run the app in-process; an exception other than a clean exit would be a traceback."""
    result = runner.invoke(app, list(args))
    if result.exception is not None and not isinstance(result.exception, SystemExit):
        raise result.exception
    return result


def run_module(*args: str, cwd=None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "fricobs", *args], capture_output=True, text=True, cwd=cwd,
                          timeout=60)


def assert_user_error(code: int, stdout: str, stderr: str, *pieces: str, json_out: bool = False):
    assert code == 2, (stdout, stderr)
    assert "Traceback" not in stdout + stderr
    assert stderr.startswith("error: "), stderr
    for piece in pieces:
        assert piece in stderr, f"{piece!r} not in {stderr!r}"
    if not json_out:
        assert stdout == ""


@pytest.fixture
def in_tmp(tmp_path, monkeypatch):
    """Work in an empty directory, so configs are named by short relative paths."""
    monkeypatch.chdir(tmp_path)
    return tmp_path


# (case id, file name, file text, pieces the message must contain: file:line, field path, expectation)
BAD_FILES = [
    ("malformed", "broken.yaml", "plant: {J: 0.026\nfriction: [\n", ["broken.yaml:2:", "malformed YAML"]),
    ("empty", "empty.yaml", "", ["empty.yaml: ", "the config is empty", "expected a YAML mapping"]),
    ("comments only", "notes.yaml", "# plant: {J: 1}\n# nothing else\n", ["notes.yaml: ", "the config is empty"]),
    ("list", "list.yaml", "- plant\n- friction\n", ["list.yaml:1:", "expected a YAML mapping", "got a list"]),
    ("scalar", "scalar.yaml", "3.5\n", ["scalar.yaml:1:", "expected a YAML mapping", "got a number"]),
    ("duplicate key", "dup.yaml", DEFAULT + "observer: {L: 80}\n", ["dup.yaml:8:", "duplicate key 'observer'"]),
    ("unknown top key", "top.yaml", DEFAULT + "solver: {}\n", ["top.yaml:8:", "solver", "unknown key"]),
    ("unknown plant key", "unk.yaml", edit(DEFAULT, "{J: 0.026}", "{J: 0.026, mass: 1}"),
     ["unk.yaml:1:", "plant.mass", "unknown key"]),
    ("unknown simulation key", "unk.yaml", edit(DEFAULT, "t_end: 20", "t_end: 20, tol: 1"),
     ["unk.yaml:7:", "simulation.tol", "unknown key"]),
    ("unknown side key", "unk.yaml", edit(ASYMMETRIC, "{Fs: 0.5123", "{Fv: 1, Fs: 0.5123"),
     ["unk.yaml:6:", "friction.negative.Fv", "unknown key"]),
    ("J zero", "j.yaml", edit(DEFAULT, "J: 0.026", "J: 0"), ["j.yaml:1:", "plant.J", "greater than 0"]),
    ("Fs below Fc", "fs.yaml", edit(DEFAULT, "Fs: 0.5429", "Fs: 0.2"), ["fs.yaml:3:", "friction.Fc", "Fs >= Fc"]),
    ("Fc zero", "fc.yaml", edit(DEFAULT, "Fc: 0.3939", "Fc: 0"), ["fc.yaml:3:", "friction.Fc", "greater than 0"]),
    ("vs negative", "vs.yaml", edit(DEFAULT, "vs: 0.0753", "vs: -1"), ["vs.yaml:3:", "friction.vs", "greater than 0"]),
    ("b negative", "b.yaml", edit(DEFAULT, "b: 0.0809", "b: -1"),
     ["b.yaml:3:", "friction.b", "greater than or equal to 0"]),
    ("beta below 1", "beta.yaml", edit(DEFAULT, "beta: 1", "beta: 0.5"),
     ["beta.yaml:3:", "friction.beta", "greater than or equal to 1"]),
    ("eta zero", "eta.yaml", edit(DEFAULT, "eta: 1.0e-9", "eta: 0"), ["eta.yaml:2:", "friction.eta", "greater than 0"]),
    ("eta missing", "eta.yaml", edit(DEFAULT, " eta: 1.0e-9,", ""), ["eta.yaml:2:", "friction.eta", "needs eta"]),
    ("eps missing", "eps.yaml", edit(DEFAULT, "model: nonsmooth, treatment: switch, eta: 1.0e-9,", "model: smooth,"),
     ["eps.yaml:2:", "friction.eps", "model: smooth needs eps"]),
    ("eps zero", "eps.yaml",
     edit(DEFAULT, "model: nonsmooth, treatment: switch, eta: 1.0e-9,", "model: smooth, eps: 0,"),
     ["eps.yaml:2:", "friction.eps", "greater than 0"]),
    ("eps for nonsmooth", "eps.yaml", edit(DEFAULT, "eta: 1.0e-9,", "eta: 1.0e-9, eps: 1000,"),
     ["eps.yaml:2:", "friction", "eps applies only to model: smooth"]),
    ("treatment missing", "tr.yaml", edit(DEFAULT, " treatment: switch,", ""),
     ["tr.yaml:2:", "friction.treatment", "needs treatment: switch"]),
    ("treatment unknown", "tr.yaml", edit(DEFAULT, "treatment: switch", "treatment: exact"),
     ["tr.yaml:2:", "friction.treatment", "'switch' or 'event'"]),
    ("n1 zero", "n.yaml", edit(DEFAULT, "n1: 0.4", "n1: 0"), ["n.yaml:4:", "controller.n1", "greater than 0"]),
    ("n2 negative", "n.yaml", edit(DEFAULT, "n2: 0.02", "n2: -0.02"), ["n.yaml:4:", "controller.n2", "greater than 0"]),
    ("L zero", "l.yaml", edit(DEFAULT, "L: 74", "L: 0"), ["l.yaml:5:", "observer.L", "greater than 0"]),
    ("r negative", "r.yaml", edit(DEFAULT, "r: 1.0", "r: -0.5"),
     ["r.yaml:6:", "compensation.r", "greater than or equal to 0"]),
    ("x0 two numbers", "x0.yaml", edit(DEFAULT, "[1.0, 0.0, 0.0]", "[1.0, 0.0]"),
     ["x0.yaml:7:", "simulation.x0", "expected three numbers", "got 2"]),
    ("x0 nan", "x0.yaml", edit(DEFAULT, "[1.0, 0.0, 0.0]", "[1.0, .nan, 0.0]"),
     ["x0.yaml:7:", "simulation.x0[1]", "finite number"]),
    ("x0 string", "x0.yaml", edit(DEFAULT, "[1.0, 0.0, 0.0]", "[1.0, zero, 0.0]"),
     ["x0.yaml:7:", "simulation.x0[1]", "valid number"]),
    ("t_end inf", "t.yaml", edit(DEFAULT, "t_end: 20", "t_end: .inf"),
     ["t.yaml:7:", "simulation.t_end", "finite number"]),
    ("t_end zero", "t.yaml", edit(DEFAULT, "t_end: 20", "t_end: 0"),
     ["t.yaml:7:", "simulation.t_end", "greater than 0"]),
    ("rtol one", "tol.yaml", edit(DEFAULT, "rtol: 1.0e-10", "rtol: 1"),
     ["tol.yaml:7:", "simulation.rtol", "less than 1"]),
    ("atol zero", "tol.yaml", edit(DEFAULT, "atol: 1.0e-12", "atol: 0"),
     ["tol.yaml:7:", "simulation.atol", "greater than 0"]),
    ("-inf", "inf.yaml", edit(DEFAULT, "J: 0.026", "J: -.inf"), ["inf.yaml:1:", "plant.J", "finite number"]),
    ("boolean", "bool.yaml", edit(DEFAULT, "L: 74", "L: yes"), ["bool.yaml:5:", "observer.L", "got a boolean"]),
    ("quoted number", "str.yaml", edit(DEFAULT, "L: 74", "L: '74'"), ["str.yaml:5:", "observer.L", "valid number"]),
    ("both symmetric and asymmetric", "both.yaml",
     edit(ASYMMETRIC, "  treatment: event\n", "  treatment: event\n  Fs: 0.5\n"),
     ["both.yaml:2:", "friction", "not both"]),
    ("only positive", "one.yaml", "\n".join(ln for ln in ASYMMETRIC.splitlines() if "negative" not in ln),
     ["one.yaml:2:", "friction", "needs both positive: and negative:"]),
    ("section missing", "sec.yaml", edit(DEFAULT, "controller: {n1: 0.4, n2: 0.02}\n", ""),
     ["sec.yaml: controller: required key is missing"]),
]


@pytest.mark.parametrize("command", ["validate", "critical-gain"])
@pytest.mark.parametrize(("name", "text", "pieces"), [c[1:] for c in BAD_FILES], ids=[c[0] for c in BAD_FILES])
def test_bad_config_file(in_tmp, command, name, text, pieces):
    (in_tmp / name).write_text(text)
    result = invoke(command, name)
    assert_user_error(result.exit_code, result.stdout, result.stderr, *pieces)
    assert result.stderr.count("error: ") == 1  # one problem, one message


def test_missing_file(in_tmp):
    result = invoke("validate", "nope.yaml")
    assert_user_error(result.exit_code, result.stdout, result.stderr, "nope.yaml: no such config file")


def test_directory(in_tmp):
    (in_tmp / "configs").mkdir()
    result = invoke("critical-gain", "configs")
    assert_user_error(result.exit_code, result.stdout, result.stderr, "configs: is a directory")


def test_undecodable_file(in_tmp):
    (in_tmp / "bin.yaml").write_bytes(b"\xff\xfe\x00plant")
    result = invoke("validate", "bin.yaml")
    assert_user_error(result.exit_code, result.stdout, result.stderr, "bin.yaml: cannot read config file")


def test_several_errors_one_line_each(in_tmp):
    (in_tmp / "two.yaml").write_text(edit(edit(DEFAULT, "J: 0.026", "J: -1"), "L: 74", "L: 0"))
    result = invoke("validate", "two.yaml")
    assert_user_error(result.exit_code, result.stdout, result.stderr, "two.yaml:1: plant.J", "two.yaml:5: observer.L")
    assert result.stderr.count("error: ") == 2


# -------------------------------------------------------------- --set


@pytest.mark.parametrize(
    ("sets", "pieces"),
    [
        (["observer.L=-1"], ["(from --set)", "observer.L", "greater than 0"]),
        (["observer.L=true"], ["(from --set)", "observer.L", "got a boolean"]),
        (["simulation.x0=[1,2]"], ["(from --set)", "simulation.x0", "expected three numbers"]),
        (["simulation.t_end=.nan"], ["(from --set)", "simulation.t_end", "finite number"]),
        (["friction.eps=1000"], ["(from --set)", "friction", "eps applies only to model: smooth"]),
        (["observer.gain=80"], ["(from --set)", "observer.gain", "unknown key"]),
        (["solver.rtol=1e-8"], ["(from --set)", "solver", "unknown key"]),
        (["observerL80"], ["--set 'observerL80'", "expected dotted.key=value"]),
        (["observer.L"], ["--set 'observer.L'", "expected dotted.key=value"]),
        (["observer.L=[1,"], ["--set observer.L", "not a valid YAML scalar"]),
        (["plant.J.value=1"], ["--set plant.J.value", "J is not a section"]),
    ],
    ids=["negative", "boolean", "x0 two", "nan", "eps nonsmooth", "unknown key", "unknown section", "no equals",
         "no value", "bad yaml", "under scalar"],
)
def test_bad_set(sets, pieces):
    args = [a for s in sets for a in ("--set", s)]
    result = invoke("validate", *args)
    assert_user_error(result.exit_code, result.stdout, result.stderr, *pieces)
    if "(from --set)" in pieces:
        assert "default.yaml (packaged default) (from --set)" in result.stderr


def test_set_applied_and_validated():
    result = invoke("validate", "--json", "--set", "observer.L=80", "--set", "friction.eta=1e-6",
                    "--set", "simulation.x0=[0.5,0,0]")
    assert result.exit_code == 0, result.stderr
    cfg = json.loads(result.stdout)["config"]
    assert cfg["observer"]["L"] == 80.0 and cfg["friction"]["eta"] == 1e-6
    assert cfg["simulation"]["x0"] == [0.5, 0.0, 0.0]
    result = invoke("critical-gain", "--json", "--set", "observer.L=50")
    data = json.loads(result.stdout)
    assert data["L"] == 50.0 and data["observer_error_stable"] is False
    assert data["margin"] == pytest.approx(50.0 - 72.99, abs=0.005)


# -------------------------------------------------------------- usage errors


@pytest.mark.parametrize(
    ("args", "expected"),
    [
        (["validate", "--nope"], "No such option: --nope"),
        (["critical-gain", "--jsn"], "No such option: --jsn"),
        (["frobnicate"], "No such command 'frobnicate'"),
        (["validate", "--set"], "Option '--set' requires an argument"),
        (["validate", "a.yaml", "b.yaml"], "unexpected extra argument"),
    ],
)
def test_usage_errors(args, expected):
    result = invoke(*args)
    assert result.exit_code == 2
    assert expected in result.stderr
    assert "Traceback" not in result.output


# -------------------------------------------------------------- validate


def test_validate_without_path_uses_packaged_default():
    result = invoke("validate")
    assert result.exit_code == 0, result.stderr
    assert "default.yaml (packaged default): valid" in result.stderr
    printed = config.loads(result.stdout)  # the resolved YAML is itself a valid config
    assert printed.resolved() == config.load(None).resolved() == config.loads(DEFAULT).resolved()


def test_validate_prints_resolved_config(in_tmp):
    (in_tmp / "asym.yaml").write_text(ASYMMETRIC)
    result = invoke("validate", "asym.yaml")
    assert result.exit_code == 0 and "asym.yaml: valid" in result.stderr
    data = yaml.safe_load(result.stdout)
    assert data["simulation"]["method"] == "auto"  # defaults filled in
    assert data["friction"]["negative"]["Fs"] == 0.5123


def test_validate_json_valid(in_tmp):
    (in_tmp / "asym.yaml").write_text(ASYMMETRIC)
    for args in (["validate", "--json"], ["validate", "asym.yaml", "--json"]):
        result = invoke(*args)
        assert result.exit_code == 0
        data = json.loads(result.stdout)  # the whole of stdout is one JSON object
        assert isinstance(data, dict)
        assert data["valid"] is True and data["errors"] == []
    assert data["config"]["observer"]["L"] == 95.0


@pytest.mark.parametrize(
    ("text", "errors"),
    [
        (edit(DEFAULT, "L: 74", "L: -1"), [("observer.L", "greater than 0")]),
        (edit(edit(DEFAULT, "J: 0.026", "J: 0"), "n1: 0.4", "n1: .inf"),
         [("plant.J", "greater than 0"), ("controller.n1", "finite number")]),
        (DEFAULT + "extra: 1\n", [("extra", "unknown key")]),
        ("plant: [\n", [("", "malformed YAML")]),
        ("", [("", "the config is empty")]),
    ],
    ids=["range", "two errors", "unknown key", "malformed", "empty"],
)
def test_validate_json_invalid(in_tmp, text, errors):
    (in_tmp / "bad.yaml").write_text(text)
    result = invoke("validate", "bad.yaml", "--json")
    assert_user_error(result.exit_code, result.stdout, result.stderr, "bad.yaml", json_out=True)
    data = json.loads(result.stdout)
    assert data["valid"] is False
    assert [set(e) for e in data["errors"]] == [{"loc", "msg"}] * len(errors)
    assert [e["loc"] for e in data["errors"]] == [loc for loc, _ in errors]
    for e, (_, expected) in zip(data["errors"], errors, strict=True):
        assert expected in e["msg"]


def test_validate_json_bad_set():
    result = invoke("validate", "--json", "--set", "observer.L=0")
    data = json.loads(result.stdout)
    assert result.exit_code == 2 and data["valid"] is False
    assert data["errors"][0]["loc"] == "observer.L" and "greater than 0" in data["errors"][0]["msg"]


# -------------------------------------------------------------- critical-gain


def test_critical_gain_default_json():
    result = invoke("critical-gain", "--json")
    assert result.exit_code == 0, result.stderr
    data = json.loads(result.stdout)
    assert CONTRACT_KEYS <= set(data)
    assert data["L_c"] == pytest.approx(72.99, abs=0.005)
    assert data["L_c_positive"] == data["L_c_negative"] == data["L_c"]
    assert data["eta_beta"] == 1.0
    assert data["L"] == 74.0
    assert data["margin"] == pytest.approx(data["L"] - data["L_c"], abs=1e-12)
    assert data["observer_error_stable"] is True


def test_critical_gain_asymmetric_json(in_tmp):
    (in_tmp / "asym.yaml").write_text(ASYMMETRIC)
    result = invoke("critical-gain", "asym.yaml", "--json")
    assert result.exit_code == 0, result.stderr
    data = json.loads(result.stdout)
    assert CONTRACT_KEYS <= set(data)
    assert data["L_c_positive"] == pytest.approx(94.44, abs=0.005)
    assert data["L_c_negative"] == pytest.approx(55.08, abs=0.005)
    assert data["L_c"] == data["L_c_positive"]
    assert data["L"] == 95.0
    assert data["margin"] == pytest.approx(95.0 - data["L_c"], abs=1e-12)
    assert data["observer_error_stable"] is True


def test_critical_gain_table():
    result = invoke("critical-gain")
    assert result.exit_code == 0, result.stderr
    assert "72.9943" in result.stdout and "L = 74" in result.stdout


def test_critical_gain_json_invalid_config_no_traceback(in_tmp):
    (in_tmp / "bad.yaml").write_text(edit(DEFAULT, "vs: 0.0753", "vs: 0"))
    result = invoke("critical-gain", "bad.yaml", "--json")
    assert_user_error(result.exit_code, result.stdout, result.stderr, "bad.yaml:3:", "friction.vs", json_out=True)
    if result.stdout:  # if anything is printed on stdout with --json, it is JSON
        json.loads(result.stdout)


# -------------------------------------------------------------- version


def test_version():
    result = invoke("--version")
    assert result.exit_code == 0
    assert result.stdout == f"fricobs {fricobs.__version__}\n"
    assert fricobs.__version__ == version("fricobs")


# ------------------------------------- messages are plain text, not markup
# report.print_errors passes each message to rich with markup=True, so brackets in a message are
# taken as style tags: "[x1, x2, xh]" vanishes and "[/b]" raises MarkupError (a traceback, exit 1).


def test_brackets_in_messages_survive(in_tmp):
    (in_tmp / "x0.yaml").write_text(edit(DEFAULT, "[1.0, 0.0, 0.0]", "[1.0, 0.0]"))
    result = invoke("validate", "x0.yaml")
    assert "expected three numbers [x1, x2, xh], got 2" in result.stderr


def test_markup_like_value_no_traceback(in_tmp):
    (in_tmp / "tag.yaml").write_text(edit(DEFAULT, "treatment: switch", 'treatment: "[/b]"'))
    result = invoke("validate", "tag.yaml")
    assert_user_error(result.exit_code, result.stdout, result.stderr, "friction.treatment", "'[/b]'")


# -------------------------------------------------------------- the real program

SUBPROCESS_CASES = [
    ("missing file", None, None, ["validate", "absent.yaml"], ["absent.yaml: no such config file"]),
    ("malformed", "m.yaml", "plant: {J: 0.026\n", ["validate", "m.yaml"], ["m.yaml:2:", "malformed YAML"]),
    ("empty", "e.yaml", "", ["critical-gain", "e.yaml"], ["e.yaml: the config is empty"]),
    ("list", "l.yaml", "[plant, friction]\n", ["validate", "l.yaml"], ["l.yaml:1:", "got a list"]),
    ("unknown key", "u.yaml", edit(DEFAULT, "L: 74", "L: 74, gain: 3"), ["validate", "u.yaml"],
     ["u.yaml:5:", "observer.gain", "unknown key"]),
    ("out of range", "o.yaml", edit(DEFAULT, "rtol: 1.0e-10", "rtol: 1.5"), ["critical-gain", "o.yaml"],
     ["o.yaml:7:", "simulation.rtol", "less than 1"]),
    ("bad --set", None, None, ["validate", "--set", "controller.n2=-1"],
     ["(from --set)", "controller.n2", "greater than 0"]),
]


@pytest.mark.parametrize(("name", "text", "args", "pieces"), [c[1:] for c in SUBPROCESS_CASES],
                         ids=[c[0] for c in SUBPROCESS_CASES])
def test_real_program_bad_input(tmp_path, name, text, args, pieces):
    if name is not None:
        (tmp_path / name).write_text(text)
    proc = run_module(*args, cwd=tmp_path)
    assert_user_error(proc.returncode, proc.stdout, proc.stderr, *pieces)


def test_real_program_nonexistent_option(tmp_path):
    proc = run_module("validate", "--frobnicate", cwd=tmp_path)
    assert proc.returncode == 2
    assert "No such option: --frobnicate" in proc.stderr and "Traceback" not in proc.stderr


def test_real_program_runs(tmp_path):
    proc = run_module("--version", cwd=tmp_path)
    assert proc.returncode == 0 and proc.stdout == f"fricobs {fricobs.__version__}\n"
    proc = run_module("validate", "--json", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    data = json.loads(proc.stdout)
    assert data["valid"] is True and data["errors"] == []
    assert data["config"] == config.load(None).resolved()


def test_leave_waits_for_a_running_thread_the_usual_way():
    """fricobs.cli.leave skips the interpreter's teardown (os._exit) only when no non-daemon thread is
    still running; otherwise it exits the usual way (SystemExit), which waits for the thread."""
    import threading

    from fricobs.cli import leave

    release = threading.Event()
    worker = threading.Thread(target=release.wait, daemon=False)
    worker.start()
    try:
        with pytest.raises(SystemExit) as exc:
            leave(3)
        assert exc.value.code == 3
    finally:
        release.set()
        worker.join()


def test_console_script_output_and_exit_code_survive_the_fast_exit(tmp_path):
    import subprocess
    import sys

    out = subprocess.run([sys.executable, "-m", "fricobs", "critical-gain", "--json"], capture_output=True, text=True,
                         cwd=tmp_path, timeout=300)
    # the packaged default's L_c is (3.13) with beta = 1: ((Fs - Fc) / vs - b) / J of Table 2.1's averages
    L_c = ((0.5429 - 0.3939) / 0.0753 - 0.0809) / 0.026
    assert out.returncode == 0 and json.loads(out.stdout)["L_c"] == pytest.approx(L_c, rel=1e-12)
    bad = subprocess.run([sys.executable, "-m", "fricobs", "validate", str(tmp_path / "missing.yaml")],
                         capture_output=True, text=True, cwd=tmp_path, timeout=300)
    assert bad.returncode == 2 and "no such config file" in bad.stderr
