"""Experiment configs: pydantic models, YAML loading with line numbers, ``--set``.

A config is a YAML mapping with the sections ``plant``, ``friction``,
``controller``, ``observer``, ``compensation`` and ``simulation`` (docs/config.md,
every key). Unknown keys are rejected; every error names the file, the YAML
line where there is one, the dotted field path and what was expected.
"""

from __future__ import annotations

import csv
import difflib
import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator
from pydantic_core import PydanticCustomError

from .errors import UserError
from .names import MethodName

# --------------------------------------------------------------------- YAML


class _Loader(yaml.SafeLoader):
    """SafeLoader that reads ``1e-9`` as a float (YAML 1.2) and rejects duplicate keys."""


_FLOAT_12 = re.compile(
    r"""^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
    |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
    |\.[0-9_]+(?:[eE][-+]?[0-9]+)?
    |[-+]?\.(?:inf|Inf|INF)
    |\.(?:nan|NaN|NAN))$""",
    re.X,
)
_Loader.yaml_implicit_resolvers = {k: list(v) for k, v in yaml.SafeLoader.yaml_implicit_resolvers.items()}
for _first in list("-+0123456789."):
    _Loader.yaml_implicit_resolvers[_first] = [
        (tag, rx) for tag, rx in _Loader.yaml_implicit_resolvers.get(_first, []) if tag != "tag:yaml.org,2002:float"
    ]
_Loader.add_implicit_resolver("tag:yaml.org,2002:float", _FLOAT_12, list("-+0123456789."))


def _construct_mapping(loader, node, deep=False):
    seen = {}
    for key_node, _ in node.value:
        key = loader.construct_object(key_node, deep=deep)
        if key in seen:
            raise yaml.constructor.ConstructorError(
                None, None, f"duplicate key {key!r} (first on line {seen[key] + 1})", key_node.start_mark
            )
        seen[key] = key_node.start_mark.line
    return yaml.SafeLoader.construct_mapping(loader, node, deep=deep)


_Loader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)


MAX_CONFIG_BYTES = 1_000_000  # a config is a few kB; sweep lists stay far below this
MAX_DEPTH = 32  # nesting of sections, lists and mappings (a config uses about 5)
MAX_NODES = 100_000  # scalars and collections after expanding aliases


def _check_shape(text: str) -> str | None:
    """Why ``text`` is refused before it is composed (None: it is not): too large, nested too deep, or
    expanding through aliases (``&a`` / ``*a``) beyond :data:`MAX_NODES` or into itself. Reads the
    parser's events only, in time and memory linear in the text: an alias bomb (nested anchors, each
    aliased many times) or a self-referential alias is refused before anything is built from it."""
    if len(text) > MAX_CONFIG_BYTES:
        return f"the file is {len(text) / 1e6:.3g} MB; a config is expected below {MAX_CONFIG_BYTES / 1e6:g} MB"
    sizes: dict[str, int] = {}  # anchor -> nodes it stands for, aliases expanded
    open_: list[list] = []  # the collections being read: [anchor, nodes so far]
    total = 0
    for event in yaml.parse(text, Loader=_Loader):
        if isinstance(event, yaml.AliasEvent):
            if any(entry[0] == event.anchor for entry in open_):
                return f"line {event.start_mark.line + 1}: the alias *{event.anchor} refers to its own anchor"
            weight = sizes.get(event.anchor, 1)
        elif isinstance(event, (yaml.ScalarEvent, yaml.MappingStartEvent, yaml.SequenceStartEvent)):
            weight = 1
        elif isinstance(event, (yaml.MappingEndEvent, yaml.SequenceEndEvent)):
            anchor, count = open_.pop()
            if anchor is not None:
                sizes[anchor] = count
            continue
        else:
            continue
        total += weight
        for entry in open_:
            entry[1] += weight
        if total > MAX_NODES:
            return (f"line {event.start_mark.line + 1}: the document expands to more than {MAX_NODES:,} values "
                    "(YAML aliases repeating anchors); a config is expected to be far smaller")
        if isinstance(event, (yaml.MappingStartEvent, yaml.SequenceStartEvent)):
            open_.append([event.anchor, 1])
            if len(open_) > MAX_DEPTH:
                return f"line {event.start_mark.line + 1}: nested deeper than {MAX_DEPTH} levels"
        elif isinstance(event, yaml.ScalarEvent) and event.anchor is not None:
            sizes[event.anchor] = 1
    return None


def parse_scalar(text: str) -> Any:
    """Parse one ``--set`` value as a YAML scalar (or flow sequence); raises ``yaml.YAMLError`` for a value
    :func:`_check_shape` refuses."""
    if not text.strip():
        return None
    refused = _check_shape(text)
    if refused is not None:
        raise yaml.YAMLError(refused)
    return yaml.load(text, Loader=_Loader)


def _line_map(node, prefix=(), lines=None) -> dict[tuple, int]:
    """Map dotted paths (tuples) of a composed YAML node tree to 1-based lines."""
    lines = {} if lines is None else lines
    if isinstance(node, yaml.MappingNode):
        for key_node, value_node in node.value:
            path = prefix + (str(key_node.value),)
            lines[path] = key_node.start_mark.line + 1
            _line_map(value_node, path, lines)
    elif isinstance(node, yaml.SequenceNode):
        for i, item in enumerate(node.value):
            lines[prefix + (i,)] = item.start_mark.line + 1
            _line_map(item, prefix + (i,), lines)
    return lines


# ------------------------------------------------------------------- models

PosFloat = Annotated[float, Field(gt=0)]
NonNegFloat = Annotated[float, Field(ge=0)]
Tolerance = Annotated[float, Field(gt=0, lt=1)]


class _Section(BaseModel):
    # strict: a quoted "0.5" (a YAML string) is not a number either
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, validate_default=True, strict=True)

    @field_validator("*", mode="before")
    @classmethod
    def _no_bool_numbers(cls, v, info):
        # YAML 'true' must not silently become 1.0; the only boolean fields are declared bool
        if cls.model_fields[info.field_name].annotation in (bool, bool | None):
            if v is not None and not isinstance(v, bool):
                raise ValueError(f"expected true or false, got {_describe(v)}")
            return v
        if isinstance(v, bool) or (isinstance(v, list) and any(isinstance(x, bool) for x in v)):
            raise ValueError("expected a number, got a boolean")
        return v


class Link(_Section):
    """One link of a planar serial chain (``plant.kind: chain``)."""

    name: str | None = Field(None, description="the name of the joint that turns this link (default j1, j2, ...)")
    m: PosFloat = Field(description="mass, kg")
    l: NonNegFloat = Field(description="length (joint to the next joint), m")
    lc: float = Field(description="centre of mass along the link from its joint, m")
    I: NonNegFloat = Field(description="inertia about the centre of mass (plane normal), kg m^2")


PLANT_KINDS = ("link", "chain", "urdf")


