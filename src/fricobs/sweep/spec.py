"""Sweep specs: parse, validate and expand into points (docs/sweeps.md, 'The spec').

A sweep is a base config plus a ``sweep:`` section (or ``--axis`` options)::

    sweep:
      axes:                                    # Cartesian product; zip: true pairs them
        compensation.r: {start: 0.85, stop: 1.05, num: 9}   # or a list, or {..., log: true}
        observer.L: [35, 73.5]                 # or "10:100:10", "range(10,100,10)", "linspace(10,100,10)"
      initial_conditions:                      # one of list / grid / random
        random: {n: 20, low: [-1, -0.5, -0.5], high: [1, 0.5, 0.5], seed: 1}
      tail: 10.0                               # s at the end for the steady-state metrics
      expect:                                  # what must hold where (fricobs.sweep.expect)
        - {where: "compensation.r < 1", classification: [rest_set]}

Points are numbered in nested-loop order: the first axis varies slowest, the
initial conditions fastest. Every point is a dict of dotted overrides for
:func:`fricobs.config.override`; :func:`validate` builds each one before
anything runs, so a bad value is reported with its axis, value and field; the
expectations are parsed and checked against the axes and points in :func:`parse`.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import re
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .. import config, engine
from ..errors import UserError
from ..model import loop
from ..model.layout import Layout
from . import expect as expect_mod

IC_KINDS = ("list", "grid", "random")
SECTION_KEYS = ("axes", "zip", "initial_conditions", "tail", "expect")
RANGE_KEYS = ("start", "stop", "num", "log")
X0_KEY = "simulation.x0"


@dataclass
class Axis:
    """One swept config key and its values (numbers or strings)."""

    key: str
    values: list
    where: str = ""  # how messages name it: "FILE:LINE: sweep.axes.KEY" or "--axis KEY"


@dataclass
class Spec:
    """An expanded sweep: axes, initial conditions and the steady-state tail."""

    axes: list[Axis]
    zip: bool = False
    initial_conditions: list[list[float]] | None = None  # None: the base config's x0
    tail: float | None = None
    described: dict = field(default_factory=dict)  # the section as written (provenance)
    expect: list = field(default_factory=list)  # expect.Rule, checked on the table (not part of the points)

    @property
    def keys(self) -> list[str]:
        return [a.key for a in self.axes]

    def combinations(self) -> list[tuple]:
        """The axis-value tuples in point order (without initial conditions)."""
        values = [a.values for a in self.axes]
        if not values:
            return [()]
        return list(zip(*values, strict=True)) if self.zip else list(itertools.product(*values))

    def ics(self, base) -> list[list[float]]:
        return self.initial_conditions if self.initial_conditions is not None else [list(base.simulation.x0)]

    def points(self, base) -> list[dict[str, Any]]:
        """Every point's overrides, in index order."""
        ics = self.ics(base)
        return [{**dict(zip(self.keys, combo, strict=True)), X0_KEY: list(x0)}
                for combo in self.combinations() for x0 in ics]

    def count(self, base) -> int:
        return len(self.combinations()) * len(self.ics(base))

    def canonical(self, base) -> dict:
        """The expanded spec as plain JSON data: what the journal compares on resume."""
        return {"axes": [[a.key, a.values] for a in self.axes], "zip": self.zip,
                "initial_conditions": self.ics(base), "tail": self.tail}

    def sha256(self, base) -> str:
        return hashlib.sha256(canonical_json(self.canonical(base)).encode()).hexdigest()


def canonical_json(data) -> str:
    return json.dumps(data, sort_keys=True, separators=(",", ":"), allow_nan=True)


# ------------------------------------------------------------------ values


