"""docs/ is the reference: every contract the code has is stated there.

The names are taken from the code, never from a list kept here: the config keys (and the values of
the keys that take one of a few words) by walking the pydantic models of :mod:`fricobs.config` and the
sweep section's key tuples; the ``--json`` keys by running every command with ``--json`` on small
configs and collecting the keys of the objects it prints, nested ones included; the group, dataset
and attribute names of the result files those runs wrote; the columns of the sweep table they wrote;
the states every block declares; the exit codes of :mod:`fricobs.errors` and the command line. Each
name must appear in docs/ as inline code (`` `name` ``, also inside a longer span such as
`` `{shape, tau}` `` or a table cell); a documented placeholder such as `` `<name>_final` `` or
`` `x1.<joint>` `` stands for every name of that form, and an arm's joint names as the keys of its per-joint
values (``equilibrium-set``'s ``{"shoulder": ..., "elbow": ...}``) are the placeholder `` `<joint>` ``.

Where a name is stated matters: a command's JSON keys must be in its own section of
docs/commands.md (its ``## `fricobs CMD ...` `` section) or, for nested keys, anywhere in docs/ (an arm's
``equilibrium-set``: in its section too);
result-file names in docs/hdf5.md; sweep-table columns in docs/sweeps.md; exit codes in the table of
docs/commands.md; states in docs/model.md. A config key ``a.b.c`` must appear on a page that also
names its section ``b`` (or as ``b.c`` or the full dotted key).

The runs are few and short (``simulation.t_end`` of 1 s or less, two-point sweeps); the ones that
need seconds each (continuation, design, a thesis chapter, the virtual identification, an arm) are
in the ``slow`` tests.
"""

from __future__ import annotations

import ast
import csv
import json
import re
import typing
from pathlib import Path

import h5py
import numpy as np
import pytest
from pydantic import BaseModel
from typer.testing import CliRunner

from fricobs import config, errors
from fricobs.cli import app
from fricobs.cli import options as cli_options
from fricobs.model import layout
from fricobs.sweep import expect, spec, table, worker

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
CONFIGS = ROOT / "configs"
FENCE = re.compile(r"^```.*?^```", flags=re.M | re.S)
SPAN = re.compile(r"`([^`]+)`")  # a code span may wrap onto the next line
TOKEN = re.compile(r"[\w.<>+-]+")  # a name in a code span: words, dotted keys, placeholders, Fs+, b-


# ----------------------------------------------------------------------------------------------- the docs
def tokens(text: str) -> set[str]:
    """The names in ``text``'s inline code spans (a trailing dot of a sentence stripped), and the parts
    of a dotted one (`compensation.adapt` names the section `adapt` too)."""
    out = set()
    for span in SPAN.findall(FENCE.sub("", text)):
        for tok in TOKEN.findall(span):
            tok = tok.rstrip(".") or tok
            out.add(tok)
            if "." in tok and "<" not in tok:
                out.update(part for part in tok.split(".") if part)
    return out


def placeholders(toks: set[str]) -> list[re.Pattern]:
    """`<name>_final`, `x1.<joint>`, `theta.Fs.<joint>`: every name of that form."""
    pats = []
    for tok in toks:
        if "<" in tok and ">" in tok:
            parts = re.split(r"<[\w ]+>", tok)
            if any(re.search(r"\w", part) for part in parts):  # `<state>.<joint>` alone would match any dotted name
                pats.append(re.compile(r"[\w.+-]+".join(re.escape(p) for p in parts)))
    return pats


class Docs:
    """The names of a set of pages, with their placeholders."""

    def __init__(self, texts: list[str]):
        self.tokens = set().union(*(tokens(t) for t in texts)) if texts else set()
        self.patterns = placeholders(self.tokens)

    def states(self, name: str) -> bool:
        return name in self.tokens or any(p.fullmatch(name) for p in self.patterns)

    def missing(self, names) -> list[str]:
        return sorted({str(n) for n in names if not self.states(str(n))})