class Plant(_Section):
    """Plant (2.3): the thesis's link (``J``), or an arm of several joints: a planar serial chain
    (``kind: chain``, ``links``) or a robot read from a URDF file (``kind: urdf``, ``file``)."""

    kind: Literal["link", "chain", "urdf"] | None = Field(None, description="link (default), chain or urdf")
    J: PosFloat | None = Field(None, description="total inertia of driveline and arm, kg m^2/rad (kind: link)")
    links: list[Link] | None = Field(None, description="the links of a planar chain, from the base (kind: chain)")
    gravity: NonNegFloat | None = Field(None, description="gravity, m/s^2 (chain: default 0, the horizontal plane; "
                                        "urdf: default 9.81 along -z of the base)")
    file: str | None = Field(None, description="the URDF file, relative to the config file (kind: urdf)")
    joints: list[str] | None = Field(None, description="the URDF joints to actuate, in order (default: every "
                                     "revolute, continuous and prismatic joint in the file's order)")
    locked: dict[str, float] | None = Field(None, description="positions the other URDF joints are held at "
                                            "(rad or m; default 0)")
    _units: dict = {}  # a URDF's joints: rad or m (read with the file)

    @property
    def arm(self) -> bool:
        """Whether the plant is an arm of several joints (``kind: chain`` or ``urdf``; one joint is possible)."""
        return self.kind in ("chain", "urdf")

    @model_validator(mode="before")
    @classmethod
    def _link_needs_j(cls, data):
        # the link's J keeps the messages of a required number
        if isinstance(data, dict) and data.get("kind") in (None, "link"):
            if "J" not in data:
                raise PydanticCustomError("missing", "@J: required")
            if data["J"] is None:
                raise ValueError("@J: Input should be a valid number, got None")
        return data

    @model_validator(mode="after")
    def _kind(self):
        kind = self.kind or "link"
        given = {k for k in ("J", "links", "gravity", "file", "joints", "locked") if getattr(self, k) is not None}
        allowed = {"link": {"J"}, "chain": {"links", "gravity"}, "urdf": {"file", "joints", "locked", "gravity"}}[kind]
        extra = sorted(given - allowed)
        if extra:
            raise ValueError(f"@{extra[0]}: {', '.join(extra)} do not apply to kind: {kind} (its keys: "
                             f"{', '.join(sorted(allowed))})")
        need = {"link": "J", "chain": "links", "urdf": "file"}[kind]
        if need not in given:
            what = {"J": "J (total inertia, kg m^2/rad)", "links": "links (a list of {name, m, l, lc, I})",
                    "file": "file (a URDF file)"}[need]
            raise ValueError(f"@{need}: kind: {kind} needs {what}")
        if kind == "chain" and not self.links:
            raise ValueError("@links: a chain needs at least one link")
        if kind == "chain":
            names = self.chain_names()
            dup = sorted({n for n in names if names.count(n) > 1})
            if dup:
                raise ValueError(f"@links: joint names must differ; {', '.join(dup)} is given twice")
        return self

    def chain_names(self) -> list[str]:
        """The joint names of a chain: each link's ``name``, else ``j1, j2, ...``."""
        return [lk.name or f"j{i + 1}" for i, lk in enumerate(self.links or [])]


def _sets_shape(data: dict, required: tuple[str, ...], asym_what: str, missing_what: str, expected: str) -> None:
    """The one shape check of a friction parameter set: the symmetric keys or both ``positive:`` and
    ``negative:`` sets, not a mix; the symmetric keys ``required`` present (``Fs: ~`` is missing too)."""
    sym = [k for k in ("Fs", "Fc", "vs", "b", "beta") if k in data]
    asym = [k for k in ("positive", "negative") if k in data]
    if sym and asym:
        raise ValueError(f"give either Fs, Fc, vs, b, beta (symmetric) or positive: and negative: (asymmetric), "
                         f"not both (found {', '.join(sym + asym)})")
    if asym and len(asym) != 2:
        raise ValueError(f"{asym_what} needs both positive: and negative: parameter sets")
    if not asym:
        missing = [k for k in required if data.get(k) is None]
        if missing:
            raise ValueError(f"missing {missing_what} {', '.join(missing)}: expected {expected}, or positive: and "
                             "negative: sets")


def _check_levels(Fs, Fc) -> None:
    if Fs is not None and Fc is not None and Fs < Fc:
        raise ValueError(f"@Fc: expected Fs >= Fc > 0, got Fs = {Fs} < Fc = {Fc}")


class FrictionSide(_Section):
    """One parameter set of the Stribeck curve (2.2) plus viscous friction."""

    Fs: PosFloat = Field(description="static (break-away) level, Nm")
    Fc: PosFloat = Field(description="Coulomb level, Nm")
    vs: PosFloat = Field(description="Stribeck velocity, rad/s")
    b: NonNegFloat = Field(description="viscous coefficient, Nms/rad")
    beta: float = Field(1.0, ge=1, description="Stribeck shape, -")

    @model_validator(mode="after")
    def _levels(self):
        _check_levels(self.Fs, self.Fc)
        return self

    def as_tuple(self) -> tuple[float, float, float, float, float]:
        return (self.Fs, self.Fc, self.vs, self.b, self.beta)


class Drift(_Section):
    """A drift of the plant's friction levels in time (``friction.drift``; the compensation keeps its own
    levels): ``p(t) = p0 (1 + (k - 1) s(t))`` for ``Fs``, ``Fc`` and ``b`` of every set, with ``s = 1 -
    exp(-t / tau)`` (``warmup``) or ``s = sin(2 pi t / tau)`` (``sine``); or, with ``shape: table``, the
    levels measured against time in a CSV ``file`` (columns ``t`` and any of ``Fs``, ``Fc``, ``b``),
    interpolated linearly and held beyond the table's ends."""

    shape: Literal["warmup", "sine", "table"] = Field("warmup", description="warmup (default: 1 - exp(-t/tau)), "
                                                      "sine (sin(2 pi t/tau)) or table (a CSV file of levels)")
    tau: PosFloat | None = Field(None, description="time constant (warmup) or period (sine), s")
    Fs: PosFloat | None = Field(None, description="factor k on the static level Fs, - (default 1)")
    Fc: PosFloat | None = Field(None, description="factor k on the Coulomb level Fc, - (default 1)")
    b: NonNegFloat | None = Field(None, description="factor k on the viscous coefficient b, - (default 1)")
    file: str | None = Field(None, description="shape: table: a CSV with a column t (s) and any of Fs, Fc (Nm), b "
                             "(Nms/rad): the measured levels (of the positive set for asymmetric friction), "
                             "relative to the config's file")
    _table: tuple | None = None  # (t, k_Fs, k_Fc, k_b) of a table, set by the config's validation

    @model_validator(mode="after")
    def _keys(self):
        if self.shape == "table":
            given = [k for k in ("tau", "Fs", "Fc", "b") if getattr(self, k) is not None]
            if given:
                raise ValueError(f"@{given[0]}: shape: table reads the levels from its file; {', '.join(given)} "
                                 "belong to shape: warmup or sine")
            if self.file is None:
                raise ValueError("@file: shape: table needs file (a CSV of t and the levels Fs, Fc, b)")
        else:
            if self.tau is None:
                raise ValueError(f"@tau: shape: {self.shape} needs tau (s: its time constant or period)")
            if self.file is not None:
                raise ValueError(f"@file: file belongs to shape: table; shape: {self.shape} has tau and factors")
        return self

    def as_tuple(self) -> tuple[str, float, float, float, float]:
        if self.shape == "table":
            return ("table", 0.0, 1.0, 1.0, 1.0)  # the engine sets each segment (:meth:`segments`)
        return (self.shape, self.tau, *(1.0 if v is None else v for v in (self.Fs, self.Fc, self.b)))

    def load_table(self, source: str, reference: FrictionSide) -> None:
        """Read the table's CSV (relative to the config at ``source``) into factors on the ``reference`` levels."""
        path = urdf_path(self.file, source)
        where = f"friction.drift.file: {path}"
        try:
            rows = list(csv.reader(path.read_text().splitlines()))
        except OSError as err:
            raise ValueError(f"@file: cannot read {path} ({err.strerror or err})") from None
        rows = [r for r in rows if r and not r[0].lstrip().startswith("#")]
        if len(rows) < 2:
            raise ValueError(f"@file: {where}: expected a header (t and any of Fs, Fc, b) and at least one row")
        header = [h.strip() for h in rows[0]]
        unknown = [h for h in header if h not in ("t", "Fs", "Fc", "b")]
        if "t" not in header or unknown:
            raise ValueError(f"@file: {where}: columns t and any of Fs, Fc, b expected, got {', '.join(header)}")
        try:
            data = np.array([[float(v) for v in r] for r in rows[1:]])
        except ValueError:
            raise ValueError(f"@file: {where}: every entry must be a number") from None
        if data.shape[1] != len(header) or not np.all(np.isfinite(data)):
            raise ValueError(f"@file: {where}: every row needs {len(header)} finite numbers")
        t = data[:, header.index("t")]
        if np.any(np.diff(t) <= 0):
            raise ValueError(f"@file: {where}: t must increase from row to row")
        ref = {"Fs": reference.Fs, "Fc": reference.Fc, "b": reference.b}
        k = {name: data[:, header.index(name)] / ref[name] if name in header and ref[name] > 0 else np.ones(len(t))
             for name in ("Fs", "Fc", "b")}
        self._table = (t, k["Fs"], k["Fc"], k["b"])

    def factors(self, t):
        """``(k_Fs, k_Fc, k_b)`` at the times ``t`` (arrays): ``1 + (k - 1) s(t)``, or the table interpolated."""
        t = np.asarray(t, dtype=float)
        if self.shape == "table":
            tt, *ks = self._table
            return tuple(np.interp(t, tt, k) for k in ks)
        s = -np.expm1(-t / self.tau) if self.shape == "warmup" else np.sin(2 * np.pi * t / self.tau)
        return tuple(1.0 + ((1.0 if v is None else v) - 1.0) * s for v in (self.Fs, self.Fc, self.b))

    def segments(self, t_end: float) -> list[tuple[float, float, tuple, tuple]]:
        """A table's linear pieces over ``[0, t_end]``: ``(t_a, t_b, factors at t_a, factors at t_b)`` between the
        knots inside the run (the levels are linear on each)."""
        knots = [float(v) for v in self._table[0] if 0.0 < v < t_end]
        edges = [0.0, *knots, float(t_end)]
        at = np.array(self.factors(edges))
        return [(edges[i], edges[i + 1], tuple(at[:, i]), tuple(at[:, i + 1])) for i in range(len(edges) - 1)]


