"""Config loading and validation: ``fricobs.config.loads`` / ``load``.

Every bad input must raise a :class:`UserError` whose message names the file, the YAML line
(where there is one), the dotted field path and what was expected.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from conftest import ASYM_YAML, FIG413_YAML
from fricobs import config
from fricobs.errors import UserError

REPO = Path(__file__).resolve().parents[1]
SRC = "bad.yaml"  # the source name used in messages throughout

# The two configs of the brief, verbatim.


# The symmetric config in block style: one key per line, so line numbers are unambiguous.
SYMMETRIC = FIG413_YAML
ASYMMETRIC = ASYM_YAML
BLOCK = """\
plant:
  J: 0.026
friction:
  model: nonsmooth
  treatment: switch
  eta: 1.0e-9
  Fs: 0.5429
  Fc: 0.3939
  vs: 0.0753
  b: 0.0809
  beta: 1
controller:
  n1: 0.4
  n2: 0.02
observer:
  L: 74
compensation:
  r: 1.0
simulation:
  t_end: 20
  x0: [1.0, 0.0, 0.0]
  rtol: 1.0e-10
  atol: 1.0e-12
"""

SECTION_LINE = {"plant": 1, "friction": 3, "controller": 12, "observer": 15, "compensation": 17, "simulation": 19}

SMOOTH_HEAD = "  model: smooth\n  eps: 1000\n"
NONSMOOTH_HEAD = "  model: nonsmooth\n  treatment: switch\n  eta: 1.0e-9\n"


# ------------------------------------------------------------------ helpers


def edit(text: str, old: str, new: str) -> str:
    """Replace ``old`` (which must occur exactly once) by ``new``."""
    assert text.count(old) == 1, f"{old!r} occurs {text.count(old)} times"
    return text.replace(old, new)


def line_of(text: str, needle: str) -> int:
    """1-based number of the only line that starts with ``needle``."""
    hits = [i + 1 for i, line in enumerate(text.splitlines()) if line.startswith(needle)]
    assert len(hits) == 1, f"{needle!r} starts lines {hits}"
    return hits[0]


def reject(text: str, overrides=(), source: str = SRC) -> UserError:
    with pytest.raises(UserError) as info:
        config.loads(text, source, overrides)
    return info.value


def expect_error(err: UserError, line: int | None, path: str, expected: str, source: str = SRC, single=True):
    """One message reads ``source:line: path: ...expected...``; the JSON details agree."""
    where = f"{source}:{line}" if line is not None else source
    prefix = f"{where}: {path}: "
    if single:
        assert len(err.lines) == 1, err.lines
    hits = [m for m in err.lines if m.startswith(prefix)]
    assert hits, f"no message starts with {prefix!r}: {err.lines}"
    assert any(expected in m for m in hits), f"{expected!r} not in {hits}"
    details = [d for d in err.details if d["loc"] == path]
    assert details, err.details
    if line is not None:
        assert any(d.get("line") == line for d in details), details


def expect_set_error(err: UserError, path: str, expected: str, source: str = SRC):
    """An error caused by --set says so instead of pointing at a line of the file."""
    expect_error(err, None, path, expected, source=f"{source} (from --set)", single=False)


# --------------------------------------------------------- valid configs


def test_symmetric_config_resolves():
    cfg = config.loads(SYMMETRIC, "fig413.yaml")
    assert cfg.plant.J == 0.026
    f = cfg.friction
    assert (f.model, f.treatment, f.eta, f.eps) == ("nonsmooth", "switch", 1e-9, None)
    assert (f.Fs, f.Fc, f.vs, f.b, f.beta) == (0.5429, 0.3939, 0.0753, 0.0809, 1.0)
    assert f.symmetric and f.positive is None and f.negative is None
    pos, neg = f.sides()
    assert pos.as_tuple() == neg.as_tuple() == (0.5429, 0.3939, 0.0753, 0.0809, 1.0)
    assert (cfg.controller.n1, cfg.controller.n2) == (0.4, 0.02)
    assert cfg.observer.L == 74.0 and cfg.observer.b is None
    assert cfg.observer_b() == 0.0809
    assert cfg.compensation.r == 1.0
    s = cfg.simulation
    assert (s.t_end, s.x0, s.rtol, s.atol) == (20.0, [1.0, 0.0, 0.0], 1e-10, 1e-12)
    assert (s.method, s.coordinates, s.output_dt) == ("auto", "error", None)
    assert cfg.source == "fig413.yaml" and cfg.name == "fig413"
    assert f.label == "nonsmooth/switch, eta=1e-09"
    for value in (cfg.plant.J, f.eta, cfg.observer.L, s.t_end, s.rtol):
        assert type(value) is float


def test_asymmetric_config_resolves():
    cfg = config.loads(ASYMMETRIC, "asym.yaml")
    f = cfg.friction
    assert (f.model, f.treatment, f.eta) == ("nonsmooth", "event", None)
    assert not f.symmetric
    assert (f.Fs, f.Fc, f.vs, f.b, f.beta) == (None, None, None, None, None)
    pos, neg = f.sides()
    assert pos.as_tuple() == (0.5735, 0.3990, 0.0688, 0.0828, 1.0)
    assert neg.as_tuple() == (0.5123, 0.3887, 0.0817, 0.0790, 1.0)
    assert cfg.observer_b() == pytest.approx(0.0809, abs=1e-15)
    assert cfg.observer.L == 95.0 and cfg.compensation.r == 0.8
    assert cfg.simulation.t_end == 30.0 and cfg.simulation.x0 == [0.3, 0.0, 0.0]
    assert f.label == "nonsmooth/event"


def test_block_style_equals_flow_style():
    assert config.loads(BLOCK).resolved() == config.loads(SYMMETRIC).resolved()


def test_optional_keys_and_defaults():
    minimal = "plant: {J: 1}\nfriction: {model: smooth, eps: 1.0e+6, Fs: 2, Fc: 1, vs: 0.1, b: 0}\n"
    minimal += "controller: {n1: 1, n2: 1}\nobserver: {L: 1, b: 0.5}\n"
    cfg = config.loads(minimal)
    assert cfg.friction.beta == 1.0 and cfg.friction.eps == 1e6
    assert cfg.friction.label == "smooth, eps=1e+06"
    assert cfg.observer_b() == 0.5  # observer.b overrides the plant's b
    assert cfg.compensation.r == 1.0
    s = cfg.simulation
    assert (s.t_end, s.x0, s.rtol, s.atol, s.method, s.coordinates) == (20.0, [0, 0, 0], 1e-10, 1e-12, "auto", "error")
    extra = "  method: radau5\n  coordinates: estimate\n  output_dt: 0.01\n"
    full = edit(BLOCK, "  atol: 1.0e-12\n", "  atol: 1.0e-12\n" + extra)
    s = config.loads(full).simulation
    assert (s.method, s.coordinates, s.output_dt) == ("radau5", "estimate", 0.01)
    assert config.loads(edit(BLOCK, "  r: 1.0", "  r: 0")).compensation.r == 0.0  # r = 0: no compensation
    assert config.loads(edit(BLOCK, "  b: 0.0809", "  b: 0")).friction.b == 0.0
    event = edit(BLOCK, "  treatment: switch\n  eta: 1.0e-9\n", "  treatment: event\n")
    assert config.loads(event).friction.eta is None


def test_yaml_12_floats():
    """``1e-9`` is a float (YAML 1.2), not the string PyYAML's 1.1 resolver would give."""
    for text, value in [("1e-9", 1e-9), ("1E+3", 1000.0), ("-2.5e-3", -2.5e-3), (".5", 0.5), ("3.", 3.0)]:
        got = config.parse_scalar(text)
        assert type(got) is float and got == value, text
    assert config.parse_scalar("5") == 5 and type(config.parse_scalar("5")) is int
    assert math.isnan(config.parse_scalar(".nan")) and config.parse_scalar("-.inf") == -math.inf
    assert config.parse_scalar("[1, 2.5, 3]") == [1, 2.5, 3]
    assert config.parse_scalar("abc") == "abc"
    assert config.parse_scalar("") is None
    cfg = config.loads(edit(BLOCK, "  eta: 1.0e-9", "  eta: 1e-9"))
    assert cfg.friction.eta == 1e-9