PAGES = {p.name: p.read_text() for p in sorted(DOCS.glob("*.md"))}
ALL_DOCS = Docs(list(PAGES.values()))
PAGE_DOCS = {name: Docs([text]) for name, text in PAGES.items()}


def command_section(command: str) -> str:
    """The text of ``## `fricobs COMMAND ...` `` in docs/commands.md, up to the next ``## ``."""
    text = PAGES["commands.md"]
    m = re.search(rf"^## `fricobs {re.escape(command)}\b.*?(?=^## |\Z)", text, flags=re.M | re.S)
    assert m, f"docs/commands.md has no section ## `fricobs {command} ...`"
    return m.group(0)


# ----------------------------------------------------------------------------------------------- config keys
def _models(annotation) -> list[type[BaseModel]]:
    """The pydantic models inside a field's annotation (``X | None``, ``list[X]``, ...)."""
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return [annotation]
    return [m for arg in typing.get_args(annotation) for m in _models(arg)]


def _literals(annotation) -> list[str]:
    """The words a ``Literal[...]`` (possibly optional) allows."""
    if typing.get_origin(annotation) is typing.Literal:
        return [a for a in typing.get_args(annotation) if isinstance(a, str)]
    return [w for arg in typing.get_args(annotation) for w in _literals(arg)]


def config_keys(model: type[BaseModel] = config.Config, path: tuple[str, ...] = ()):
    """Every key of the config models, as its dotted path, with the words its value may be."""
    for name, field in model.model_fields.items():
        here = (*path, field.alias or name)
        yield here, _literals(field.annotation)
        for sub in _models(field.annotation):
            yield from config_keys(sub, here)


def _random_keys() -> tuple[str, ...]:
    """The keys of ``initial_conditions.random``, as the spec parser checks them."""
    source = Path(spec.__file__).read_text()
    found = re.search(r"for k in (\(\"n\"[^)]*\)) if k not in value\]", source)
    assert found, "the spec parser's list of random-initial-condition keys moved: update this test"
    return ast.literal_eval(found.group(1))


def sweep_keys():
    """The keys of a config's ``sweep:`` section and its nested mappings, as the spec parser knows them."""
    for key in spec.SECTION_KEYS:
        yield ("sweep", key), []
    for key in spec.RANGE_KEYS:
        yield ("sweep", "axes", key), []
    for key in spec.IC_KINDS:
        yield ("sweep", "initial_conditions", key), []
    for key in _random_keys():
        yield ("sweep", "initial_conditions", "random", key), []
    for key in expect.RULE_KEYS:
        yield ("sweep", "expect", key), []


def config_key_documented(path: tuple[str, ...]) -> bool:
    leaf = path[-1]
    if len(path) == 1:
        return ALL_DOCS.states(leaf)
    parent = path[-2]
    if ALL_DOCS.states(".".join(path)) or ALL_DOCS.states(f"{parent}.{leaf}"):
        return True
    return any(d.states(leaf) and d.states(parent) for d in PAGE_DOCS.values())


def test_every_config_key_is_documented():
    keys = list(config_keys()) + list(sweep_keys())
    assert len(keys) > 60, "the walk over the config models found too few keys"
    missing = sorted(".".join(p) for p, _ in keys if not config_key_documented(p))
    assert not missing, f"config keys not stated in docs/ (docs/config.md or the page of their block): {missing}"
    words = sorted({f"{'.'.join(p)}: {w}" for p, ws in keys for w in ws if not ALL_DOCS.states(w)})
    assert not words, f"values of config keys not stated in docs/: {words}"


# ----------------------------------------------------------------------------------------------- states
def test_every_state_is_in_the_layout_page():
    names = [s.name for block in layout.BLOCK_STATES.values() for s in block]
    assert {"x1", "x2", "xh"} <= set(names)
    missing = PAGE_DOCS["model.md"].missing(names)
    assert not missing, f"states not in docs/model.md's state layout: {missing}"
    arm = layout.arm(["shoulder", "elbow"], adapt=True).names
    missing = PAGE_DOCS["model.md"].missing(arm)
    assert not missing, f"an arm's state names not in docs/model.md's state layout: {missing}"