def _named_sides(fr) -> list[tuple[str, FrictionSide]]:
    """The plant's sets with the name a message gives them: one symmetric set, or ``positive``/``negative``."""
    pos, neg = fr.sides()
    return [("", pos)] if fr.symmetric else [(" (positive set)", pos), (" (negative set)", neg)]


def check_drift(drift: Drift, sides, t_end: float, where: str = "friction.drift") -> None:
    """Refuse a drift that makes a level negative or ``Fs < Fc`` of a set at some time of the run, naming
    when (the first such time on a fine grid of the run, and the set)."""
    t = np.linspace(0.0, t_end, 20001)
    if drift.shape == "table":  # piecewise linear: its extremes are at the knots
        t = np.union1d(t, drift._table[0][(drift._table[0] > 0) & (drift._table[0] < t_end)])
    k_fs, k_fc, k_b = drift.factors(t)
    for name, side in sides:
        fs = side.Fs * k_fs
        fc = side.Fc * k_fc
        b = side.b * k_b
        for what, bad in (("Fs <= 0", fs <= 0), ("Fc <= 0", fc <= 0), ("b < 0", b < -1e-15),
                          ("Fs < Fc", fs < fc * (1 - 1e-12))):
            if bad.any():
                i = int(np.argmax(bad))
                raise ValueError(f"@{where}: the drift makes {what}{name} from t = {t[i]:.6g} s on (Fs = "
                                 f"{fs[i]:.6g}, Fc = {fc[i]:.6g} Nm there); friction keeps Fs >= Fc > 0 at every "
                                 "time")


class Friction(_Section):
    """Friction model: ``smooth`` (3.1), ``nonsmooth`` (4.1) with a treatment, or ``lugre`` (dynamic,
    docs/further.md: the bristle state ``z`` with the Stribeck curve (2.2) as its steady state)."""

    model: Literal["smooth", "nonsmooth", "lugre"]
    eps: PosFloat | None = Field(None, description="atan steepness of (3.1), s/rad")
    treatment: Literal["switch", "event"] | None = None
    eta: PosFloat | None = Field(None, description="switch-band half width of (4.50), rad/s")
    Fs: PosFloat | None = None
    Fc: PosFloat | None = None
    vs: PosFloat | None = None
    b: NonNegFloat | None = None
    beta: float | None = Field(None, ge=1)
    positive: FrictionSide | None = None
    negative: FrictionSide | None = None
    sigma0: PosFloat | None = Field(None, description="LuGre bristle stiffness, Nm/rad (model: lugre)")
    sigma1: NonNegFloat | None = Field(None, description="LuGre bristle damping, Nms/rad (model: lugre; default 0)")
    drift: Drift | None = Field(None, description="the plant's levels drift in time (shape, tau, factors Fs, Fc, b); "
                                "the compensation keeps its own")
    joints: dict[str, dict[str, Any]] | None = Field(
        None, description="per-joint values of an arm: {<joint name>: {<key>: value}} overriding this section's keys")

    @property
    def law(self) -> str:
        """The friction law the engine runs: ``smooth``, ``switch``, ``event`` or ``lugre``."""
        return self.model if self.model in ("smooth", "lugre") else self.treatment

    @model_validator(mode="before")
    @classmethod
    def _shape(cls, data):
        if not isinstance(data, dict):
            return data
        _sets_shape(data, ("Fs", "Fc", "vs", "b"), "asymmetric friction", "friction parameter(s)",
                    "Fs, Fc, vs, b (and optional beta) for symmetric friction")
        model = data.get("model")
        lugre_keys = [k for k in ("sigma0", "sigma1") if data.get(k) is not None]
        if lugre_keys and model != "lugre":
            raise ValueError(f"{', '.join(lugre_keys)} apply only to model: lugre; remove them for model: {model}")
        if model == "lugre":
            extra = [k for k in ("eps", "treatment", "eta") if data.get(k) is not None]
            if extra:
                raise ValueError(f"{', '.join(extra)} do not apply to model: lugre (the LuGre plant is smooth; the "
                                 "compensation's law is compensation.law, with compensation.eps for law: smooth)")
            if data.get("sigma0") is None:
                raise ValueError("@sigma0: model: lugre needs sigma0 (bristle stiffness, Nm/rad; sigma1, the "
                                 "bristle damping, defaults to 0)")
        elif model == "smooth":
            if data.get("eps") is None:
                raise ValueError("@eps: model: smooth needs eps (atan steepness, s/rad)")
            extra = [k for k in ("treatment", "eta") if data.get(k) is not None]
            if extra:
                raise ValueError(f"{', '.join(extra)} apply only to model: nonsmooth; remove them for model: smooth")
        elif model == "nonsmooth":
            if data.get("eps") is not None:
                raise ValueError("eps applies only to model: smooth; remove it for model: nonsmooth")
            treatment = data.get("treatment")
            if treatment is None:
                raise ValueError("@treatment: model: nonsmooth needs treatment: switch (with eta) or treatment: event")
            if treatment == "switch" and data.get("eta") is None:
                raise ValueError("@eta: treatment: switch needs eta (band half width, rad/s)")
            if treatment == "event" and data.get("eta") is not None:
                raise ValueError("eta applies only to treatment: switch; remove it for treatment: event")
        return data

    @model_validator(mode="after")
    def _levels(self):
        if self.positive is None:
            _check_levels(self.Fs, self.Fc)
        if self.positive is None and self.beta is None:
            self.beta = 1.0
        return self

    @property
    def symmetric(self) -> bool:
        return self.positive is None

    def levels_at(self, t) -> dict[str, np.ndarray]:
        """The plant's levels at the times ``t`` with its drift (constant without one): ``Fs+``, ``Fc+``, ``b+``,
        ``Fs-``, ``Fc-``, ``b-`` (the result file's ``friction_levels``)."""
        t = np.asarray(t, dtype=float)
        k = self.drift.factors(t) if self.drift is not None else (np.ones(t.shape),) * 3
        out = {}
        for sign, side in zip("+-", self.sides(), strict=True):
            for name, factor in zip(("Fs", "Fc", "b"), k, strict=True):
                out[name + sign] = getattr(side, name) * factor
        return out

    def sides(self) -> tuple[FrictionSide, FrictionSide]:
        """``(positive, negative)`` parameter sets; equal for symmetric friction."""
        if self.positive is not None:
            return self.positive, self.negative
        s = FrictionSide(Fs=self.Fs, Fc=self.Fc, vs=self.vs, b=self.b, beta=self.beta)
        return s, s

    @property
    def label(self) -> str:
        if self.model == "smooth":
            return f"smooth, eps={self.eps:g}"
        if self.model == "lugre":
            return f"LuGre, sigma0={self.sigma0:g}, sigma1={self.sigma1 or 0.0:g}"
        return f"nonsmooth/{self.treatment}" + (f", eta={self.eta:g}" if self.treatment == "switch" else "")