def test_to_yaml_round_trips():
    cfg = config.loads(ASYMMETRIC)
    again = config.loads(cfg.to_yaml())
    assert again.resolved() == cfg.resolved()


# ------------------------------------------------------ packaged default


def test_packaged_default_equals_repo_default():
    repo_text = (REPO / "configs" / "default.yaml").read_text()
    packaged_text = (REPO / "src" / "fricobs" / "configs" / "default.yaml").read_text()
    assert packaged_text == repo_text
    assert config.default_config_text() == repo_text
    default = config.load(None)
    assert default.resolved() == config.load(REPO / "configs" / "default.yaml").resolved()
    assert default.resolved() == config.loads(SYMMETRIC).resolved()  # figure 4.13
    assert default.source == config.DEFAULT_SOURCE and default.name == "default"


def test_default_with_overrides_names_the_default():
    assert config.load(None, ["observer.L=80"]).observer.L == 80.0
    err = pytest.raises(UserError, config.load, None, ["observer.L=0"]).value
    expect_set_error(err, "observer.L", "greater than 0", source=config.DEFAULT_SOURCE)


# ------------------------------------------------------ annotated example

EXAMPLE = REPO / "configs" / "example-annotated.yaml"


def test_annotated_example_validates():
    cfg = config.load(EXAMPLE)
    default = config.load(None)
    resolved, expected = cfg.resolved(), default.resolved()
    assert resolved["observer"].pop("b") == default.observer_b() == 0.0809
    assert resolved == expected  # the figure 4.13 case, with every optional key written out
    assert cfg.name == "example-annotated"


def test_annotated_example_mentions_every_key():
    text = EXAMPLE.read_text()
    comments = "\n".join(line for line in text.splitlines() if line.lstrip().startswith("#"))
    keys = set()
    for model in (config.Config, config.Plant, config.Friction, config.FrictionSide, config.Controller,
                  config.Observer, config.Compensation, config.Simulation):
        keys |= set(model.model_fields)
    missing = [k for k in sorted(keys) if not re.search(rf"(^|\W){re.escape(k)}:", text)]
    assert not missing
    for eq in ("(2.2)", "(2.3)", "(2.8)", "(2.12)", "(3.1)", "(3.13)", "(4.1)", "(4.50)", "(5.1)", "(5.7)"):
        assert eq in comments, eq
    for unit in ("kg m^2/rad", "Nm", "rad/s", "Nms/rad", "1/s", "s/rad"):
        assert unit in comments, unit


def _alternative(name: str) -> str:
    """The commented-out friction block ``# >>> name alternative ... # <<<``, uncommented."""
    text = EXAMPLE.read_text()
    block = text.split(f"# >>> {name} alternative", 1)[1].split("# <<<", 1)[0]
    lines = block.splitlines()
    start = lines.index("# friction:")
    return "\n".join(line[2:] for line in lines[start:]) + "\n"


def _with_friction(block: str) -> str:
    text = EXAMPLE.read_text()
    head, rest = text.split("\nfriction:\n", 1)
    return head + "\n" + block + "\ncontroller:\n" + rest.split("\ncontroller:\n", 1)[1]


def test_annotated_asymmetric_alternative_validates():
    cfg = config.loads(_with_friction(_alternative("asymmetric")), "alt.yaml", ["observer.L=95"])
    pos, neg = cfg.friction.sides()
    assert not cfg.friction.symmetric and cfg.friction.treatment == "event"
    assert pos.as_tuple() == (0.5735, 0.3990, 0.0688, 0.0828, 1.0)
    assert neg.as_tuple() == (0.5123, 0.3887, 0.0817, 0.0790, 1.0)
    assert cfg.observer_b() == pytest.approx(0.5 * (pos.b + neg.b))


def test_annotated_smooth_alternative_validates():
    cfg = config.loads(_with_friction(_alternative("smooth")), "alt.yaml")
    f = cfg.friction
    assert (f.model, f.eps, f.treatment, f.eta) == ("smooth", 1e6, None, None)
    assert f.sides()[0].as_tuple() == (0.5429, 0.3939, 0.0753, 0.0809, 1.0)


# ------------------------------------------------- out-of-range values