# ----------------------------------------------------------------------------------------------- exit codes
def _ints(node) -> set[int]:
    return {n.value for n in ast.walk(node) if isinstance(n, ast.Constant) and type(n.value) is int}


def exit_codes() -> set[int]:
    """0 and every exit code the package's source states: ``exit_code = N`` (the error classes, results, an
    interruption), what an ``exit_code`` property returns, ``Exit(N)``, ``code = N`` of the command line and
    the signals' codes (``SIGNAL_EXIT``)."""
    codes = {0} | {cls.exit_code for cls in vars(errors).values()
                   if isinstance(cls, type) and issubclass(cls, Exception) and hasattr(cls, "exit_code")}
    codes |= set(cli_options.SIGNAL_EXIT.values())
    for source in (ROOT / "src" / "fricobs").rglob("*.py"):
        cli, text = source.parent.name == "cli", source.read_text()
        if "exit_code" not in text and "Exit(" not in text and not cli:
            continue
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, ast.Assign) and isinstance(node.value, ast.Constant):
                names = {getattr(t, "id", getattr(t, "attr", None)) for t in node.targets}
                if "exit_code" in names or (cli and "code" in names):
                    codes |= _ints(node.value)
            elif isinstance(node, ast.FunctionDef) and node.name == "exit_code":
                codes |= {c for r in ast.walk(node) if isinstance(r, ast.Return) and r.value for c in _ints(r.value)}
            elif isinstance(node, ast.Call) and getattr(node.func, "attr", getattr(node.func, "id", None)) == "Exit":
                codes |= {a.value for a in node.args if isinstance(a, ast.Constant) and type(a.value) is int}
    return codes


def test_every_exit_code_is_in_the_table():
    documented = {int(c) for c in re.findall(r"^\|\s*(\d+)\s*\|", PAGES["commands.md"], flags=re.M)}
    codes = exit_codes()
    assert {0, 1, 2, 3, 4} <= codes
    missing = sorted(codes - documented)
    assert not missing, f"exit codes not in the table of docs/commands.md: {missing}"


# ----------------------------------------------------------------------------------------------- running the commands
runner = CliRunner()

# keys whose values are keyed by data, not by names of the contract: config keys (checked above), swept values
DATA_KEYED = {"config", "sweep", "first", "axes", "values", "fold_curve", "hopf_curve", "rows", "runs"}
BY_NAME = {"joints"}  # a mapping from joint names to objects of the contract
JOINT = "<joint>"  # the placeholder docs/commands.md states for a key that is a joint's name (`{<joint>: value}`)


def json_keys(obj, nested: bool = False, joints=frozenset()):
    """``(key, nested)`` of every mapping in ``obj``, recursively (lists too), not inside :data:`DATA_KEYED`;
    under :data:`BY_NAME` the objects' keys, not the names. A key that is one of ``joints`` (the run's joint
    names: an arm's per-joint values ``{<joint>: value}``) is given as the placeholder :data:`JOINT`."""
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield (JOINT if k in joints else k), nested
            if k in BY_NAME and isinstance(v, dict):
                yield from json_keys(list(v.values()), True, joints)
            elif k not in DATA_KEYED:
                yield from json_keys(v, True, joints)
    elif isinstance(obj, list):
        for v in obj:
            yield from json_keys(v, nested, joints)


class Runs:
    """The commands run, their JSON objects by command, the files they wrote."""

    def __init__(self, folder: Path):
        self.folder = folder
        self.json: dict[str, list[dict]] = {}
        self.joints: dict[str, set[str]] = {}  # per command, the joint names of its arms (keys of per-joint values)
        self.files: list[Path] = []
        self.tables: list[Path] = []

    def __call__(self, command: str, *args: str, expect: int = 0, joints: tuple[str, ...] = ()) -> dict:
        result = runner.invoke(app, [command, *args, "--json"])
        if result.exception is not None and not isinstance(result.exception, SystemExit):
            raise result.exception
        assert result.exit_code == expect, (command, args, result.stdout, result.stderr)
        obj = json.loads(result.stdout)
        self.json.setdefault(command, []).append(obj)
        self.joints.setdefault(command, set()).update(joints)
        return obj

    def out(self, name: str) -> str:
        path = self.folder / name
        if path.suffix == ".h5":
            self.files.append(path)
        return str(path)