class Controller(_Section):
    """PD controller on measured position and estimated velocity (2.12)."""

    n1: PosFloat = Field(description="proportional gain, Nm/rad")
    n2: PosFloat = Field(description="derivative gain, Nms/rad")
    ni: NonNegFloat | None = Field(None, description="integral gain, Nm/(rad s): adds the state q (q' = x1, "
                                   "uc = -n1 x1 - n2 xh - ni q); not given: PD control, no q")
    q_ref: float | list[float] | None = Field(
        None, description="set point of an arm's joints, rad or m (uc = -n1 (x1 - q_ref) - n2 xh; default 0): one "
        "number for every joint, or one per joint")
    gravity: bool | None = Field(None, description="an arm's model-based gravity compensation: u adds the gravity "
                                 "torque g(x1) of the plant's model (default false)")
    joints: dict[str, dict[str, Any]] | None = Field(
        None, description="per-joint values of an arm: {<joint name>: {<key>: value}} overriding this section's keys")

    @property
    def integral(self) -> bool:
        """Whether the controller has integral action (the state ``q``): ``ni`` is given, also as 0."""
        return self.ni is not None


class Observer(_Section):
    """Reduced-order observer (2.8), or with ``kind: full`` a full-order (Luenberger) observer
    (docs/further.md)."""

    kind: Literal["reduced", "full"] | None = Field(None, description="reduced (default, gain L) or full "
                                                    "(gains l1, l2; adds the state xh1)")
    L: PosFloat | None = Field(None, description="observer gain of the reduced observer, 1/s")
    l1: PosFloat | None = Field(None, description="full-order observer's position gain, 1/s")
    l2: PosFloat | None = Field(None, description="full-order observer's velocity gain, 1/s^2")
    b: NonNegFloat | None = Field(None, description="observer's viscous coefficient, Nms/rad")
    joints: dict[str, dict[str, Any]] | None = Field(
        None, description="per-joint values of an arm: {<joint name>: {<key>: value}} overriding this section's keys")

    @model_validator(mode="after")
    def _gains(self):
        if self.kind == "full":
            missing = [k for k in ("l1", "l2") if getattr(self, k) is None]
            if missing:
                raise ValueError(f"@{missing[0]}: kind: full needs l1 (1/s) and l2 (1/s^2), both > 0")
            if self.L is not None:
                raise ValueError("@L: L is the reduced observer's gain; kind: full uses l1 and l2")
        else:
            if self.L is None:
                raise ValueError("@L: the reduced observer needs L (observer gain, 1/s)")
            extra = [k for k in ("l1", "l2") if getattr(self, k) is not None]
            if extra:
                raise ValueError(f"@{extra[0]}: {', '.join(extra)} belong to kind: full (the full-order observer); "
                                 "the reduced observer has the one gain L")
        return self

    @property
    def full(self) -> bool:
        return self.kind == "full"


class CompensationSide(_Section):
    """One parameter set of the compensation's Stribeck curve (2.2); ``b`` is accepted for symmetry with
    ``friction:`` but no compensation rule ((3.1), (4.2), (4.52)) reads it."""

    Fs: PosFloat = Field(description="static (break-away) level the compensation assumes, Nm")
    Fc: PosFloat = Field(description="Coulomb level the compensation assumes, Nm")
    vs: PosFloat = Field(description="Stribeck velocity the compensation assumes, rad/s")
    b: NonNegFloat | None = Field(None, description="viscous coefficient, Nms/rad (optional; unused by the rules)")
    beta: float = Field(1.0, ge=1, description="Stribeck shape, -")

    @model_validator(mode="after")
    def _levels(self):
        _check_levels(self.Fs, self.Fc)
        return self


class CompensationModel(_Section):
    """The friction model the compensation uses (``compensation.model``): the symmetric keys ``Fs, Fc, vs``
    (optional ``b``, ``beta``) or ``positive:`` and ``negative:`` sets, as in ``friction:``. Absent: the
    plant's own parameters (the thesis's loop)."""

    Fs: PosFloat | None = None
    Fc: PosFloat | None = None
    vs: PosFloat | None = None
    b: NonNegFloat | None = None
    beta: float | None = Field(None, ge=1)
    positive: CompensationSide | None = None
    negative: CompensationSide | None = None

    @model_validator(mode="before")
    @classmethod
    def _shape(cls, data):
        if not isinstance(data, dict):
            return data
        _sets_shape(data, ("Fs", "Fc", "vs"), "an asymmetric compensation model", "compensation model parameter(s)",
                    "Fs, Fc, vs (and optional b, beta) for a symmetric model")
        return data

    @model_validator(mode="after")
    def _levels(self):
        if self.positive is None:
            _check_levels(self.Fs, self.Fc)
            if self.beta is None:
                self.beta = 1.0
        return self

    def sides(self) -> tuple[CompensationSide, CompensationSide]:
        """``(positive, negative)`` sets; equal for a symmetric model."""
        if self.positive is not None:
            return self.positive, self.negative
        s = CompensationSide(Fs=self.Fs, Fc=self.Fc, vs=self.vs, b=self.b, beta=self.beta)
        return s, s


ADAPT_RATE = 25.0
"""The default adaptation gain makes the factors' rate 1/ADAPT_RATE of the observer error's (docs/adaptive.md)."""
ADAPT_BANDWIDTH = 5.0
"""Default bandwidth of the adaptation's position filter, in units of the observer gain L (continuous loops)."""
DEAD_ZONE_SIGMAS = 4.0
"""A sampled loop's default dead zone, in standard deviations of the measurement noise the filtered error sees."""


def adapt_gain(J: float, L: float, b_obs: float, Fs: float, r: float) -> float:
    """The default adaptation gain, 1/(Nm rad): the gain at which the factors' own rate, ``gain r^2 Fs^2 /
    (J L + b)`` (the law with the error at its quasi-static value ``r theta~ phi / (J L + b)``, ``phi ~ Fs``),
    is 1/:data:`ADAPT_RATE` of the observer error's rate ``L + b/J``: the adaptation slow against the error
    it reads, as the averaging behind the law assumes. ``r = 0`` (no compensation): the gain of ``r = 1``."""
    r = r if r > 0.0 else 1.0
    return (J * L + b_obs) * (L + b_obs / J) / (ADAPT_RATE * r * r * Fs * Fs)


class Adapt(_Section):
    """Adaptive compensation (``compensation.adapt``): factors ``theta.Fs``, ``theta.Fc`` on the compensation's
    levels estimated on line by the gradient law of docs/adaptive.md, from ``y``, ``xh`` and ``uc`` only."""

    gain: NonNegFloat | None = Field(None, description="adaptation gain of both factors, 1/(Nm rad) (default: the "
                                     "rule of docs/adaptive.md, about 20 for figure 4.13's loop; 0 with no leakage: "
                                     "no adaptation)")
    gain_Fs: NonNegFloat | None = Field(None, description="the gain of theta.Fs alone (default: gain)")
    gain_Fc: NonNegFloat | None = Field(None, description="the gain of theta.Fc alone (default: gain)")
    bandwidth: PosFloat | None = Field(None, description="bandwidth of the position filter whose innovation "
                                       f"estimates the observer error, 1/s (default {ADAPT_BANDWIDTH:g} L; a sampled "
                                       "loop: L)")
    lower: NonNegFloat = Field(0.5, description="lower bound of the factors, - (default 0.5)")
    upper: PosFloat = Field(1.0, description="upper bound of the factors, - (default 1: never above the "
                            "configured levels)")
    dead_zone: NonNegFloat | None = Field(None, description="dead zone on the filtered error, rad/s (default 0; a "
                                          "sampled loop: 4 standard deviations of its measurement noise in eh)")
    leakage: NonNegFloat = Field(0.0, description="leakage of the factors towards 1, 1/s (default 0)")

    @model_validator(mode="after")
    def _bounds(self):
        if self.lower > self.upper:
            raise ValueError(f"@lower: lower ({self.lower:g}) above upper ({self.upper:g})")
        return self

    def gains(self, default: float | None = None) -> tuple[float, float]:
        """``(gain of theta.Fs, gain of theta.Fc)``; ``default``: the gain where ``gain`` is not given."""
        gain = self.gain if self.gain is not None else default
        return (gain if self.gain_Fs is None else self.gain_Fs, gain if self.gain_Fc is None else self.gain_Fc)

    @property
    def inert(self) -> bool:
        """Zero gains and no leakage: the factors never move (the loop is the fixed compensation's)."""
        return self.gains(1.0) == (0.0, 0.0) and self.leakage == 0.0

    def as_tuple(self, L: float, default_gain: float, sampling=None) -> tuple[float, ...]:
        """The record's entries; ``sampling``: a digital loop's section (its defaults: :meth:`defaults`)."""
        gs, gc = self.gains(default_gain)
        a, dead = self.defaults(L, sampling)
        return (gs, gc, a, self.lower, self.upper, dead, self.leakage)

    def defaults(self, L: float, sampling=None) -> tuple[float, float]:
        """``(bandwidth, dead_zone)`` with their defaults: the continuous loop ``5 L`` and no dead zone; a digital
        loop (``sampling``) ``L`` and four standard deviations of the filtered error's measurement noise,
        ``4 a sqrt(noise^2 + quantization^2 / 12)`` (docs/adaptive.md: the noise question)."""
        digital = sampling is not None
        a = self.bandwidth if self.bandwidth is not None else (L if digital else ADAPT_BANDWIDTH * L)
        if self.dead_zone is not None:
            return a, self.dead_zone
        if not digital:
            return a, 0.0
        return a, DEAD_ZONE_SIGMAS * a * math.sqrt(sampling.noise ** 2 + sampling.quantization ** 2 / 12.0)