def _number(value, what: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ValueError(f"{what}: expected a finite number, got {value!r}")
    return value


def _count(value, what: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise ValueError(f"{what}: expected an integer >= 1, got {value!r}")
    return value


def _tidy(values: list) -> list:
    """Numbers as Python floats (ints kept when all are ints), strings as they are."""
    if values and all(isinstance(v, int) and not isinstance(v, bool) for v in values):
        return [int(v) for v in values]
    if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values):
        return [float(v) for v in values]
    return list(values)


def linspace(start, stop, num, log: bool = False) -> list[float]:
    """``num`` values from ``start`` to ``stop`` inclusive (geometric with ``log``)."""
    start, stop, num = _number(start, "start"), _number(stop, "stop"), _count(num, "num")
    if log:
        if start <= 0 or stop <= 0:
            raise ValueError(f"log: true needs start > 0 and stop > 0, got start = {start}, stop = {stop}")
        return np.geomspace(start, stop, num).tolist()
    return np.linspace(start, stop, num).tolist()


def arange(start, stop, step=1) -> list:
    """Hydra's (and Python's) ``range``: ``start, start + step, ...`` below ``stop``."""
    start, stop, step = _number(start, "start"), _number(stop, "stop"), _number(step, "step")
    if step == 0:
        raise ValueError("step must not be 0")
    n = max(0, math.ceil((stop - start) / step - 1e-9))
    if n == 0:
        raise ValueError(f"range({start}, {stop}, {step}) is empty")
    if all(isinstance(v, int) for v in (start, stop, step)):
        return list(range(start, stop, step))
    return [float(start + k * step) for k in range(n)]


_CALL = re.compile(r"^\s*(range|linspace|geomspace|logspace)\s*\((.*)\)\s*$")


def parse_text(text: str) -> list:
    """Values of an axis written as text (``--axis`` or a string in the YAML).

    ``a,b,c`` (YAML scalars), ``start:stop:num`` (inclusive, ``:log`` appended for
    geometric spacing), ``range(a, b[, step])`` (``b`` excluded), ``linspace(a, b, n)``,
    ``geomspace(a, b, n)``, ``logspace(a, b, n)`` (numpy's: ``10**a`` to ``10**b``); a single value is an
    axis of one.
    """
    call = _CALL.match(text)
    try:
        if call:
            name, args = call.group(1), [config.parse_scalar(a) for a in call.group(2).split(",")]
            if name == "range":
                if not 1 <= len(args) <= 3:
                    raise ValueError("range takes 1 to 3 arguments: range(start, stop[, step])")
                return arange(*([0] + args if len(args) == 1 else args))
            if len(args) != 3:
                raise ValueError(f"{name} takes 3 arguments: {name}(start, stop, num)")
            if name == "logspace":  # numpy's meaning: the exponents of 10 (geomspace took them as values)
                if not all(isinstance(a, (int, float)) and not isinstance(a, bool) for a in args[:2]):
                    raise ValueError("logspace(a, b, n) takes the exponents a, b of 10 as numbers")
                args = [10.0 ** args[0], 10.0 ** args[1], args[2]]
            return linspace(*args, log=name != "linspace")
        if ":" in text and not text.strip().startswith(("[", "{")):
            parts = text.split(":")
            log = parts[-1].strip() == "log"
            parts = parts[:-1] if log else parts
            if len(parts) != 3:
                raise ValueError("expected start:stop:num (or start:stop:num:log)")
            return linspace(*(config.parse_scalar(p) for p in parts), log=log)
        values = [config.parse_scalar(p) for p in text.split(",")]
    except ValueError as exc:
        raise ValueError(f"{text!r}: {exc}") from None
    except Exception as exc:  # a YAML error in one item
        raise ValueError(f"{text!r} is not a list of values ({exc})") from None
    if any(v is None for v in values):
        raise ValueError(f"{text!r}: empty value in the list")
    return values


def axis_values(value) -> list:
    """Values of an axis from its YAML form: a list, ``{start, stop, num, log}``, a string or a scalar."""
    if isinstance(value, dict):
        unknown = [k for k in value if k not in RANGE_KEYS]
        if unknown:
            raise ValueError(f"unknown key(s) {', '.join(map(str, unknown))}; expected start, stop, num and "
                             "optional log")
        missing = [k for k in ("start", "stop", "num") if k not in value]
        if missing:
            raise ValueError(f"missing {', '.join(missing)}; expected {{start, stop, num}} (optional log: true)")
        log = value.get("log", False)
        if not isinstance(log, bool):
            raise ValueError(f"log: expected true or false, got {log!r}")
        return linspace(value["start"], value["stop"], value["num"], log=log)
    if isinstance(value, str):
        return parse_text(value)
    if isinstance(value, list):
        if not value:
            raise ValueError("an axis needs at least one value")
        bad = [v for v in value if isinstance(v, (list, dict)) or v is None]
        if bad:
            raise ValueError(f"expected a list of numbers or strings, got {bad[0]!r}")
        return value
    if value is None or isinstance(value, bool):
        raise ValueError(f"expected a list, {{start, stop, num}} or a range string, got {value!r}")
    return [value]


def parse_axis_option(text: str) -> Axis:
    """``--axis KEY=SPEC`` (see :func:`parse_text`)."""
    key, sep, spec = text.partition("=")
    key = key.strip()
    if not sep or not key or not spec.strip():
        raise UserError(f"--axis {text!r}: expected dotted.key=values, e.g. --axis compensation.r=0.9,1.0,1.05 or "
                        "--axis observer.L=10:100:10 (start:stop:num)")
    try:
        values = parse_text(spec)
    except ValueError as exc:
        raise UserError(f"--axis {key}: {exc}") from None
    return Axis(key, _tidy(values), f"--axis {key}")


# ------------------------------------------------------------------ initial conditions


def _states(layout: Layout) -> str:
    """``[x1, x2, xh]``: the states an initial state lists, for messages."""
    return "[" + ", ".join(layout.names) + "]"


def _state_vector(value, what: str, layout: Layout) -> list[float]:
    n = len(layout)
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return [float(value)] * n
    if not isinstance(value, list) or len(value) != n:
        raise ValueError(f"{what}: expected {config.numbers(n)} {_states(layout)} (or one for all), got {value!r}")
    return [float(_number(v, what)) for v in value]


def _ic_list(value, layout: Layout) -> list[list[float]]:
    n = len(layout)
    if not isinstance(value, list) or not value:
        raise ValueError(f"list: expected a list of initial states {_states(layout)}")
    out = []
    for i, item in enumerate(value):
        if not isinstance(item, list) or len(item) != n:
            raise ValueError(f"list[{i}]: expected {config.numbers(n)} {_states(layout)}, got {item!r}")
        out.append([float(_number(v, f"list[{i}]")) for v in item])
    return out


def _ic_grid(value, x0, layout: Layout) -> list[list[float]]:
    names = layout.names
    if not isinstance(value, dict):
        raise ValueError("grid: expected a mapping {" + ", ".join(f"{n}: ..." for n in names) + "}")
    unknown = [k for k in value if k not in names]
    if unknown:
        raise ValueError(f"grid: unknown key(s) {', '.join(map(str, unknown))}; expected {', '.join(names)}")
    comps = []
    for name in names:
        try:
            vals = axis_values(value[name]) if name in value else [float(layout.column(x0, name))]
            comps.append([float(_number(v, name)) for v in vals])
        except ValueError as exc:
            raise ValueError(f"grid.{name}: {exc}") from None
    return [list(p) for p in itertools.product(*comps)]


def _ic_random(value, layout: Layout) -> list[list[float]]:
    if not isinstance(value, dict):
        raise ValueError("random: expected {n, low, high, seed}")
    unknown = [k for k in value if k not in ("n", "low", "high", "seed")]
    missing = [k for k in ("n", "low", "high", "seed") if k not in value]
    if unknown or missing:
        raise ValueError("random: expected the keys n, low, high, seed"
                         + (f"; unknown: {', '.join(map(str, unknown))}" if unknown else "")
                         + (f"; missing: {', '.join(missing)}" if missing else ""))
    n = _count(value["n"], "random.n")
    low, high = _state_vector(value["low"], "random.low", layout), _state_vector(value["high"], "random.high", layout)
    if any(lo > hi for lo, hi in zip(low, high, strict=True)):
        raise ValueError(f"random: expected low <= high componentwise, got low = {low}, high = {high}")
    seed = value["seed"]
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ValueError(f"random.seed: expected an integer >= 0, got {seed!r}")
    return np.random.default_rng(seed).uniform(low, high, size=(n, len(layout))).tolist()


def initial_conditions(value, x0, layout: Layout = loop.LAYOUT) -> list[list[float]]:
    """Expand ``initial_conditions:`` (one of list / grid / random) into initial states of ``layout``
    (the base config's loop, :func:`fricobs.model.loop.layout`)."""
    if not isinstance(value, dict) or len(value) != 1 or next(iter(value)) not in IC_KINDS:
        names = ", ".join(layout.names)
        raise ValueError(f"expected exactly one of list: [[{names}], ...], grid: {{{names}}} or "
                         "random: {n, low, high, seed}")
    kind, body = next(iter(value.items()))
    if kind == "list":
        return _ic_list(body, layout)
    if kind == "grid":
        return _ic_grid(body, x0, layout)
    return _ic_random(body, layout)


# ------------------------------------------------------------------ the section


def _fail(section: config.Section, loc: tuple, msg: str) -> UserError:
    dotted = ".".join(str(p) for p in loc)
    return UserError(f"{section.where(loc)}: {dotted}: {msg}")


def parse(section: config.Section, base, extra_axes: list[Axis] = (), zip_: bool | None = None,
          tail: float | None = None) -> Spec:
    """The :class:`Spec` of a ``sweep:`` section plus command-line axes (which replace equal keys)."""
    data = section.data if section.data is not None else {}
    top = ("sweep",)
    if not isinstance(data, dict):
        raise _fail(section, top, f"expected a mapping with {', '.join(SECTION_KEYS)}, got {data!r}")
    errors = []
    for key in data:
        if key not in SECTION_KEYS:
            errors.append(_fail(section, top + (key,), f"unknown key; known keys here: {', '.join(SECTION_KEYS)}"))
    axes_data = data.get("axes") or {}
    axes = []
    if not isinstance(axes_data, dict):
        errors.append(_fail(section, top + ("axes",), "expected a mapping of dotted config keys to values"))
        axes_data = {}
    for key, value in axes_data.items():
        loc = top + ("axes", key)
        try:
            axes.append(Axis(str(key), _tidy(axis_values(value)), f"{section.where(loc)}: sweep.axes.{key}"))
        except ValueError as exc:
            errors.append(_fail(section, loc, str(exc)))
    ics = None
    if data.get("initial_conditions") is not None:
        try:
            ics = initial_conditions(data["initial_conditions"], base.simulation.x0, loop.layout(base))
        except ValueError as exc:
            errors.append(_fail(section, top + ("initial_conditions",), str(exc)))
    zipped = data.get("zip", False) if zip_ is None else zip_
    if not isinstance(zipped, bool):
        errors.append(_fail(section, top + ("zip",), f"expected true or false, got {zipped!r}"))
    if tail is None:
        tail = data.get("tail")
        if tail is not None and (isinstance(tail, bool) or not isinstance(tail, (int, float)) or not tail > 0
                                 or not math.isfinite(tail)):
            errors.append(_fail(section, top + ("tail",), f"expected a number of seconds > 0, got {tail!r}"))
    elif not tail > 0:
        errors.append(UserError(f"--tail: expected a number of seconds > 0, got {tail!r}"))
    rules = _rules(section, data.get("expect"), errors)
    if errors:
        raise UserError([line for e in errors for line in e.lines])
    for extra in extra_axes:
        axes = [a for a in axes if a.key != extra.key] + [extra]
    spec = Spec(axes, bool(zipped), ics, None if tail is None else float(tail),
                described={"sweep": data, "axis_options": [[a.key, a.values] for a in extra_axes]}, expect=rules)
    _check_shape(spec)
    _check_rules(spec, base)
    return spec


def _rules(section: config.Section, value, errors: list) -> list:
    """The ``expect:`` rules as written (syntax, keys, classes, metrics); :func:`_check_rules` fits them to the
    sweep."""
    if value is None:
        return []
    loc = ("sweep", "expect")
    if not isinstance(value, list) or not value:
        errors.append(_fail(section, loc, "expected a list of rules, each {where: CONDITION, classification: "
                                          "[...], max: {...}, min: {...}}"))
        return []
    rules = []
    for k, item in enumerate(value):
        where = section.where(loc + (k,))
        try:
            rules.append(expect_mod.parse_rule(k, item, where))
        except expect_mod.RuleError as exc:
            errors.append(UserError(f"{where}: sweep.expect[{k}]: {exc}"))
    return rules


def _check_rules(spec: Spec, base) -> None:
    """Every rule names only swept keys and initial-state columns, compares like with like and is about at
    least one point (a rule that checks nothing cannot fail): before anything runs."""
    if not spec.expect:
        return
    n_states = len(loop.layout(base))
    names = expect_mod.condition_names(spec.keys, n_states)
    problems = []
    combos, ics = spec.combinations(), spec.ics(base)
    for rule in spec.expect:
        try:
            expect_mod.check_names(rule, names)
            hits = 0
            for combo in combos:
                values = dict(zip(spec.keys, combo, strict=True))
                for ic, x0 in enumerate(ics):
                    env = {**values, "ic": ic, **{f"x0_{j + 1}": float(v) for j, v in enumerate(x0)}}
                    hits += expect_mod.matches(rule, env)
            if hits == 0:
                raise expect_mod.RuleError(f"where: {rule.where!r} holds at none of the {len(combos) * len(ics)} "
                                           "points: a rule that checks nothing cannot fail; fix the condition "
                                           "or the axes")
        except expect_mod.RuleError as exc:
            problems.append(f"{rule.location}: {rule.label}: {exc}")
    if problems:
        raise UserError(problems)


def _check_shape(spec: Spec) -> None:
    for axis in spec.axes:
        if axis.key == X0_KEY:
            raise UserError(f"{axis.where}: sweep the initial state with "
                            "sweep.initial_conditions (list, grid or random), not as an axis")
    if not spec.axes and spec.initial_conditions is None:
        raise UserError("sweep: nothing to sweep: add a sweep: section with axes or initial_conditions, or "
                        "--axis KEY=VALUES (e.g. --axis compensation.r=0.9,1.0,1.05)")
    if spec.zip and len({len(a.values) for a in spec.axes}) > 1:
        lengths = ", ".join(f"{a.key} has {len(a.values)}" for a in spec.axes)
        raise UserError(f"sweep.zip: zipped axes need equal lengths ({lengths})")


# ------------------------------------------------------------------ validation


def validate(base, spec: Spec, limit: int = 10) -> None:
    """Build every point's config (and the engine's own checks) before anything runs.

    Raises one :class:`UserError` listing up to ``limit`` bad values, each with
    its axis, value and the field that refused it. Initial conditions do not
    interact with the other keys, so each axis combination is built once with
    the first initial state and each initial state once with the base config.
    """
    problems: list[str] = []
    seen: set[tuple] = set()
    ics = spec.ics(base)
    for combo in spec.combinations():
        values = dict(zip(spec.keys, combo, strict=True))
        _try(base, {**values, X0_KEY: ics[0]}, spec, values, problems, seen)
        if len(problems) >= limit:
            break
    for x0 in ics[1:] if len(problems) < limit else ():
        _try(base, {X0_KEY: x0}, spec, {X0_KEY: x0}, problems, seen)
    if problems:
        raise UserError(problems)


def _try(base, overrides: dict, spec: Spec, values: dict, problems: list, seen: set) -> None:
    try:
        cfg = config.override(base, overrides)
        engine.check(cfg)
    except UserError as exc:
        for detail, line in zip(exc.details, exc.lines, strict=False):
            field_ = detail.get("loc") or ""
            msg = detail.get("msg") or line
            if not field_:  # engine.check: "SOURCE: field: message"
                rest = line.split(": ", 1)[-1]
                field_, _, msg = rest.partition(": ")
            axis = next((a for a in spec.axes if a.key == field_), None)
            if axis is None:  # a check on another field (e.g. the engine's): blame the axes changing the base
                changed = [a for a in spec.axes if a.key in values and values[a.key] != _lookup(base, a.key)]
                axis = changed[0] if len(changed) == 1 else None
            if axis is not None:
                what = f"{axis.where}: value {values[axis.key]!r}"
            elif X0_KEY in values and len(values) == 1:
                what = f"{base.source}: sweep.initial_conditions: value {values[X0_KEY]!r}"
            else:
                point = ", ".join(f"{k}={v!r}" for k, v in values.items())
                what = f"{base.source}: sweep point {point}"
            key = (what, field_, msg)
            if key not in seen:
                seen.add(key)
                problems.append(f"{what}: {field_}: {msg}")


def _lookup(base, key: str):
    node = base.resolved()
    for part in key.split("."):
        if not isinstance(node, dict) or part not in node:
            return None
        node = node[part]
    return node