# (case id, old text, new text, key whose line is reported, dotted path, expectation)
RANGE_CASES = [
    ("J zero", "  J: 0.026", "  J: 0", "  J:", "plant.J", "greater than 0"),
    ("J negative", "  J: 0.026", "  J: -0.026", "  J:", "plant.J", "greater than 0"),
    ("Fs below Fc", "  Fs: 0.5429", "  Fs: 0.3", "  Fc:", "friction.Fc", "expected Fs >= Fc > 0"),
    ("Fc zero", "  Fc: 0.3939", "  Fc: 0", "  Fc:", "friction.Fc", "greater than 0"),
    ("Fc negative", "  Fc: 0.3939", "  Fc: -0.1", "  Fc:", "friction.Fc", "greater than 0"),
    ("Fs zero", "  Fs: 0.5429", "  Fs: 0", "  Fs:", "friction.Fs", "greater than 0"),
    ("vs zero", "  vs: 0.0753", "  vs: 0", "  vs:", "friction.vs", "greater than 0"),
    ("vs negative", "  vs: 0.0753", "  vs: -0.0753", "  vs:", "friction.vs", "greater than 0"),
    ("b negative", "  b: 0.0809", "  b: -1.0e-12", "  b:", "friction.b", "greater than or equal to 0"),
    ("beta below 1", "  beta: 1", "  beta: 0.999", "  beta:", "friction.beta", "greater than or equal to 1"),
    ("beta zero", "  beta: 1", "  beta: 0", "  beta:", "friction.beta", "greater than or equal to 1"),
    ("eta zero", "  eta: 1.0e-9", "  eta: 0", "  eta:", "friction.eta", "greater than 0"),
    ("eta negative", "  eta: 1.0e-9", "  eta: -1.0e-9", "  eta:", "friction.eta", "greater than 0"),
    ("eps zero", NONSMOOTH_HEAD, "  model: smooth\n  eps: 0\n", "  eps:", "friction.eps", "greater than 0"),
    ("eps negative", NONSMOOTH_HEAD, "  model: smooth\n  eps: -1000\n", "  eps:", "friction.eps", "greater than 0"),
    ("n1 zero", "  n1: 0.4", "  n1: 0", "  n1:", "controller.n1", "greater than 0"),
    ("n1 negative", "  n1: 0.4", "  n1: -0.4", "  n1:", "controller.n1", "greater than 0"),
    ("n2 zero", "  n2: 0.02", "  n2: 0", "  n2:", "controller.n2", "greater than 0"),
    ("n2 negative", "  n2: 0.02", "  n2: -0.02", "  n2:", "controller.n2", "greater than 0"),
    ("L zero", "  L: 74", "  L: 0", "  L:", "observer.L", "greater than 0"),
    ("L negative", "  L: 74", "  L: -74", "  L:", "observer.L", "greater than 0"),
    ("observer b negative", "  L: 74", "  L: 74\n  b: -0.1", "  b: -0.1", "observer.b", "greater than or equal to 0"),
    ("r negative", "  r: 1.0", "  r: -0.1", "  r:", "compensation.r", "greater than or equal to 0"),
    ("t_end zero", "  t_end: 20", "  t_end: 0", "  t_end:", "simulation.t_end", "greater than 0"),
    ("t_end negative", "  t_end: 20", "  t_end: -20", "  t_end:", "simulation.t_end", "greater than 0"),
    ("t_end inf", "  t_end: 20", "  t_end: .inf", "  t_end:", "simulation.t_end", "finite number"),
    ("t_end nan", "  t_end: 20", "  t_end: .nan", "  t_end:", "simulation.t_end", "finite number"),
    ("rtol zero", "  rtol: 1.0e-10", "  rtol: 0", "  rtol:", "simulation.rtol", "greater than 0"),
    ("rtol one", "  rtol: 1.0e-10", "  rtol: 1", "  rtol:", "simulation.rtol", "less than 1"),
    ("rtol big", "  rtol: 1.0e-10", "  rtol: 2.5", "  rtol:", "simulation.rtol", "less than 1"),
    ("rtol negative", "  rtol: 1.0e-10", "  rtol: -1.0e-10", "  rtol:", "simulation.rtol", "greater than 0"),
    ("atol zero", "  atol: 1.0e-12", "  atol: 0", "  atol:", "simulation.atol", "greater than 0"),
    ("atol one", "  atol: 1.0e-12", "  atol: 1.0", "  atol:", "simulation.atol", "less than 1"),
    ("output_dt zero", "  atol: 1.0e-12", "  atol: 1.0e-12\n  output_dt: 0", "  output_dt:", "simulation.output_dt",
     "greater than 0"),
    ("method unknown", "  atol: 1.0e-12", "  atol: 1.0e-12\n  method: rk4", "  method:", "simulation.method",
     "'auto', 'dopri5', 'radau5' or 'dop853'"),
    ("coordinates unknown", "  atol: 1.0e-12", "  atol: 1.0e-12\n  coordinates: polar", "  coordinates:",
     "simulation.coordinates", "'error' or 'estimate'"),
    ("model unknown", "  model: nonsmooth", "  model: coulomb", "  model:", "friction.model",
     "'smooth', 'nonsmooth' or 'lugre'"),
    ("max_steps zero", "  atol: 1.0e-12", "  atol: 1.0e-12\n  max_steps: 0", "  max_steps:", "simulation.max_steps",
     "greater than 0"),
    ("max_steps boolean", "  atol: 1.0e-12", "  atol: 1.0e-12\n  max_steps: true", "  max_steps:",
     "simulation.max_steps", "got a boolean"),
    ("max_steps fraction", "  atol: 1.0e-12", "  atol: 1.0e-12\n  max_steps: 2.5", "  max_steps:",
     "simulation.max_steps", "valid integer"),
    ("treatment unknown", "  treatment: switch", "  treatment: exact", "  treatment:", "friction.treatment",
     "'switch' or 'event'"),
]


@pytest.mark.parametrize(("old", "new", "key", "path", "expected"), [c[1:] for c in RANGE_CASES],
                         ids=[c[0] for c in RANGE_CASES])
def test_out_of_range_value(old, new, key, path, expected):
    text = edit(BLOCK, old, new)
    err = reject(text)
    expect_error(err, line_of(text, key), path, expected)