class Compensation(_Section):
    """Model-based friction compensation scaled by ``r`` (5.1)/(5.7). The thesis's loop compensates with
    its own friction model; ``model:`` gives the compensation a friction model of its own (a plant whose
    friction has drifted from it); with a LuGre plant the compensation is the static rule ``law``."""

    r: NonNegFloat = Field(1.0, description="compensation scale, -")
    model: CompensationModel | None = Field(
        None, description="the compensation's own friction model (Fs, Fc, vs, optional b, beta; or positive: "
        "and negative: sets); absent: the plant's friction parameters")
    law: Literal["nonsmooth", "smooth"] | None = Field(
        None, description="with friction.model: lugre only: nonsmooth (default; rule (4.2)) or smooth ((3.1), "
        "with eps)")
    eps: PosFloat | None = Field(None, description="atan steepness of the smooth compensation (3.1), s/rad "
                                 "(with law: smooth)")
    adapt: Adapt | None = Field(None, description="adaptive compensation: factors theta.Fs, theta.Fc on the "
                                "compensation's levels estimated on line ({} for the defaults)")
    joints: dict[str, dict[str, Any]] | None = Field(
        None, description="per-joint values of an arm: {<joint name>: {<key>: value}} overriding this section's keys")

    def sides(self, pos: FrictionSide, neg: FrictionSide) -> tuple[FrictionSide, FrictionSide]:
        """The compensation's ``(positive, negative)`` sets as full friction sides: ``model``'s (an absent
        ``b`` is the plant's side's, unread by the rules), else the plant's ``pos``, ``neg``."""
        if self.model is None:
            return pos, neg
        cpos, cneg = self.model.sides()
        return tuple(FrictionSide(Fs=c.Fs, Fc=c.Fc, vs=c.vs, b=plant.b if c.b is None else c.b, beta=c.beta)
                     for c, plant in ((cpos, pos), (cneg, neg)))


DEFAULT_MIN_STEPS = 5_000_000
DEFAULT_STEPS_PER_SECOND = 2_000.0
"""Default step budget: a limit cycle of the switch model at the default tolerances takes about 240
accepted steps per second (r = 1.05, L = 73.5), so a run to t_end = 1e5 s has an eightfold margin,
and a run that chatters is still stopped."""


class Simulation(_Section):
    """Initial state and solver settings."""

    t_end: PosFloat = Field(20.0, description="end time, s")
    x0: list[float] = Field(default_factory=lambda: [0.0, 0.0, 0.0],
                            description="the initial state, one number per state of the loop ([x1, x2, xh] for the "
                            "thesis's loop; more with further blocks, their initial values 0 when x0 is not given)")
    rtol: Tolerance = 1e-10
    atol: Tolerance = 1e-12
    method: MethodName = "auto"
    coordinates: Literal["error", "estimate"] = "error"
    output_dt: PosFloat | None = Field(None, description="output sampling, s; none: every accepted step")
    max_steps: int | None = Field(
        None, gt=0, le=10**12, description="step budget (accepted steps of the whole run), the run fails beyond "
        f"it; default: {DEFAULT_STEPS_PER_SECOND:g} per second of t_end, at least {DEFAULT_MIN_STEPS:g}")
    max_output_mb: PosFloat | None = Field(
        None, description="refuse a run whose output would exceed this many MB (default 1024), before it starts")
    error_accuracy: Literal["relative", "absolute"] = Field(
        "relative",
        description="where e is integrated as log|e|: 'relative' keeps e's relative accuracy far below atol; "
        "'absolute' gives e atol + rtol |e| like every other state (faster)",
    )

    @property
    def step_budget(self) -> int:
        """``max_steps``, or the default budget for ``t_end``."""
        if self.max_steps is not None:
            return self.max_steps
        return int(min(max(DEFAULT_MIN_STEPS, DEFAULT_STEPS_PER_SECOND * self.t_end), 10**12))



class Sampling(_Section):
    """Digital controller and encoder (docs/model.md, 'The sampled-data loop'): controller, observer and
    compensation run at ``rate``; the plant alone is integrated between samples."""

    rate: PosFloat = Field(description="sample rate, Hz")
    observer: Literal["zoh", "euler"] = Field("zoh", description="observer discretization")
    quantization: NonNegFloat = Field(0.0, description="encoder resolution, rad per count (0: none)")
    noise: NonNegFloat = Field(0.0, description="measurement noise standard deviation, rad")
    seed: int = Field(0, ge=0, le=2**63 - 1, description="seed of the measurement noise")
    delay: Literal[0, 1] = Field(0, description="computational delay, samples")
    u_max: PosFloat | None = Field(None, description="torque saturation, Nm (none: unsaturated)")


def numbers(n: int) -> str:
    """``three numbers``: how many numbers a message expects."""
    words = {1: "one number", 2: "two", 3: "three", 4: "four", 5: "five", 6: "six", 7: "seven"}
    return words[1] if n == 1 else f"{words.get(n, n)} numbers"


class Actuator(_Section):
    """A first-order lag between the commanded torque and the torque on the link (a block beyond the
    thesis: ``ua' = (u - ua) / tau``, adding the state ``ua``)."""

    tau: PosFloat = Field(description="torque time constant, s")