def _steady_csv(folder: Path) -> tuple[str, str]:
    """Constant-velocity and break-away data from the Stribeck curve of Table 2.1 (average)."""
    fs, fc, vs, b = 0.5429, 0.3939, 0.0753, 0.0809
    v = np.concatenate([np.geomspace(0.005, 2.0, 15), -np.geomspace(0.005, 2.0, 15)])
    torque = np.sign(v) * (fc + (fs - fc) * np.exp(-np.abs(v) / vs)) + b * v
    steady, breakaway = folder / "steady.csv", folder / "breakaway.csv"
    with steady.open("w", newline="") as f:
        csv.writer(f).writerows([("velocity", "torque"), *zip(v, torque, strict=True)])
    with breakaway.open("w", newline="") as f:
        csv.writer(f).writerows([("direction", "torque"), (1, fs), (1, fs * 1.01), (-1, -fs), (-1, -fs * 0.99)])
    return str(steady), str(breakaway)


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    """Every command that runs in a fraction of a second, with the variants that add keys."""
    folder = tmp_path_factory.mktemp("reference")
    run = Runs(folder)
    default, smooth = str(CONFIGS / "default.yaml"), str(CONFIGS / "table-5.2.yaml")
    short = ("--set", "simulation.t_end=1")
    run("validate")
    run("validate", str(CONFIGS / "sweep-r.yaml"))
    run("validate", "--set", "friction.model=smooth", expect=2)
    run("critical-gain")
    run("critical-gain", smooth)
    run("simulate", default, *short, "-o", run.out("run.h5"), "--plot")
    # the digital controller with a drifting friction and an adaptive compensation: groups samples, friction_levels
    run("simulate", default, "--set", "simulation.t_end=0.5", "--set", "sampling.rate=1000",
        "--set", "friction.drift={shape: warmup, tau: 1, Fs: 1.2}", "--set", "compensation.adapt={}",
        "-o", run.out("sampled.h5"))
    run("simulate", "-o", str(folder / "run.txt"), expect=2)  # the error object
    run("plot", str(folder / "run.h5"))
    run("plot", str(folder / "run.h5"), "--list-kinds")
    run("equilibrium-set", "--set", "compensation.r=0.9")
    run("equilibrium-set", "--set", "compensation.r=0.9", "--map", "observer.L=10:200:2",
        "--map", "controller.n1=0.05:1:2", "-o", run.out("gain-map.h5"))
    run("stability", smooth)
    run("stability")
    run("lyapunov-regions", "--L", "35", "--points", "11", "-o", run.out("lyapunov.h5"))
    rules = folder / "rules.yaml"
    rules.write_text((CONFIGS / "default.yaml").read_text() + "sweep:\n  axes: {compensation.r: [0.9, 1.0]}\n"
                     "  expect:\n    - {name: under, where: \"compensation.r < 1\", classification: rest_set}\n")
    run("sweep", str(rules), *short, "--workers", "1", "-o", run.out("sweep.h5"), "--junit",
        str(folder / "junit.xml"), expect=4)
    run.tables.append(folder / "sweep.csv")
    run("sweep", "--axis", "compensation.r=0.9,1.0", "--dry-run")
    run("compare", str(folder / "sweep.csv"), str(folder / "sweep.csv"))
    steady, breakaway = _steady_csv(folder)
    run("identify", "--steady", steady, "--breakaway", breakaway, "-o", str(folder / "fitted.yaml"), "--plot")
    run.files.append(folder / "fitted.h5")
    return run