def test_line_numbers_exact():
    """Spot checks with hand-counted lines, independent of the helper ``line_of``."""
    expect_error(reject(edit(BLOCK, "  J: 0.026", "  J: 0")), 2, "plant.J", "greater than 0")
    expect_error(reject(edit(BLOCK, "  vs: 0.0753", "  vs: 0")), 9, "friction.vs", "greater than 0")
    expect_error(reject(edit(BLOCK, "  L: 74", "  L: -1")), 16, "observer.L", "greater than 0")
    expect_error(reject(edit(BLOCK, "  atol: 1.0e-12", "  atol: 7")), 23, "simulation.atol", "less than 1")
    # flow style: the key's own line, not the section's (Fs is on the continuation line 3)
    expect_error(reject(edit(SYMMETRIC, "Fs: 0.5429", "Fs: -1")), 3, "friction.Fs", "greater than 0")
    expect_error(reject(edit(SYMMETRIC, "eta: 1.0e-9", "eta: 0")), 2, "friction.eta", "greater than 0")
    # a list item on its own line
    multi = edit(BLOCK, "  x0: [1.0, 0.0, 0.0]", "  x0:\n    - 1.0\n    - 0.0\n    - .inf")
    expect_error(reject(multi), 24, "simulation.x0[2]", "finite number")
    # asymmetric sets: the nested key
    asym = reject(edit(ASYMMETRIC, "vs: 0.0817", "vs: 0"))
    expect_error(asym, 6, "friction.negative.vs", "greater than 0")
    asym = reject(edit(ASYMMETRIC, "Fs: 0.5735", "Fs: 0.1"))
    expect_error(asym, 5, "friction.positive.Fc", "expected Fs >= Fc > 0")


# --------------------------------------------------- missing / misplaced keys


def test_treatment_missing_for_nonsmooth():
    err = reject(edit(BLOCK, "  treatment: switch\n", ""))
    expect_error(err, SECTION_LINE["friction"], "friction.treatment", "needs treatment: switch (with eta)")


def test_eta_missing_for_switch():
    err = reject(edit(BLOCK, "  eta: 1.0e-9\n", ""))
    expect_error(err, SECTION_LINE["friction"], "friction.eta", "treatment: switch needs eta")


def test_eta_given_for_event():
    err = reject(edit(BLOCK, "  treatment: switch", "  treatment: event"))
    expect_error(err, SECTION_LINE["friction"], "friction", "eta applies only to treatment: switch")


def test_eps_missing_for_smooth():
    err = reject(edit(BLOCK, NONSMOOTH_HEAD, "  model: smooth\n"))
    expect_error(err, SECTION_LINE["friction"], "friction.eps", "model: smooth needs eps")


def test_eps_given_for_nonsmooth():
    err = reject(edit(BLOCK, "  eta: 1.0e-9\n", "  eta: 1.0e-9\n  eps: 1000\n"))
    expect_error(err, SECTION_LINE["friction"], "friction", "eps applies only to model: smooth")


def test_treatment_or_eta_given_for_smooth():
    err = reject(edit(BLOCK, "  model: nonsmooth", "  model: smooth\n  eps: 1000"))
    expect_error(err, SECTION_LINE["friction"], "friction", "treatment, eta apply only to model: nonsmooth")


def test_model_missing():
    err = reject(edit(BLOCK, "  model: nonsmooth\n", ""))
    expect_error(err, SECTION_LINE["friction"], "friction.model", "required key is missing")


@pytest.mark.parametrize("key", ["Fs", "Fc", "vs", "b"])
def test_symmetric_parameter_missing(key):
    err = reject("\n".join(line for line in BLOCK.splitlines() if not line.startswith(f"  {key}:")))
    expect_error(err, SECTION_LINE["friction"], "friction", f"missing friction parameter(s) {key}")


@pytest.mark.parametrize("section", ["plant", "friction", "controller", "observer"])
def test_required_section_missing(section):
    data = yaml.safe_load(SYMMETRIC)
    del data[section]
    err = reject(yaml.safe_dump(data))
    expect_error(err, None, section, "required key is missing")


def test_required_key_missing():
    err = reject(edit(SYMMETRIC, "plant: {J: 0.026}", "plant: {}"))
    expect_error(err, 1, "plant.J", "required key is missing")
    err = reject(edit(SYMMETRIC, "controller: {n1: 0.4, n2: 0.02}", "controller: {n1: 0.4}"))
    expect_error(err, 4, "controller.n2", "required key is missing")
    err = reject(edit(ASYMMETRIC, "vs: 0.0688, ", ""))
    expect_error(err, 5, "friction.positive.vs", "required key is missing")


def test_section_not_a_mapping():
    err = reject(edit(BLOCK, "plant:\n  J: 0.026\n", "plant: 0.026\n"))
    expect_error(err, 1, "plant", "valid dictionary")
    err = reject(edit(BLOCK, "observer:\n  L: 74\n", "observer:\n"))
    expect_error(err, 15, "observer", "valid dictionary")


def test_symmetric_and_asymmetric_together():
    text = edit(BLOCK, "  beta: 1\n", "  beta: 1\n  positive: {Fs: 0.5735, Fc: 0.3990, vs: 0.0688, b: 0.0828}\n")
    err = reject(text)
    expect_error(err, SECTION_LINE["friction"], "friction", "not both")
    assert "symmetric" in err.lines[0] and "positive" in err.lines[0]
    # one symmetric key is enough to make it ambiguous
    err = reject(edit(ASYMMETRIC, "  treatment: event\n", "  treatment: event\n  Fs: 0.5\n"))
    expect_error(err, 2, "friction", "not both (found Fs, positive, negative)")


@pytest.mark.parametrize("side", ["positive", "negative"])
def test_only_one_asymmetric_side(side):
    text = "\n".join(line for line in ASYMMETRIC.splitlines() if not line.startswith(f"  {side}:"))
    err = reject(text)
    expect_error(err, 2, "friction", "needs both positive: and negative:")


# ------------------------------------------------------------- unknown keys


@pytest.mark.parametrize("section", list(SECTION_LINE))
def test_unknown_key_in_section(section):
    header = f"{section}:\n"
    text = edit(BLOCK, header, f"{header}  bogus: 1\n")
    err = reject(text)
    expect_error(err, SECTION_LINE[section] + 1, f"{section}.bogus", "unknown key")


def test_unknown_key_at_top_level():
    err = reject(BLOCK + "solver: {rtol: 1.0e-8}\n")
    expect_error(err, 24, "solver", "unknown key")


@pytest.mark.parametrize("side", ["positive", "negative"])
def test_unknown_key_in_asymmetric_side(side):
    text = edit(ASYMMETRIC, f"  {side}: {{", f"  {side}: {{Fv: 1, ")
    err = reject(text)
    expect_error(err, 5 if side == "positive" else 6, f"friction.{side}.Fv", "unknown key")


def test_misspelt_key_is_unknown_not_ignored():
    err = reject(edit(BLOCK, "  t_end: 20", "  tend: 20"))
    expect_error(err, 20, "simulation.tend", "unknown key")