class Config(_Section):
    """One closed-loop experiment."""

    plant: Plant
    friction: Friction
    controller: Controller
    observer: Observer
    compensation: Compensation = Field(default_factory=Compensation)
    simulation: Simulation = Field(default_factory=Simulation)
    sampling: Sampling | None = None
    actuator: Actuator | None = None
    # where the config came from (not a YAML key)
    _source: str = "<config>"
    # an arm's joint names and each joint's sections (friction, controller, observer, compensation)
    _joint_names: tuple = ()
    _joint_sections: tuple = ()
    _joint_units: tuple = ()  # rad (revolute) or m (prismatic) per joint

    @model_validator(mode="after")
    def _blocks(self, info):
        """The initial state lists one number per state of the loop's blocks; combinations the engine cannot
        run are refused with the reason."""
        from .model.layout import BLOCK_STATES, THESIS_BLOCKS, blocks_of, for_config

        source = (info.context or {}).get("source", "<config>") if info is not None else "<config>"
        self._joint_names, self._joint_sections = _arm_sections(self, source)
        layout = for_config(self)
        x0 = self.simulation.x0
        adapt_names = {st.name for st in BLOCK_STATES["compensation.adapt"]}
        n_adapt = sum(1 for st in layout.states if st.name in adapt_names or st.name.rpartition(".")[0] in adapt_names)
        if len(x0) != len(layout):
            given = "x0" in self.simulation.model_fields_set
            if (not given and len(x0) < len(layout)) or (given and len(x0) == len(layout) - n_adapt):
                self.simulation.x0 = list(x0) + [s.initial for s in layout.states[len(x0):]]
            else:
                names = ", ".join(layout.names)
                raise ValueError(f"@simulation.x0: expected {numbers(len(layout))} [{names}], got {len(x0)} "
                                 "(one per state of the loop)")
        comp = self.compensation
        if self.friction.model != "lugre":
            given = [k for k in ("law", "eps") if getattr(comp, k) is not None]
            if given:
                raise ValueError(f"@compensation.{given[0]}: compensation.{' and '.join(given)} apply with "
                                 "friction.model: lugre only (a static friction model is compensated with itself)")
        elif comp.law == "smooth" and comp.eps is None:
            raise ValueError("@compensation.eps: compensation law: smooth needs eps (atan steepness of (3.1), s/rad)")
        elif comp.law != "smooth" and comp.eps is not None:
            raise ValueError("@compensation.eps: eps applies to compensation law: smooth only")
        if comp.model is not None and self.friction.law == "event" and self.sampling is None:
            raise ValueError("@compensation.model: the event treatment's exact stick/slip (its slip phases and stick "
                             "exit) compensates with the plant's own friction sets; with compensation.model use "
                             "treatment: switch or model: smooth (a sampled-data loop, sampling:, runs it with the "
                             "event treatment)")
        extra = [b for b in blocks_of(self) if b not in THESIS_BLOCKS]
        drift = self.friction.drift
        if drift is not None and drift.shape == "table":
            if self.friction.law == "event" and self.sampling is None:
                raise ValueError("@friction.drift.shape: the event treatment's stick/slip mode machine drifts by "
                                 "shape: warmup or sine; a table of measured levels runs with treatment: switch or "
                                 "model: smooth (or a sampled-data loop, sampling:)")
            if self._joint_names:
                raise ValueError("@friction.drift.shape: an arm's joints drift by shape: warmup or sine (a table of "
                                 "measured levels is modelled for the one-link loop)")
            drift.load_table(source, self.friction.sides()[0])
        if drift is not None and not self._joint_names:
            check_drift(drift, _named_sides(self.friction), self.simulation.t_end)
        for name, (fr, *_) in zip(self._joint_names, self._joint_sections, strict=True):
            if fr.drift is not None:
                check_drift(fr.drift, [(f" (joint {name}, {side[2:]}" if side else f" (joint {name})", s)
                                       for side, s in _named_sides(fr)], self.simulation.t_end)
        if "actuator.lag" in extra and self.sampling is not None:
            raise ValueError("@sampling: the sampled-data loop holds the controller's torque on the plant; it does "
                             "not compose the actuator lag (actuator.tau) yet")
        if self.friction.law == "event" and self.sampling is None:
            # the continuous mode machine drifts the plant's levels in time (warm-up, sine); the other blocks add
            # states or a compensation of their own that its phases do not carry
            extra = [b for b in extra if b != "friction.drift"]
            if extra:
                raise ValueError(f"@friction.treatment: the event treatment's stick/slip mode machine covers the "
                                 f"thesis's loop and a drifting friction; with {', '.join(extra)} use treatment: "
                                 "switch or model: smooth (a sampled-data loop, sampling:, runs it with every block)")
        return self

    @property
    def joint_names(self) -> tuple[str, ...]:
        """An arm's joint names, in order (empty for the thesis's link)."""
        return self._joint_names

    @property
    def joint_units(self) -> tuple[str, ...]:
        """An arm's position unit per joint: ``rad`` (revolute) or ``m`` (prismatic)."""
        return self._joint_units

    def joint(self, i: int) -> Config:
        """Joint ``i`` of an arm as a one-link config: its own friction, controller, observer and
        compensation (the sections with the ``joints:`` entry for it applied), the arm's simulation settings;
        ``plant.J`` is 1 (a placeholder: the arm's dynamics come from its mass matrix)."""
        fr, ctl, obs, comp = self._joint_sections[i]
        joint = Config.model_construct(plant=Plant.model_construct(J=1.0), friction=fr, controller=ctl, observer=obs,
                                       compensation=comp, simulation=self.simulation, sampling=None, actuator=None)
        joint._source = f"{self._source} (joint {self._joint_names[i]})"
        return joint

    def q_ref(self) -> list[float]:
        """An arm's set point per joint (``controller.q_ref`` with the joints' entries; default 0)."""
        return [float(ctl.q_ref or 0.0) for _, ctl, _, _ in self._joint_sections]

    def observer_b(self) -> float:
        """Observer's viscous coefficient: ``observer.b``, else the plant's (mean) ``b``."""
        if self.observer.b is not None:
            return self.observer.b
        pos, neg = self.friction.sides()
        return 0.5 * (pos.b + neg.b)

    @property
    def name(self) -> str:
        if self._source == DEFAULT_SOURCE:
            return "default"
        return Path(self._source).stem if self._source != "<config>" else "config"

    @property
    def source(self) -> str:
        return self._source

    def to_yaml(self) -> str:
        """The fully resolved config as YAML (defaults filled in)."""
        return yaml.safe_dump(self.resolved(), sort_keys=False, default_flow_style=None)

    def resolved(self) -> dict:
        return self.model_dump(mode="json", exclude_none=True)


# ---------------------------------------------------------------- arms (plant.kind: chain | urdf)

PER_JOINT = {
    "friction": ("Fs", "Fc", "vs", "b", "beta", "positive", "negative", "eps", "eta", "drift"),
    "controller": ("n1", "n2", "q_ref"),
    "observer": ("L", "b"),
    "compensation": ("r", "model", "adapt"),
}
"""The keys of each section that a ``joints:`` entry may set for one joint of an arm (the others, such as
``friction.model`` or ``controller.gravity``, are the arm's as a whole)."""
_SYMMETRIC = ("Fs", "Fc", "vs", "b", "beta")


def urdf_path(file: str, source: str) -> Path:
    """A URDF ``file`` of a config from ``source``: relative to the config file's folder (the working
    directory for a config without a file)."""
    path = Path(file)
    if path.is_absolute() or source in ("<config>", DEFAULT_SOURCE) or source.endswith("(packaged default)"):
        return path
    return Path(source).parent / path


def _arm_refusals(cfg) -> None:
    """The blocks an arm does not compose (yet), each refused with the reason."""
    fr = cfg.friction
    if fr.model == "lugre":
        raise ValueError("@friction.model: an arm's joints have static friction (smooth, or nonsmooth with the "
                         "switch treatment); LuGre friction is modelled for the one-link loop only")
    if fr.law == "event":
        raise ValueError("@friction.treatment: the event treatment's exact stick/slip mode machine is the one "
                         "link's; an arm's joints use treatment: switch (each stuck joint held by the torque that "
                         "keeps its acceleration zero given the others, within its static level) or model: smooth")
    if cfg.observer.full:
        raise ValueError("@observer.kind: an arm has the reduced observer of each joint (gain L); the full-order "
                         "observer is modelled for the one-link loop only")
    if cfg.controller.integral:
        raise ValueError("@controller.ni: integral action is modelled for the one-link loop only")
    if cfg.actuator is not None:
        raise ValueError("@actuator: the actuator lag is modelled for the one-link loop only")

    smp = cfg.sampling
    if smp is not None and smp.observer == "zoh":
        if "observer" in smp.model_fields_set:
            raise ValueError("@sampling.observer: an arm's observer model is nonlinear (M, c and g depend on the "
                             "position), so it has no exact zero-order-hold discretization: use observer: euler "
                             "(the default for arms)")
        smp.observer = "euler"