@pytest.fixture(scope="module")
def long(tmp_path_factory):
    """The commands that take seconds: continuation (collocation, shooting, fold curve), design with its
    verification, a thesis chapter and its report, the virtual identification, an arm."""
    folder = tmp_path_factory.mktemp("reference-long")
    run = Runs(folder)
    smooth = str(CONFIGS / "table-5.2.yaml")
    run("continue", smooth, "--max-points", "5", "-o", run.out("branch.h5"))
    run("continue", "--set", "compensation.r=1.01", "--max-points", "3", "-o", run.out("shooting.h5"))
    run("continue", smooth, "--fold-curve", "observer.L", "--fold-steps", "1", "-o", run.out("fold.h5"))
    run("design", "--drift", "0.1", "--axis", "observer.L=130,150", "--axis", "controller.n1=0.4",
        "--axis", "controller.n2=0.02", "--axis", "compensation.r=0.85", "--verify", "1", "-o", run.out("design.h5"))
    run.files.append(folder / "design-verify.h5")
    run("reproduce", "--chapter", "2", "--quick", "--out", str(folder / "thesis"))
    run("report", "--out", str(folder / "thesis"))
    run("identify", "--virtual", str(CONFIGS / "thesis" / "table2.1.yaml"), "-o", str(folder / "virtual"), "--quick")
    run("simulate", str(CONFIGS / "arm" / "two-link.yaml"), "--set", "simulation.t_end=0.2", "-o", run.out("arm.h5"))
    run("sweep", str(CONFIGS / "arm" / "two-link.yaml"), "--set", "simulation.t_end=0.2", "--axis",
        "compensation.r=0.9,1.0", "--workers", "1", "-o", run.out("arm-sweep.h5"))
    run.tables.append(folder / "arm-sweep.csv")
    return run


def check_json(run: Runs, own_section: bool = False):
    """Every key a command printed is in its section of docs/commands.md; a nested one there or anywhere in docs/
    (``own_section``: there too). An arm's joint names as keys stand for the placeholder :data:`JOINT`."""
    problems = []
    for command, objects in run.json.items():
        section = Docs([command_section(command)])
        joints = frozenset(run.joints.get(command, ()))
        keys = [kn for obj in objects for kn in json_keys(obj, joints=joints)]
        top = {k for k, nested in keys if not nested}
        inner = {k for k, nested in keys if nested} - top
        if "error" in top:  # the error object is stated once, for every command
            top.discard("error")
        missing = section.missing(top) + [k for k in ALL_DOCS.missing(inner) if not section.states(k)]
        if own_section:
            missing = section.missing(top | inner)
        if missing:
            where = "" if own_section else " (or, nested, docs/)"
            problems.append(f"`fricobs {command} --json` prints keys its section of docs/commands.md{where} does "
                            f"not state: {missing}")
    assert not problems, "\n".join(problems)


def h5_names(path: Path) -> set[str]:
    """Every group, dataset and attribute name of a result file."""
    names = set()
    with h5py.File(path, "r") as f:
        names |= set(f.attrs)

        def visit(name, obj):
            names.add(name.rsplit("/", 1)[-1])
            names.update(obj.attrs)

        f.visititems(visit)
    return {n for n in names if not n.startswith("DIMENSION_") and n not in ("CLASS", "NAME", "REFERENCE_LIST")}


def check_files(run: Runs):
    """Every name of every file in docs/hdf5.md (a sweep's table columns in docs/sweeps.md, its swept keys
    being config keys), and every file's ``kind``."""
    hdf5, sweeps = PAGE_DOCS["hdf5.md"], PAGE_DOCS["sweeps.md"]
    problems = []
    for path in run.files:
        names = h5_names(path)
        with h5py.File(path, "r") as f:
            names.add(f.attrs["kind"])
            if "sweep" in f:
                names -= set(json.loads(f["sweep"].attrs["axes"]))
                names = {n for n in names if not sweeps.states(n)}
        missing = hdf5.missing(names)
        if missing:
            problems.append(f"{path.name}: names not in docs/hdf5.md: {missing}")
    assert not problems, "\n".join(problems)