def test_several_errors_are_all_reported():
    text = edit(edit(BLOCK, "  J: 0.026", "  J: 0"), "  L: 74", "  L: -1")
    err = reject(text)
    assert len(err.lines) == 2
    expect_error(err, 2, "plant.J", "greater than 0", single=False)
    expect_error(err, 16, "observer.L", "greater than 0", single=False)


# ------------------------------------------------------------- x0


X0_CASES = [
    ("two numbers", "[1.0, 0.0]", "simulation.x0", "expected three numbers [x1, x2, xh], got 2"),
    ("four numbers", "[1.0, 0.0, 0.0, 0.0]", "simulation.x0", "expected three numbers [x1, x2, xh], got 4"),
    ("empty list", "[]", "simulation.x0", "expected three numbers [x1, x2, xh], got 0"),
    ("scalar", "1.0", "simulation.x0", "valid list"),
    ("string", "origin", "simulation.x0", "valid list"),
    ("mapping", "{x1: 1}", "simulation.x0", "valid list"),
    ("nan item", "[1.0, .nan, 0.0]", "simulation.x0[1]", "finite number"),
    ("inf item", "[.inf, 0.0, 0.0]", "simulation.x0[0]", "finite number"),
    ("-inf item", "[0.0, 0.0, -.inf]", "simulation.x0[2]", "finite number"),
    ("word item", "[1.0, fast, 0.0]", "simulation.x0[1]", "valid number"),
    ("quoted number item", "['1.0', 0.0, 0.0]", "simulation.x0[0]", "valid number"),
    ("null item", "[1.0, ~, 0.0]", "simulation.x0[1]", "valid number"),
    ("nested list", "[[1.0], 0.0, 0.0]", "simulation.x0[0]", "valid number"),
    ("boolean item", "[true, 0.0, 0.0]", "simulation.x0", "expected a number, got a boolean"),
]


@pytest.mark.parametrize(("value", "path", "expected"), [c[1:] for c in X0_CASES], ids=[c[0] for c in X0_CASES])
def test_bad_x0(value, path, expected):
    err = reject(edit(BLOCK, "  x0: [1.0, 0.0, 0.0]", f"  x0: {value}"))
    expect_error(err, 21, path, expected)


# ---------------------------------------------------- NaN, inf, booleans, strings

# every numeric key of BLOCK: (line prefix, dotted path)
NUMERIC = [
    ("  J:", "plant.J"), ("  eta:", "friction.eta"), ("  Fs:", "friction.Fs"), ("  Fc:", "friction.Fc"),
    ("  vs:", "friction.vs"), ("  b:", "friction.b"), ("  beta:", "friction.beta"), ("  n1:", "controller.n1"),
    ("  n2:", "controller.n2"), ("  L:", "observer.L"), ("  r:", "compensation.r"), ("  t_end:", "simulation.t_end"),
    ("  rtol:", "simulation.rtol"), ("  atol:", "simulation.atol"),
]


def _set_value(text: str, prefix: str, value: str) -> str:
    lines = text.splitlines()
    i = line_of(text, prefix) - 1
    lines[i] = f"{prefix} {value}"
    return "\n".join(lines) + "\n"


@pytest.mark.parametrize("value", [".nan", ".NaN", ".inf", "-.inf", "+.inf", ".Inf"])
@pytest.mark.parametrize(("prefix", "path"), NUMERIC, ids=[p for _, p in NUMERIC])
def test_nan_and_inf_rejected_everywhere(prefix, path, value):
    text = _set_value(BLOCK, prefix, value)
    expect_error(reject(text), line_of(text, prefix), path, "finite number")


def test_nan_and_inf_rejected_in_asymmetric_sides_and_optional_keys():
    expect_error(reject(edit(ASYMMETRIC, "b: 0.0828", "b: .inf")), 5, "friction.positive.b", "finite number")
    expect_error(reject(edit(ASYMMETRIC, "Fc: 0.3887", "Fc: .nan")), 6, "friction.negative.Fc", "finite number")
    expect_error(reject(edit(BLOCK, "  L: 74", "  L: 74\n  b: -.inf")), 17, "observer.b", "finite number")
    smooth = edit(BLOCK, NONSMOOTH_HEAD, "  model: smooth\n  eps: .inf\n")
    expect_error(reject(smooth), 5, "friction.eps", "finite number")


@pytest.mark.parametrize("value", ["true", "false", "True", "yes", "off"])
@pytest.mark.parametrize(("prefix", "path"), NUMERIC, ids=[p for _, p in NUMERIC])
def test_booleans_are_not_numbers(prefix, path, value):
    text = _set_value(BLOCK, prefix, value)
    expect_error(reject(text), line_of(text, prefix), path, "expected a number, got a boolean")


@pytest.mark.parametrize(("prefix", "path"), NUMERIC, ids=[p for _, p in NUMERIC])
def test_strings_are_not_numbers(prefix, path):
    for value in ["fast", "'0.5'", '"1"', "'1e-3'", "[1]", "{a: 1}"]:
        text = _set_value(BLOCK, prefix, value)
        expect_error(reject(text), line_of(text, prefix), path, "valid number")


NULL_EXPECTED = {
    "friction.eta": ("friction.eta", "treatment: switch needs eta"),
    "friction.Fs": ("friction", "missing friction parameter(s) Fs"),
    "friction.Fc": ("friction", "missing friction parameter(s) Fc"),
    "friction.vs": ("friction", "missing friction parameter(s) vs"),
    "friction.b": ("friction", "missing friction parameter(s) b"),
    "observer.L": ("observer.L", "the reduced observer needs L"),
}


@pytest.mark.parametrize(("prefix", "path"), NUMERIC, ids=[p for _, p in NUMERIC])
def test_null_values(prefix, path):
    """``key: ~`` is not a number; where the key is optional it means "not given"."""
    text = _set_value(BLOCK, prefix, "~")
    if path == "friction.beta":  # optional, default 1
        assert config.loads(text).friction.beta == 1.0
        return
    err = reject(text)
    if path in NULL_EXPECTED:
        where, expected = NULL_EXPECTED[path]
        line = line_of(text, prefix) if where == path else SECTION_LINE["friction"]
        expect_error(err, line, where, expected)
    else:
        expect_error(err, line_of(text, prefix), path, "valid number")


# --------------------------------------------------------------- YAML level