def _arm_sections(cfg, source: str) -> tuple[tuple, tuple]:
    """``(joint names, per-joint sections)`` of an arm (empty for the link); refuses a ``joints:`` entry
    naming no joint or setting a key without per-joint meaning, and arm keys on the link."""
    if not cfg.plant.arm:
        given = [f"{sec}.joints" for sec in PER_JOINT if getattr(cfg, sec).joints is not None]
        given += [f"controller.{k}" for k in ("q_ref", "gravity") if getattr(cfg.controller, k) is not None]
        if given:
            raise ValueError(f"@{given[0]}: {', '.join(given)} apply to an arm (plant.kind: chain or urdf); the "
                             "thesis's link has one joint")
        return (), ()
    _arm_refusals(cfg)
    names = tuple(cfg.plant.chain_names()) if cfg.plant.kind == "chain" else tuple(_urdf_names(cfg.plant, source))
    cfg._joint_units = tuple(getattr(cfg.plant, "_units", {}).get(n, "rad") for n in names)
    q_ref = cfg.controller.q_ref
    if isinstance(q_ref, list) and len(q_ref) != len(names):
        raise ValueError(f"@controller.q_ref: expected one number for every joint or {numbers(len(names))} "
                         f"[{', '.join(names)}], got {len(q_ref)}")
    per_joint = []
    for sec, keys in PER_JOINT.items():
        section = getattr(cfg, sec)
        entries = section.joints or {}
        for name, entry in entries.items():
            if name not in names:
                raise ValueError(f"@{sec}.joints.{name}: no joint {name!r} in the arm (its joints: "
                                 f"{', '.join(names)})")
            if not isinstance(entry, dict):
                raise ValueError(f"@{sec}.joints.{name}: expected a mapping of {sec} keys, got {_describe(entry)}")
            bad = [k for k in entry if k not in keys]
            if bad:
                raise ValueError(f"@{sec}.joints.{name}.{bad[0]}: {bad[0]} has no per-joint meaning here (a joint "
                                 f"may set {', '.join(keys)}; the others are the arm's as a whole)")
        base = section.model_dump(exclude_none=True, exclude={"joints"})
        rows = []
        for i, name in enumerate(names):
            merged = dict(base)
            entry = dict(entries.get(name) or {})
            if sec == "friction" and ("positive" in entry or "negative" in entry):
                for k in _SYMMETRIC:
                    merged.pop(k, None)
            if sec == "friction" and any(k in entry for k in _SYMMETRIC) and "positive" in merged \
                    and "positive" not in entry:
                raise ValueError(f"@friction.joints.{name}: the arm's friction is asymmetric (positive:, negative:); "
                                 "give this joint's positive: and negative: sets")
            if sec == "controller" and isinstance(q_ref, list):
                merged["q_ref"] = q_ref[i]
            merged.update(entry)
            if sec == "controller":
                merged.pop("gravity", None)
            if len(entry) == 0 and sec != "controller":
                rows.append(section)
                continue
            model = type(section)
            try:
                rows.append(model.model_validate(merged))
            except ValidationError as err:
                first = err.errors()[0]
                where = ".".join(str(x) for x in first["loc"] if not (isinstance(x, str) and "[" in x))
                msg = first["msg"].removeprefix("Value error, ")
                if msg.startswith("@"):
                    key, _, msg = msg[1:].partition(": ")
                    where = f"{where}.{key}" if where else key
                raise ValueError(f"@{sec}.joints.{name}{'.' + where if where else ''}: {msg}") from None
        per_joint.append(rows)
    return names, tuple(zip(*per_joint, strict=True))


_URDF_NAMES: dict = {}


def _urdf_names(plant, source: str) -> list[str]:
    """The joints a URDF arm actuates (``plant.joints``, checked against the file, else every revolute,
    continuous and prismatic joint of the file), read with pinocchio (cached by file and modification time)."""
    path = urdf_path(plant.file, source)
    if not path.is_file():
        raise ValueError(f"@plant.file: no URDF file {str(path)!r}")
    try:
        import pinocchio  # noqa: F401
    except ImportError:
        raise ValueError("@plant.file: plant.kind: urdf reads the robot with pinocchio, an optional extra: "
                         "pip install 'fricobs[urdf]' (PyPI package pin)") from None
    from .model import rigid

    key = (str(path.resolve()), path.stat().st_mtime_ns)
    if key not in _URDF_NAMES:
        try:
            every = rigid.from_urdf(path)
        except Exception as exc:  # pinocchio's parser raises its own errors
            raise ValueError(f"@plant.file: cannot read the URDF {str(path)!r}: {exc}") from None
        _URDF_NAMES[key] = (list(every.names), {n: ("m" if k == rigid.PRISMATIC else "rad")
                                                 for n, k in zip(every.names, every.kind, strict=True)})
    movable, units = _URDF_NAMES[key]
    plant._units = units
    chosen = list(plant.joints) if plant.joints is not None else [n for n in movable if n not in (plant.locked or {})]
    unknown = [n for n in chosen + list(plant.locked or {}) if n not in movable]
    if unknown:
        raise ValueError(f"@plant.joints: no movable joint {unknown[0]!r} in {path.name} (its revolute, continuous "
                         f"and prismatic joints: {', '.join(movable)})")
    both = [n for n in chosen if n in (plant.locked or {})]
    if both:
        raise ValueError(f"@plant.locked: joint {both[0]!r} is both actuated (plant.joints) and locked")
    if len(set(chosen)) != len(chosen) or not chosen:
        raise ValueError("@plant.joints: expected at least one joint, each named once")
    return chosen


# ---------------------------------------------------------------- loading

DEFAULT_NAME = "default.yaml"
DEFAULT_SOURCE = f"{DEFAULT_NAME} (packaged default)"


def project_configs(sub: str) -> Path:
    """``configs/<sub>`` of the project: in the working directory, else beside the source tree
    (an editable install, as ``make`` sets up)."""
    here = Path("configs") / sub
    if here.is_dir():
        return here
    return Path(__file__).resolve().parents[2] / "configs" / sub


def default_config_text() -> str:
    """The packaged default config (``fricobs/configs/default.yaml``, installed as package data beside
    this module: read from there, without ``importlib.resources``, 20 ms of a warm command's start)."""
    return (Path(__file__).resolve().parent / "configs" / DEFAULT_NAME).read_text()


def _describe(value) -> str:
    text = repr(value)
    return text if len(text) < 60 else text[:57] + "..."


def _dotted(loc: tuple) -> str:
    text = ""
    for part in loc:
        text += f"[{part}]" if isinstance(part, int) else (f".{part}" if text else str(part))
    return text or "(top level)"


def _section_model(loc: tuple):
    """The pydantic model of the section at ``loc`` (a tuple of keys), or None."""
    model = Config
    for part in loc:
        field = model.model_fields.get(part) if isinstance(part, str) else None
        if field is None:
            return None
        inner = [a for a in getattr(field.annotation, "__args__", (field.annotation,)) if isinstance(a, type)]
        sections = [a for a in inner if issubclass(a, BaseModel)]
        if not sections:
            return None
        model = sections[0]
    return model


def _unknown_key_message(loc: tuple) -> str:
    if loc == ("sweep",):
        return "unknown key here: a sweep: section is read by fricobs sweep only (run the sweep with it)"
    model = _section_model(loc[:-1])
    names = list(model.model_fields) if model is not None else []
    close = difflib.get_close_matches(str(loc[-1]), names, n=1, cutoff=0.6)
    hint = f"did you mean {_dotted(loc[:-1] + (close[0],))}?" if close else "check the spelling"
    known = f"; known keys here: {', '.join(names)}" if names else ""
    return f"unknown key ({hint}){known}"


def _unknown_keys(data, loc=()) -> list[dict]:
    """Pydantic-style errors for every unknown key in ``data``.

    Reported before validation because a section's own checks (such as the
    friction parameters being complete) stop pydantic before it looks at the
    keys: a misspelt ``Fss`` would otherwise show up only as a missing ``Fs``.
    """
    model = _section_model(loc)
    if model is None or not isinstance(data, dict):
        return []
    found = []
    for key, value in data.items():
        if key not in model.model_fields:
            found.append({"type": "extra_forbidden", "loc": loc + (key,), "msg": "", "input": value})
        else:
            found.extend(_unknown_keys(value, loc + (key,)))
    return found