def check_tables(run: Runs):
    sweeps = PAGE_DOCS["sweeps.md"]
    columns = set(table.RESULT_COLUMNS) | set(worker.METRICS) | set(worker.COUNTERS) | {"index"}
    columns |= set(table.ic_columns(1))
    axes = set()
    for path in run.tables:
        with path.open() as f:
            header = next(csv.reader(f))
        with h5py.File(path.with_suffix(".h5"), "r") as f:
            axes |= set(json.loads(f["sweep"].attrs["axes"]))
        columns |= set(header) - axes
    missing = sweeps.missing(columns) + sweeps.missing(worker.CLASSES)
    assert not missing, f"sweep-table columns or classes not in docs/sweeps.md: {missing}"


def test_json_keys_are_documented(quick):
    check_json(quick)


def test_result_file_names_are_documented(quick):
    check_files(quick)


def test_sweep_columns_are_documented(quick):
    check_tables(quick)


@pytest.mark.slow
def test_json_keys_of_the_long_commands_are_documented(long):
    check_json(long)


@pytest.mark.slow
def test_result_file_names_of_the_long_commands_are_documented(long):
    check_files(long)


@pytest.mark.slow
def test_sweep_columns_of_an_arm_are_documented(long):
    check_tables(long)


@pytest.fixture(scope="module")
def arm_rest_set(tmp_path_factory):
    """``equilibrium-set`` of the two-link arm with r = 0.8 at the elbow (about 2 s; a rest set with every key:
    its map of two joints, a piece with rest states) and its file of kind ``rest_set``."""
    run = Runs(tmp_path_factory.mktemp("reference-rest-set"))
    cfg, under = str(CONFIGS / "arm" / "two-link.yaml"), "compensation.joints.elbow.r=0.8"
    obj = run("equilibrium-set", cfg, "--set", under, "-o", run.out("rest-set.h5"),
              joints=config.load(cfg, [under]).joint_names)
    assert obj["map"] is not None and obj["pieces"][0]["at_rest"] > 0
    return run


@pytest.mark.slow  # an arm
def test_json_keys_of_an_arms_rest_set_are_in_its_section(arm_rest_set):
    (obj,) = arm_rest_set.json["equilibrium-set"]
    keys = {k for k, _ in json_keys(obj, joints=frozenset(arm_rest_set.joints["equilibrium-set"]))}
    assert JOINT in keys and not keys & {"shoulder", "elbow"}  # the per-joint values, keyed by the joints' names
    assert {"extreme_states", "refinement_gain", "tested_error_min", "inside", "x1", "min"} <= keys  # nested ones
    check_json(arm_rest_set, own_section=True)


@pytest.mark.slow  # an arm
def test_result_file_names_of_an_arms_rest_set_are_documented(arm_rest_set):
    check_files(arm_rest_set)


# ----------------------------------------------------------------------------------------------- the checks themselves
def test_a_name_missing_from_the_docs_is_found():
    docs = Docs(["a `known` key, `{shape: warmup | sine, tau}`, `<name>_final` and `x1.<joint>`."])
    assert docs.missing(["known", "shape", "sine", "tau", "z_final", "x1.elbow"]) == []
    assert docs.missing(["unknown", "x2.elbow", "final"]) == ["final", "unknown", "x2.elbow"]
    assert list(json_keys({"a": {"b": [{"c": 1}]}, "config": {"d": 1}})) == [
        ("a", False), ("b", True), ("c", True), ("config", False)]
    per_joint = {"a": {"elbow": {"min": 1}}, "b": [{"elbow": 2}], "elbow_final": 3}
    assert list(json_keys(per_joint, joints=frozenset({"elbow"}))) == [
        ("a", False), (JOINT, True), ("min", True), ("b", False), (JOINT, True), ("elbow_final", False)]
    assert Docs(["per joint as `{<joint>: value}`"]).missing([JOINT, "elbow"]) == ["elbow"]


def test_the_config_walk_finds_nested_keys():
    paths = {".".join(p) for p, _ in config_keys()}
    assert {"plant.J", "friction.positive.Fs", "friction.drift.tau", "compensation.adapt.gain",
            "sampling.u_max", "plant.links.lc"} <= paths
    assert "sweep.initial_conditions.random.seed" in {".".join(p) for p, _ in sweep_keys()}