@pytest.mark.parametrize(
    ("text", "line", "expected"),
    [
        ("plant: {J: 0.026\nfriction: {model: smooth}\n", 2, "malformed YAML"),
        ("plant:\n  J: 0.026\n friction: 1\n", 3, "malformed YAML"),
        ("plant: [1, 2\n", 2, "malformed YAML"),
        ("plant:\n\tJ: 0.026\n", 2, "malformed YAML: found character '\\t'"),
        ("plant: {J: 0.026}\n'unterminated: 1\n", 3, "malformed YAML"),
        ("plant: &a {J: 1}\nfriction: *b\n", 2, "malformed YAML"),
    ],
    ids=["unclosed flow", "bad indent", "unclosed list", "tab", "unterminated quote", "unknown alias"],
)
def test_malformed_yaml(text, line, expected):
    err = reject(text)
    assert len(err.lines) == 1
    assert err.lines[0].startswith(f"{SRC}:{line}: "), err.lines
    assert expected in err.lines[0]


@pytest.mark.parametrize("text", ["", "\n\n", "   \n", "# only a comment\n", "# one\n\n# two\n", "---\n", "~\n"],
                         ids=["empty", "blank lines", "spaces", "comment", "comments", "empty document", "null"])
def test_empty_config(text):
    err = reject(text)
    assert err.lines == [f"{SRC}: the config is empty; expected a YAML mapping with plant, friction, ... sections"]


@pytest.mark.parametrize(
    ("text", "kind"),
    [("- plant\n- friction\n", "a list"), ("[1, 2, 3]\n", "a list"), ("42\n", "an integer"),
     ("0.5\n", "a number"), ("just words\n", "a string"), ("true\n", "a boolean")],
    ids=["list", "flow list", "int", "float", "string", "bool"],
)
def test_top_level_not_a_mapping(text, kind):
    err = reject(text)
    assert len(err.lines) == 1
    assert err.lines[0].startswith(f"{SRC}:1: expected a YAML mapping of sections")
    assert err.lines[0].endswith(f"got {kind}")


def test_duplicate_keys():
    err = reject(BLOCK + "plant: {J: 1}\n")
    assert err.lines == [f"{SRC}:24: malformed YAML: duplicate key 'plant' (first on line 1)"]
    err = reject(edit(BLOCK, "  n2: 0.02", "  n2: 0.02\n  n1: 0.5"))
    assert err.lines == [f"{SRC}:15: malformed YAML: duplicate key 'n1' (first on line 13)"]
    err = reject(edit(SYMMETRIC, "Fc: 0.3939,", "Fc: 0.3939, Fs: 0.6,"))
    assert err.lines == [f"{SRC}:3: malformed YAML: duplicate key 'Fs' (first on line 3)"]


def test_yaml_python_tags_are_refused():
    err = reject("plant: !!python/object/apply:os.system ['true']\n")
    assert err.lines[0].startswith(f"{SRC}:1: malformed YAML")


# ------------------------------------------------------------- files


def test_load_names_the_file(tmp_path):
    path = tmp_path / "myexp.yaml"
    path.write_text(edit(BLOCK, "  n1: 0.4", "  n1: -3"))
    err = pytest.raises(UserError, config.load, path).value
    expect_error(err, 13, "controller.n1", "greater than 0", source=str(path))
    path.write_text(BLOCK)
    cfg = config.load(path)
    assert cfg.source == str(path) and cfg.name == "myexp"
    assert config.load(str(path)).resolved() == cfg.resolved()


def test_missing_file(tmp_path):
    path = tmp_path / "nope.yaml"
    err = pytest.raises(UserError, config.load, path).value
    assert err.lines == [f"{path}: no such config file"]


def test_directory(tmp_path):
    err = pytest.raises(UserError, config.load, tmp_path).value
    assert err.lines == [f"{tmp_path}: is a directory, expected a YAML config file"]


def test_unreadable_bytes(tmp_path):
    path = tmp_path / "binary.yaml"
    path.write_bytes(b"plant: {J: \xff\xfe}\n")
    err = pytest.raises(UserError, config.load, path).value
    assert len(err.lines) == 1 and err.lines[0].startswith(f"{path}: cannot read config file")


def test_empty_file(tmp_path):
    path = tmp_path / "empty.yaml"
    path.write_text("# nothing here\n")
    err = pytest.raises(UserError, config.load, path).value
    assert err.lines[0].startswith(f"{path}: the config is empty")


# ------------------------------------------------------------- --set


def test_set_applies_and_wins_over_the_file():
    cfg = config.loads(BLOCK, SRC, ["observer.L=80", "friction.eta=1e-6", "simulation.x0=[1,2,3]"])
    assert cfg.observer.L == 80.0
    assert cfg.friction.eta == 1e-6 and type(cfg.friction.eta) is float
    assert cfg.simulation.x0 == [1.0, 2.0, 3.0]
    assert config.loads(BLOCK, SRC, ["observer.L=80", "observer.L=90"]).observer.L == 90.0  # last one wins
    assert config.loads(BLOCK, SRC, [" observer.L = 81 "]).observer.L == 81.0


def test_set_yaml_scalars():
    cfg = config.loads(BLOCK, SRC, ["friction.eta=1e-9", "simulation.rtol=1E-8", "simulation.method=radau5"])
    assert cfg.friction.eta == 1e-9 and cfg.simulation.rtol == 1e-8 and cfg.simulation.method == "radau5"
    cfg = config.loads(BLOCK, SRC, ["simulation.x0=[0.5, -1e-3, 2]"])
    assert cfg.simulation.x0 == [0.5, -1e-3, 2.0]


def test_set_optional_and_new_sections():
    cfg = config.loads(BLOCK, SRC, ["observer.b=0.05", "simulation.output_dt=0.01"])
    assert cfg.observer_b() == 0.05 and cfg.simulation.output_dt == 0.01
    # an empty value (or null) removes an optional key again
    assert config.loads(BLOCK, SRC, ["observer.b=0.05", "observer.b="]).observer.b is None
    assert config.loads(BLOCK, SRC, ["observer.b=0.05", "observer.b=null"]).observer_b() == 0.0809
    # a section the file leaves out is created
    no_comp = edit(BLOCK, "compensation:\n  r: 1.0\n", "")
    assert config.loads(no_comp, SRC, ["compensation.r=0.9"]).compensation.r == 0.9