def _format_errors(err: ValidationError | None, source: str, lines: dict, overridden: set,
                   unknown: list[dict] = ()) -> UserError:
    messages, details = [], []
    items = list(unknown)
    seen = {tuple(i["loc"]) for i in items}
    for item in err.errors() if err is not None else []:
        if item["type"] == "extra_forbidden" and tuple(item["loc"]) in seen:
            continue
        items.append(item)
    for item in items:
        loc = tuple(x for x in item["loc"] if not (isinstance(x, str) and "[" in x))
        msg = item["msg"]
        if msg.startswith("Value error, "):
            msg = msg[len("Value error, ") :]
        at = loc  # the key (or section) the check ran on
        if msg.startswith("@"):  # a model-level check that names its field
            key, _, msg = msg[1:].partition(": ")
            loc = loc + tuple(key.split("."))
        dotted = _dotted(loc)
        if item["type"] == "extra_forbidden":
            msg = _unknown_key_message(loc)
        elif item["type"] == "missing":
            msg = "required key is missing"
        elif item["type"] != "value_error" and "input" in item:
            msg = f"{msg}, got {_describe(item['input'])}"
        where = source
        line = None
        for n in range(len(loc), 0, -1):
            if loc[:n] in lines:
                line = lines[loc[:n]]
                break
        # from --set: the key (or one inside it) was overridden, or a --set created or changed
        # something inside the section whose check failed
        if any(loc[: len(o)] == o or (at and o[: len(at)] == at) for o in overridden):
            where = f"{source} (from --set)"
        elif line is not None:
            where = f"{source}:{line}"
        messages.append(f"{where}: {dotted}: {msg}")
        details.append({"loc": dotted, "msg": msg, "line": line})
    return UserError(messages, details)


def _apply_set(data: dict, item: str, source: str) -> tuple:
    if "=" not in item:
        raise UserError(f"--set {item!r}: expected dotted.key=value, e.g. --set observer.L=80")
    key, _, text = item.partition("=")
    path = tuple(key.strip().split("."))
    if not all(path):
        raise UserError(f"--set {item!r}: expected dotted.key=value, e.g. --set observer.L=80")
    try:
        value = parse_scalar(text)
    except yaml.YAMLError as exc:
        why = getattr(exc, "problem", None) or str(exc)
        raise UserError(f"--set {key}: value {text[:80]!r} is not a valid YAML scalar ({why})") from None
    node = data
    for part in path[:-1]:
        child = node.get(part) if isinstance(node, dict) else None
        if child is None:
            child = {}
            node[part] = child
        if not isinstance(child, dict):
            raise UserError(f"{source} (--set {key}): {part} is not a section, cannot set {key}")
        node = child
    if value is None:
        node.pop(path[-1], None)
    else:
        node[path[-1]] = value
    return path


def _read(path: str | Path | None) -> tuple[str, str]:
    """``(source, text)`` of a config file, or of the packaged default for ``None``."""
    if path is None:
        return DEFAULT_SOURCE, default_config_text()
    source = str(path)
    p = Path(path)
    if not p.exists():
        raise UserError(f"{source}: no such config file")
    if p.is_dir():
        raise UserError(f"{source}: is a directory, expected a YAML config file")
    try:
        return source, p.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise UserError(f"{source}: cannot read config file ({exc})") from None


def _parse(text: str, source: str, overrides) -> tuple[dict, dict, set]:
    """``(data, lines, overridden)``: the YAML mapping with ``--set`` applied, its line map."""
    try:
        refused = _check_shape(text)
        if refused is not None:
            raise UserError(f"{source}: refused: {refused}")
        node = yaml.compose(text, Loader=_Loader)
        data = yaml.load(text, Loader=_Loader)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None) or getattr(exc, "context_mark", None)
        where = f"{source}:{mark.line + 1}" if mark is not None else source
        problem = getattr(exc, "problem", None) or str(exc)
        raise UserError(f"{where}: malformed YAML: {problem}") from None
    if data is None:
        raise UserError(f"{source}: the config is empty; expected a YAML mapping with plant, friction, ... sections")
    if not isinstance(data, dict):
        kind = type(data).__name__
        kind = {"int": "an integer", "float": "a number", "str": "a string", "list": "a list", "bool": "a boolean"}.get(
            kind, f"a {kind}")
        raise UserError(f"{source}:1: expected a YAML mapping of sections (plant, friction, ...), got {kind}")
    lines = _line_map(node)
    overridden = {_apply_set(data, item, source) for item in overrides}
    return data, lines, overridden


def load(path: str | Path | None = None, overrides: list[str] | tuple = ()) -> Config:
    """Read, override and validate a config; raise :class:`UserError` on any problem.

    ``path=None`` loads the packaged default config.
    """
    source, text = _read(path)
    return loads(text, source, overrides)


def loads(text: str, source: str = "<config>", overrides: list[str] | tuple = ()) -> Config:
    """Validate config ``text``; ``source`` names it in messages."""
    data, lines, overridden = _parse(text, source, overrides)
    return _validate(data, source, lines, overridden)


@dataclass
class Section:
    """A section split off a config file before validation (such as ``sweep:``).

    ``data`` is the section's YAML value (``None`` when absent), ``lines`` maps
    dotted paths inside it (tuples, starting with the section's name) to
    1-based YAML lines, ``overridden`` holds the paths set by ``--set``.
    """

    name: str
    data: Any
    source: str
    lines: dict
    overridden: set

    def where(self, loc: tuple) -> str:
        """``FILE:LINE`` of ``loc`` (or its nearest enclosing key), ``FILE (from --set)`` if set there."""
        if any(loc[: len(o)] == o or o[: len(loc)] == loc for o in self.overridden):
            return f"{self.source} (from --set)"
        for n in range(len(loc), 0, -1):
            if loc[:n] in self.lines:
                return f"{self.source}:{self.lines[loc[:n]]}"
        return self.source


def load_with_sections(path: str | Path | None, overrides: list[str] | tuple = (),
                       sections: tuple[str, ...] = ()) -> tuple[Config, dict[str, Section]]:
    """Like :func:`load` for a file that also holds the top-level ``sections`` (e.g. ``sweep``).

    The sections are removed before the config is validated (``--set`` applies
    to them too, e.g. ``--set sweep.tail=20``) and returned unvalidated with
    their line numbers, for the caller to check.
    """
    source, text = _read(path)
    data, lines, overridden = _parse(text, source, overrides)
    split = {}
    for name in sections:
        split[name] = Section(name, data.pop(name, None), source,
                              {k: v for k, v in lines.items() if k[:1] == (name,)},
                              {o for o in overridden if o[:1] == (name,)})
    overridden = {o for o in overridden if o[:1] not in {(n,) for n in sections}}
    return _validate(data, source, lines, overridden), split


def _validate(data: dict, source: str, lines: dict, overridden: set) -> Config:
    unknown = _unknown_keys(data)
    try:
        cfg = Config.model_validate(data, context={"source": source})
    except ValidationError as err:
        raise _format_errors(err, source, lines, overridden, unknown) from None
    if unknown:
        raise _format_errors(None, source, lines, overridden, unknown)
    cfg._source = source
    return cfg


def override(cfg: Config, values: dict[str, Any]) -> Config:
    """A copy of ``cfg`` with dotted keys set to ``values``, validated, without YAML.

    ``override(cfg, {"observer.L": 35.0, "compensation.r": 1.05})`` is the
    programmatic ``--set`` (values are Python objects, not YAML text); a bad
    value raises :class:`UserError` naming the key. About 30 times cheaper than
    a YAML round trip, which matters for sweeps.
    """
    data = cfg.resolved()
    paths = set()
    for key, value in values.items():
        path = tuple(key.split("."))
        node = data
        for part in path[:-1]:
            child = node.get(part)
            if child is None:
                child = node[part] = {}
            if not isinstance(child, dict):
                raise UserError(f"{cfg.source}: {key}: {part} is not a section")
            node = child
        if value is None:
            node.pop(path[-1], None)
        else:
            node[path[-1]] = value.tolist() if hasattr(value, "tolist") else value
        paths.add(path)
    return _validate(data, cfg.source, {}, paths)