def test_set_switches_friction_model():
    sets = ["friction.model=smooth", "friction.eps=1e6", "friction.treatment=", "friction.eta="]
    cfg = config.loads(BLOCK, SRC, sets)
    assert cfg.friction.model == "smooth" and cfg.friction.eps == 1e6 and cfg.friction.treatment is None
    sets = ["friction.positive.Fs=0.6", "friction.positive.Fc=0.4", "friction.positive.vs=0.07",
            "friction.positive.b=0.08", "friction.negative={Fs: 0.5, Fc: 0.3, vs: 0.08, b: 0.07}"]
    cfg = config.loads(ASYMMETRIC, SRC, sets)
    assert cfg.friction.positive.as_tuple() == (0.6, 0.4, 0.07, 0.08, 1.0)
    assert cfg.friction.negative.as_tuple() == (0.5, 0.3, 0.08, 0.07, 1.0)


@pytest.mark.parametrize(
    ("item", "path", "expected"),
    [
        ("observer.L=-1", "observer.L", "greater than 0"),
        ("observer.L=0", "observer.L", "greater than 0"),
        ("observer.L=.inf", "observer.L", "finite number"),
        ("observer.L=true", "observer.L", "expected a number, got a boolean"),
        ("observer.L=fast", "observer.L", "valid number"),
        ("plant.J=.nan", "plant.J", "finite number"),
        ("simulation.rtol=1", "simulation.rtol", "less than 1"),
        ("simulation.x0=[1,2]", "simulation.x0", "expected three numbers"),
        ("simulation.x0=[1,.nan,2]", "simulation.x0[1]", "finite number"),
        ("simulation.x0=1", "simulation.x0", "valid list"),
        ("friction.treatment=exact", "friction.treatment", "'switch' or 'event'"),
        ("friction.positive.Fs=1", "friction", "not both"),
        ("friction.eps=1000", "friction", "eps applies only to model: smooth"),
        ("friction.Fs=0.1", "friction.Fc", "expected Fs >= Fc > 0"),
        ("observer.L=", "observer.L", "the reduced observer needs L"),
        ("plant=3", "plant", "valid dictionary"),
    ],
)
def test_set_bad_value_names_set(item, path, expected):
    err = reject(BLOCK, [item])
    expect_set_error(err, path, expected)
    assert not any(m.startswith(f"{SRC}:") for m in err.lines), err.lines  # no misleading file line


def test_file_errors_keep_their_line_next_to_unrelated_set():
    err = reject(edit(BLOCK, "  J: 0.026", "  J: 0"), ["observer.L=80", "friction.eta=1e-6"])
    expect_error(err, 2, "plant.J", "greater than 0")
    err = reject(edit(BLOCK, "  Fs: 0.5429", "  Fs: 0.1"), ["observer.L=80"])
    expect_error(err, 8, "friction.Fc", "expected Fs >= Fc > 0")


@pytest.mark.parametrize(
    ("item", "path"),
    [("observer.Q=1", "observer.Q"), ("plant.j=1", "plant.j"), ("solver=1", "solver"), ("foo.bar=1", "foo"),
     ("plant.K.x=1", "plant.K"), ("friction.positive.Fv=1", "friction.positive")],
)
def test_set_unknown_key(item, path):
    err = reject(ASYMMETRIC if "positive" in item else BLOCK, [item])
    msgs = [m for m in err.lines if m.startswith(f"{SRC} (from --set): {path}")]
    assert msgs, err.lines
    assert any("unknown key" in m or "Fv" in m for m in msgs)


@pytest.mark.parametrize("item", ["observerL80", "observer.L", "=1", "observer..L=1", ".L=1", "observer.=1", ""])
def test_set_malformed(item):
    err = reject(BLOCK, [item])
    assert err.lines == [f"--set {item!r}: expected dotted.key=value, e.g. --set observer.L=80"]


@pytest.mark.parametrize("item", ["observer.L=[1,", "observer.L={a", "observer.L='x", "observer.L=a: b: c"])
def test_set_value_not_yaml(item):
    err = reject(BLOCK, [item])
    assert len(err.lines) == 1
    assert err.lines[0].startswith("--set observer.L: value ") and "is not a valid YAML scalar" in err.lines[0]


@pytest.mark.parametrize(("item", "scalar"), [("plant.J.x=1", "J"), ("observer.L.value=3", "L"),
                                              ("simulation.x0.first=1", "x0")])
def test_set_under_a_scalar(item, scalar):
    err = reject(BLOCK, [item])
    key = item.split("=")[0]
    assert err.lines == [f"{SRC} (--set {key}): {scalar} is not a section, cannot set {key}"]


# ------------------------------------------------------------ properties

POSITIVE = ["plant.J", "friction.Fs", "friction.Fc", "friction.vs", "friction.eta", "controller.n1",
            "controller.n2", "observer.L", "simulation.t_end", "simulation.output_dt", "simulation.rtol",
            "simulation.atol"]
NON_NEGATIVE = ["friction.b", "observer.b", "compensation.r"]

non_positive = st.one_of(
    st.floats(max_value=0.0, allow_nan=False, allow_infinity=False),
    st.integers(max_value=0),
)
negative = st.one_of(
    st.floats(max_value=0.0, exclude_max=True, allow_nan=False, allow_infinity=False),
    st.integers(max_value=-1),
)


def _with(text: str, path: str, value) -> str:
    data = yaml.safe_load(text)
    node = data
    *parents, last = path.split(".")
    for part in parents:
        node = node.setdefault(part, {})
    node[last] = value
    return yaml.safe_dump(data, sort_keys=False)


def _line_of_key(text: str, key: str) -> int:
    section, name = key.split(".")
    lines = text.splitlines()
    start = lines.index(f"{section}:")
    for i in range(start + 1, len(lines)):
        if lines[i].startswith(f"  {name}:"):
            return i + 1
    raise AssertionError(key)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(path=st.sampled_from(POSITIVE), value=non_positive)
def test_non_positive_values_rejected(path, value):
    text = _with(BLOCK, path, value)
    err = reject(text)
    expect_error(err, _line_of_key(text, path), path, "greater than 0")


@settings(max_examples=100, deadline=None)
@given(path=st.sampled_from(NON_NEGATIVE), value=negative)
def test_negative_values_rejected(path, value):
    text = _with(BLOCK, path, value)
    err = reject(text)
    expect_error(err, _line_of_key(text, path), path, "greater than or equal to 0")


@settings(max_examples=100, deadline=None)
@given(path=st.sampled_from(POSITIVE + NON_NEGATIVE), value=non_positive)
def test_bad_values_through_set(path, value):
    if path in NON_NEGATIVE and value == 0:
        value = -1
    err = reject(BLOCK, [f"{path}={value!r}"])
    expect_set_error(err, path, "greater than")


@settings(max_examples=100, deadline=None)
@given(value=st.floats(max_value=1.0, exclude_max=True, allow_nan=False, allow_infinity=False))
def test_beta_below_one_rejected(value):
    text = _with(BLOCK, "friction.beta", value)
    expect_error(reject(text), _line_of_key(text, "friction.beta"), "friction.beta", "greater than or equal to 1")


@settings(max_examples=100, deadline=None)
@given(value=st.floats(min_value=1.0, allow_nan=False, allow_infinity=False))
def test_tolerance_at_or_above_one_rejected(value):
    for key in ("simulation.rtol", "simulation.atol"):
        text = _with(BLOCK, key, value)
        expect_error(reject(text), _line_of_key(text, key), key, "less than 1")


@settings(max_examples=100, deadline=None)
@given(data=st.data())
def test_fs_below_fc_rejected(data):
    fc = data.draw(st.floats(min_value=1e-299, max_value=1e300))
    fs = data.draw(st.floats(min_value=1e-300, max_value=fc, exclude_max=True))
    text = _with(_with(BLOCK, "friction.Fc", fc), "friction.Fs", fs)
    expect_error(reject(text), _line_of_key(text, "friction.Fc"), "friction.Fc", "expected Fs >= Fc > 0")


positive = st.floats(min_value=0.0, exclude_min=True, max_value=1e300, allow_nan=False, allow_infinity=False)
non_negative = st.floats(min_value=0.0, max_value=1e300, allow_nan=False, allow_infinity=False)
unit_open = st.floats(min_value=0.0, max_value=1.0, exclude_min=True, exclude_max=True)
finite = st.floats(allow_nan=False, allow_infinity=False)


@st.composite
def friction_side(draw):
    a, b = draw(positive), draw(positive)
    return {"Fs": max(a, b), "Fc": min(a, b), "vs": draw(positive), "b": draw(non_negative),
            "beta": draw(st.floats(min_value=1.0, max_value=1e6))}


@st.composite
def valid_config(draw):
    friction = {"model": draw(st.sampled_from(["smooth", "nonsmooth"]))}
    if friction["model"] == "smooth":
        friction["eps"] = draw(positive)
    else:
        friction["treatment"] = draw(st.sampled_from(["switch", "event"]))
        if friction["treatment"] == "switch":
            friction["eta"] = draw(positive)
    if draw(st.booleans()):
        friction.update(draw(friction_side()))
    else:
        friction["positive"], friction["negative"] = draw(friction_side()), draw(friction_side())
    return {
        "plant": {"J": draw(positive)},
        "friction": friction,
        "controller": {"n1": draw(positive), "n2": draw(positive)},
        "observer": {"L": draw(positive)} | ({"b": draw(non_negative)} if draw(st.booleans()) else {}),
        "compensation": {"r": draw(non_negative)},
        "simulation": {"t_end": draw(positive), "x0": draw(st.lists(finite, min_size=3, max_size=3)),
                       "rtol": draw(unit_open), "atol": draw(unit_open),
                       "method": draw(st.sampled_from(["auto", "dopri5", "radau5", "dop853"])),
                       "coordinates": draw(st.sampled_from(["error", "estimate"])),
                       "output_dt": draw(positive)}
        | ({"max_steps": draw(st.integers(1, 10**12))} if draw(st.booleans()) else {}),
    }


@settings(max_examples=200, deadline=None)
@given(data=valid_config(), flow=st.booleans())
def test_random_valid_configs_accepted_exactly(data, flow):
    text = yaml.safe_dump(data, sort_keys=False, default_flow_style=flow or None)
    cfg = config.loads(text, "random.yaml")
    resolved = cfg.resolved()
    assert set(resolved) == set(data)
    for section, values in data.items():  # every value arrives unchanged (floats round-trip exactly)
        assert {k: resolved[section][k] for k in values} == values
    assert resolved["friction"].keys() == data["friction"].keys()  # no symmetric keys added to asymmetric
    pos, neg = cfg.friction.sides()
    assert pos.Fs >= pos.Fc > 0 and neg.Fs >= neg.Fc > 0
    b_obs = data["observer"].get("b", 0.5 * (pos.b + neg.b))
    assert cfg.observer_b() == b_obs


@settings(max_examples=100, deadline=None)
@given(L=positive, x0=st.lists(finite, min_size=3, max_size=3))
def test_random_valid_set_values_applied(L, x0):
    cfg = config.loads(BLOCK, SRC, [f"observer.L={L!r}", f"simulation.x0=[{', '.join(map(repr, x0))}]"])
    assert cfg.observer.L == L and cfg.simulation.x0 == x0


# ------------------------------------------- unknown keys and overrides without YAML

def test_misspelt_key_is_named_with_a_suggestion_beside_the_missing_one():
    text = FIG413_YAML.replace("Fs: 0.5429", "Fss: 0.5429")
    with pytest.raises(UserError) as info:
        config.loads(text, "cfg.yaml")
    lines = info.value.lines
    assert any("friction.Fss: unknown key (did you mean friction.Fs?)" in line for line in lines)
    assert any("missing friction parameter(s) Fs" in line for line in lines)
    assert lines[0].startswith("cfg.yaml:3: friction.Fss")


def test_unknown_key_without_a_close_name_lists_the_known_ones():
    with pytest.raises(UserError) as info:
        config.loads(FIG413_YAML.replace("n2: 0.02", "n2: 0.02, zz: 1"), "cfg.yaml")
    assert info.value.lines == ["cfg.yaml:4: controller.zz: unknown key (check the spelling); known keys here: "
                                "n1, n2, ni, q_ref, gravity, joints"]


def test_override_matches_set_and_validates():
    base = config.loads(FIG413_YAML, "cfg.yaml")
    via_yaml = config.loads(FIG413_YAML, "cfg.yaml", ["observer.L=35", "compensation.r=1.05"])
    direct = config.override(base, {"observer.L": 35.0, "compensation.r": np.float64(1.05)})
    assert direct.resolved() == via_yaml.resolved()
    assert direct.source == base.source
    assert base.observer.L == 74  # the original is untouched
    with pytest.raises(UserError) as info:
        config.override(base, {"observer.L": -1.0})
    assert info.value.lines[0].startswith("cfg.yaml (from --set): observer.L: Input should be greater than 0")
    with pytest.raises(UserError):
        config.override(base, {"observer.LL": 3.0})
