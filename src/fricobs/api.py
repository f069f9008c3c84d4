"""Every ``fricobs`` command as a Python call (the command line, :mod:`fricobs.cli`, is a thin shell over these).

Each function takes a config (a :class:`fricobs.config.Config`, a YAML path, or ``None`` for the packaged
default) and ``values``: dotted overrides, either a mapping of Python values (``{"observer.L": 35}``, as
:func:`fricobs.override`) or a list of ``"dotted.key=value"`` strings (YAML scalars, exactly as ``--set``).
The keyword arguments mirror the command's options with the same defaults and the same checks; a bad
input raises :class:`fricobs.errors.UserError` with the message the command prints, a failed run
:class:`fricobs.errors.RunError`. Nothing is printed: messages go to the ``notify`` callback where a
command prints them on stderr, and long computations report to a ``progress`` callback where the command
shows a progress bar.

Each returns a typed result (a frozen dataclass): the numbers of the command's ``--json`` object as
attributes, the computed objects beside them, and ``to_dict()``, exactly the object ``--json`` prints.
Files are written where the command writes them (``output=`` is ``-o``; the default name is the
command's, under ``results/``). The calls are listed in docs/python.md.
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import signal
import threading
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal, Union, cast, overload

from ._format import plain as _plain
from .errors import RunError, UserError

if TYPE_CHECKING:
    from typing_extensions import TypeIs

    from .analysis.arm_gain import ArmCriticalGain
    from .analysis.continuation.driver import Result as BranchAnalysis
    from .analysis.continuation.nonsmooth import NonsmoothResult
    from .analysis.critical_gain import CriticalGain
    from .config import Config
    from .experiment import Experiment

ConfigLike = Union["Config", str, "os.PathLike[str]", None]
"""A config: a validated :class:`~fricobs.config.Config`, the path of a YAML file, or ``None`` (the packaged
default, thesis figure 4.13)."""

Values = Mapping[str, Any] | Sequence[str] | None
"""Dotted overrides: ``{"compensation.r": 0.9}`` (Python values) or ``["compensation.r=0.9"]`` (``--set``)."""

PathLike = Union[str, "os.PathLike[str]"]


def _fs(path: PathLike | None) -> str | Path | None:
    """``path`` as the internal readers and writers are annotated (``str | Path``): they open it with ``Path(path)``
    or ``h5py``, which take any ``os.PathLike``, so it is passed on as it is (a cast for the type checker only)."""
    return cast("str | Path | None", path)

ARM_COMMANDS = ("validate", "critical-gain", "stability", "simulate", "sweep", "plot", "report", "compare",
                "continue", "equilibrium-set")
"""The commands that take an arm (plant.kind: chain or urdf); the analyses of the one-link loop do not."""

MAX_MAP_AXIS = 4096
"""Points per gain-map axis (``equilibrium-set --map``)."""

LYAPUNOV_GAINS = "5,20,35,50,65,73,80"
"""The observer gains ``lyapunov-regions`` draws by default (figures 3.2, 4.5)."""

NONSMOOTH_BRANCH_POINTS = 40
"""The progress total of a non-smooth branch (followed by shooting in r)."""


# ------------------------------------------------------------------ results


@dataclass(frozen=True, kw_only=True)
class Result:
    """What every call returns: ``data`` is the command's ``--json`` object as computed; the subclasses
    name its numbers as typed attributes (``None`` where the object has no such key)."""

    data: dict = field(repr=False)

    def to_dict(self) -> dict:
        """Exactly the JSON object the command prints with ``--json`` (a fresh copy)."""
        return _plain(self.data)

    def open(self, lazy: bool | None = None):
        """The result file the call wrote (``output``) as xarray / pandas types (:func:`fricobs.open`; needs
        ``fricobs[notebook]``)."""
        from . import frames

        if not self.data.get("output"):
            raise UserError(f"{type(self).__name__}: this call wrote no result file to open")
        return frames.open(self.data["output"], lazy=lazy)

    @classmethod
    def _of(cls, data: dict, **objects: Any):
        named = {f.name for f in fields(cls)} - {"data"} - set(objects)
        return cls(data=data, **objects, **{name: data.get(name) for name in named})


@dataclass(frozen=True, kw_only=True)
class CriticalGainResult(Result):
    """``fricobs critical-gain``: L_c of (3.13) per side and overall, the config's L against it (an arm: the
    bound for several joints over its positions, docs/arms.md)."""

    model: str | None
    L_c: float
    L_c_positive: float | None
    L_c_negative: float | None
    eta_beta: float | None
    L: float
    margin: float
    observer_error_stable: bool
    verdict: str | None
    config: Config = field(repr=False)
    analysis: Any = field(repr=False)  # analysis.critical_gain.CriticalGain (arm: analysis.arm_gain.ArmCriticalGain)


@dataclass(frozen=True, kw_only=True)
class SimulationResult(Result):
    """``fricobs simulate``: the run's summary; the whole trajectory is in ``output`` (``fricobs.read``)."""

    output: str
    final_state: list
    final_error: Any
    states: list
    t_end: float
    steps: int
    rhs_evals: int
    wall_s: float
    compile_s: float
    method: str
    classification: str
    steady_state_error: float | None
    period: float | None
    transitions: int
    solver: dict
    figure: str | None
    config: Config = field(repr=False)
    experiment: Experiment = field(repr=False)  # trajectory: the first row and the classification's window only

    def to_dataset(self, lazy: bool | None = None):
        """The whole trajectory as an ``xarray.Dataset``, read from ``output`` (:func:`fricobs.frames.to_dataset`;
        ``lazy`` as :func:`fricobs.open`; needs ``fricobs[notebook]``)."""
        from . import frames

        return frames.to_dataset(self, lazy=lazy)


@dataclass(frozen=True, kw_only=True)
class EquilibriumSetResult(Result):
    """``fricobs equilibrium-set``: the equilibria (5.8)-(5.10), the steady-state error band. An arm: its rest set
    (docs/arms.md), the one-link keys per joint as ``{joint: value}`` (``intervals`` None, ``x1_per_xh`` a
    matrix) and the arm's own keys."""

    empty: bool
    intervals: list | None
    xh_min: float | dict
    xh_max: float | dict
    x1_min: float | dict
    x1_max: float | dict
    x1_per_xh: float | list
    r: float | dict
    L: float | dict
    model: str
    note: str
    config: Config = field(repr=False)
    analysis: Any = field(repr=False)  # analysis.equilibria.EquilibriumSet (arm: analysis.arm_equilibrium.ArmRestSet)
    error_min: dict | None = None  # an arm: the extremes of the position error x1 - q_ref per joint
    error_max: dict | None = None
    max_abs_error: dict | None = None
    worst_joint: str | None = None
    worst_error: float | None = None
    contains_set_point: bool | None = None
    map: dict | None = None  # two joints: the set in the plane of the position errors
    output: str | None = None  # the HDF5 file written (an arm with output=)


@dataclass(frozen=True, kw_only=True)
class GainMapResult(Result):
    """``fricobs equilibrium-set --map``: max |x1*| over two gains (figure 5.6), written to ``output``."""

    output: str
    figure: str
    axes: dict
    x1_max_max: float
    x1_max_min: float
    wall_s: float
    config: Config = field(repr=False)


@dataclass(frozen=True, kw_only=True)
class StabilityResult(Result):
    """``fricobs stability``: the smooth loop's linearisation at the origin (5.2)-(5.6), or why there is none."""

    linearizable: bool
    message: str | None
    jacobian: list | None
    eigenvalues: list
    stable: bool | None
    routh: dict | None
    r: float | None
    r_hopf: float | None
    r_hopf_numeric: float | None
    omega_hopf: float | None
    lambda3_hopf: float | None
    equilibrium_set: dict | None
    config: Config = field(repr=False)
    # analysis.stability.Stability (an arm: analysis.arm_stability's), the EquilibriumSet of a non-smooth loop,
    # or None (a discontinuous loop that is not the thesis's)
    analysis: Any = field(repr=False)


@dataclass(frozen=True, kw_only=True)
class LyapunovRegionsResult(Result):
    """``fricobs lyapunov-regions``: where dV/dt > 0 per observer gain, written to ``output``."""

    output: str
    figure: str
    L: list
    positive_fraction: list
    L_empty_grid: float | None
    L_empty_analytic: float | None
    bound: float
    config: Config = field(repr=False)
    analysis: Any = field(repr=False)  # analysis.lyapunov's regions


@dataclass(frozen=True, kw_only=True)
class BranchResult(Result):
    """``fricobs continue``: a branch of limit cycles, written to ``output``."""

    output: str
    points: int
    hopf: list
    folds: list
    parameter: str
    start: Any
    stop: str
    value_range: list
    last_value: float
    stable_points: int
    wall_s: float
    messages: list
    figure: str
    config: Config = field(repr=False)
    analysis: Any = field(repr=False)  # analysis.continuation's Result (or the non-smooth branch's)

    def to_frame(self):
        """The branch as a ``pandas.DataFrame``, one row per point (:func:`fricobs.frames.to_frame`; needs
        ``fricobs[notebook]``)."""
        from . import frames

        return frames.to_frame(self)


@dataclass(frozen=True, kw_only=True)
class FoldCurveResult(Result):
    """``fricobs continue --fold-curve KEY``: r_Fold and r_b against a second parameter, written to ``output``."""

    output: str
    second: str
    start: float
    points: int
    fold_curve: list
    hopf_curve: list
    max_slope_change: float | None
    max_trivial_multiplier_error: float | None
    wall_s: float
    messages: list
    figure: str
    config: Config = field(repr=False)
    analysis: Any = field(repr=False)  # analysis.continuation.fold_curve's curve


@dataclass(frozen=True, kw_only=True)
class SweepPlan(Result):
    """``fricobs sweep --dry-run``: what the sweep would run (nothing is run or written)."""

    output: str
    points: int
    axes: list
    initial_conditions: int
    first: list
    config: Config = field(repr=False)
    spec: Any = field(repr=False)  # sweep.spec.Spec


@dataclass(frozen=True, kw_only=True)
class SweepResult(Result):
    """``fricobs sweep``: a finished sweep (``output``, ``csv``, ``markdown`` written). Failed points and
    violated expectations are results, not exceptions: ``exit_code`` (0, 3 or 4) and ``problems`` say
    what the command reports for them."""

    output: str
    points: int
    done: int
    ran: int
    failed: int
    wall_s: float
    startup_s: float
    executor: str
    workers: int
    resumed: int
    csv: str
    markdown: str
    expectations: dict | None
    junit: str | None
    config: Config = field(repr=False)
    spec: Any = field(repr=False)  # sweep.spec.Spec
    table: Any = field(repr=False)  # sweep.table.Table: every point's row
    checked: list = field(repr=False)  # sweep.expect outcomes, one per sweep.expect rule

    def to_frame(self):
        """The sweep table as a ``pandas.DataFrame`` with typed columns (:func:`fricobs.frames.to_frame`; needs
        ``fricobs[notebook]``)."""
        from . import frames

        return frames.to_frame(self)

    @property
    def problems(self) -> list[str]:
        """The error lines the command prints at its end (none: exit 0)."""
        from .sweep import expect

        violations = expect.messages(self.checked)
        if self.failed:
            return [f"{self.failed} of {self.points} points failed (see {self.markdown})"] + violations
        if violations:
            broken = [o.rule.label for o in self.checked if o.violated]
            return violations + [f"{len(broken)} of {len(self.checked)} expectations violated "
                                 f"({', '.join(broken)}; see {self.markdown})"]
        return []

    @property
    def exit_code(self) -> int:
        """0, 3 (points failed) or 4 (an expectation violated), as ``fricobs sweep``."""
        if self.failed:
            return 3
        return 4 if any(o.violated for o in self.checked) else 0


@dataclass(frozen=True, kw_only=True)
class DesignResult(Result):
    """``fricobs design``: the robust choice of L, n1, n2, r (``output``, the chart in ``figure``)."""

    output: str
    recommended: dict | None
    L_c_worst: float
    r_safe: float
    feasible: int
    points: int
    axes: Any
    notes: list
    figure: str | None
    verification: dict | None
    config: Config = field(repr=False)
    analysis: Any = field(repr=False)  # analysis.design.Design

    @property
    def problems(self) -> list[str]:
        """Why the command exits 1: no grid point qualifies, or the verification failed (none: exit 0)."""
        if self.recommended is None:
            return list(self.notes[-1:])
        ver = self.verification
        if ver is not None and not ver["ok"]:
            return [f"verification: {ver['oscillating']} oscillating, {ver['unresolved']} unresolved, "
                    f"{ver['failed']} failed, {ver['above_bound']} above the bound, of {ver['points']} runs "
                    f"(see {ver['output']})"]
        return []

    @property
    def exit_code(self) -> int:
        """1 when no grid point qualifies or the verification failed, else 0 (as ``fricobs design``)."""
        ver = self.verification
        return 1 if self.recommended is None or (ver is not None and not ver["ok"]) else 0


class VerificationInterrupted(Exception):
    """SIGINT (or SIGTERM) during ``design``'s verification: the design file is written, the verification not."""

    exit_code = 130

    def __init__(self, outcome: Any, design_output: Path):
        self.outcome = outcome
        self.design_output = design_output
        super().__init__(f"verification interrupted after {outcome.done} of {outcome.points} runs; the design "
                         f"({design_output}) is written, the verification's finished runs are in its journal: run "
                         "the same command with --resume to finish it")


@dataclass(frozen=True, kw_only=True)
class IdentifyResult(Result):
    """``fricobs identify``: the Stribeck curve (2.2) plus viscous friction fitted per side (Table 2.1)."""

    positive: dict | None
    negative: dict | None
    average: dict
    rms_residual: float
    warnings: list
    output: str | None
    result: str | None
    figure: str | None
    config: Config = field(repr=False)  # the base config with the fitted friction
    yaml: str = field(repr=False)  # the text -o writes
    analysis: Any = field(repr=False)  # identify.fit's identification


@dataclass(frozen=True, kw_only=True)
class VirtualExperimentsResult(Result):
    """``fricobs identify --virtual``: the identification experiments run on a config's model."""

    steady: str
    breakaway: str
    velocities: int
    ramps: int
    settings: dict
    config: Config = field(repr=False)


@dataclass(frozen=True, kw_only=True)
class CompareResult(Result):
    """``fricobs compare A B``: two sweeps point by point; ``exit_code`` 0 when they agree, 4 when not."""

    a: str
    b: str
    rtol: float
    atol: float
    points: Any
    only_a: Any
    only_b: Any
    columns: Any
    agree: bool
    verdict: str
    junit: str | None
    comparison: Any = field(repr=False)  # sweep.compare.Comparison

    @property
    def exit_code(self) -> int:
        return 0 if self.agree else 4


@dataclass(frozen=True, kw_only=True)
class ReproduceResult(Result):
    """``fricobs reproduce``: one thesis chapter's runs, figures and REPORT.md. ``failure`` is the message of
    rows that are unexplained or failed (``exit_code`` 1; ``to_dict()`` is the object without it)."""

    chapter: int
    report: str
    counts: dict
    rows: int
    wall_s: float
    cached: int
    runs: int
    failure: str | None
    analysis: Any = field(repr=False)  # thesis.runner.ChapterResult

    @property
    def exit_code(self) -> int:
        return 1 if self.failure else 0


@dataclass(frozen=True, kw_only=True)
class ThesisReportResult(Result):
    """``fricobs report``: every reproduced chapter in one REPORT.md and a self-contained REPORT.html."""

    markdown: str
    html: str
    counts: dict
    failure: str | None

    @property
    def exit_code(self) -> int:
        return 1 if self.failure else 0


# ------------------------------------------------------------------ configs


def _parse_sets(items: Sequence[str]) -> dict[str, Any]:
    """``["a.b=1"]`` as ``{"a.b": 1}`` (YAML scalars, with ``--set``'s checks)."""
    from .config import parse_scalar

    values = {}
    for item in items:
        key, sep, text = item.partition("=")
        if not sep or not all(key.strip().split(".")):
            raise UserError(f"--set {item!r}: expected dotted.key=value, e.g. --set observer.L=80")
        values[key.strip()] = parse_scalar(text)
    return values


def _split_values(values: Values) -> tuple[list[str], dict[str, Any]]:
    """``(--set strings, mapping)`` of ``values``."""
    if values is None:
        return [], {}
    if isinstance(values, Mapping):
        return [], dict(values)
    if isinstance(values, str) or not all(isinstance(v, str) for v in values):
        raise UserError(f"values {values!r}: expected a mapping of dotted keys to values, or a list of "
                        "'dotted.key=value' strings")
    return list(values), {}


def _is_config(cfg: Any) -> TypeIs[Config]:
    from .config import Config

    return isinstance(cfg, Config)


def load(cfg: ConfigLike = None, values: Values = None, one_link: str | None = None) -> Config:
    """The validated config of a call: ``cfg`` with ``values`` set. ``one_link``: the name of a command that
    covers the one-link loop only, which refuses an arm with one message."""
    from . import config as config_mod

    strings, mapping = _split_values(values)
    if _is_config(cfg):
        conf = cfg
        mapping = {**_parse_sets(strings), **mapping}
    else:
        conf = config_mod.load(_fs(cfg), strings)
    if mapping:
        conf = config_mod.override(conf, mapping)
    if one_link is not None and conf.plant.arm:
        raise UserError(f"{conf.source}: plant.kind: {one_link} covers the one-link loop (plant.kind: link) only; "
                        f"for an arm ({conf.plant.kind} of {len(conf.joint_names)} joints) use "
                        f"{', '.join(ARM_COMMANDS)}")
    return conf


def _load_sweep(cfg: ConfigLike, values: Values, section: Mapping | None):
    """``(config, sweep section)``: the file's ``sweep:`` section (or ``section``), ``values`` set on both."""
    from . import config as config_mod

    strings, mapping = _split_values(values)
    if _is_config(cfg):
        conf, found = cfg, config_mod.Section("sweep", None, cfg.source, {}, set())
        mapping = {**_parse_sets(strings), **mapping}
    else:
        conf, sections = config_mod.load_with_sections(_fs(cfg), strings, ("sweep",))
        found = sections["sweep"]
    if section is not None:
        found = config_mod.Section("sweep", _plain(dict(section)), found.source, {}, set())
    swept = {k: v for k, v in mapping.items() if k.split(".")[0] == "sweep"}
    rest = {k: v for k, v in mapping.items() if k not in swept}
    if swept:
        data = json.loads(json.dumps(_plain(found.data))) if isinstance(found.data, dict) else {}
        overridden = set(found.overridden)
        for key, value in swept.items():
            path = tuple(key.split("."))
            node = data
            for part in path[1:-1]:
                node = node.setdefault(part, {})
                if not isinstance(node, dict):
                    raise UserError(f"{found.source}: {key}: {part} is not a section")
            node[path[-1]] = _plain(value)
            overridden.add(path)
        found = config_mod.Section("sweep", data, found.source, found.lines, overridden)
    if rest:
        conf = config_mod.override(conf, rest)
    return conf, found


def _inputs(cfg: ConfigLike, conf: Config) -> tuple:
    """The files a command reads (its outputs must not overwrite them)."""
    if cfg is None:
        return (None,)
    return (Path(conf.source),) if _is_config(cfg) else (cfg,)


def _command(name: str, command: str | None) -> str:
    """The command line recorded in the files written (the CLI passes its own)."""
    return command or f"fricobs.{name}"


def _figure(path: Path, kind: str) -> str:
    """Draw a command's figure beside its HDF5 file."""
    from . import plots

    return str(plots.plot(path, kind=kind).output)


@contextlib.contextmanager
def _sigterm_as_interrupt() -> Iterator[None]:
    """SIGTERM stops a sweep like Ctrl-C: the journal stays intact (only from the main thread, where signal
    handlers can be set)."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def handler(signum, frame):
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


@contextlib.contextmanager
def _shown(progress: Any, label: str, total: float | None, feed: Callable) -> Iterator[Any]:
    """The callback of a call's ``progress``: a callable as it is, None or False none, True a bar
    (:mod:`fricobs.progress`: the notebook's in Jupyter, else rich's on stderr) fed by ``feed(bar)``."""
    if progress is True:
        from . import progress as progress_mod

        with progress_mod.bar(label, total) as bar:
            yield feed(bar)
    elif progress is None or progress is False:
        yield None
    elif callable(progress):
        yield progress
    else:
        raise UserError(f"progress={progress!r}: expected a callable, True (a progress bar) or None")


# ------------------------------------------------------------------ one experiment


@dataclass(frozen=True, kw_only=True)
class ValidationResult(Result):
    """``fricobs validate``: a valid config (and its ``sweep:`` section, every point): ``kind`` (``simulation`` or
    ``sweep``), the sweep's ``points``; ``data["config"]`` the fully resolved config as the JSON shows it. An
    invalid one raises :class:`UserError` (its ``details``: the errors the JSON lists)."""

    valid: bool
    errors: list
    kind: str
    points: int | None
    config: Config = field(repr=False)


def validate(cfg: ConfigLike = None, values: Values = None) -> ValidationResult:
    """Validate a config and its ``sweep:`` section, every point, as ``fricobs sweep --dry-run`` does
    (``fricobs validate``)."""
    conf, found = _load_sweep(cfg, values, None)
    extra: dict[str, Any] = {}
    if found.data is not None:
        from .sweep import spec as spec_mod

        spec = spec_mod.parse(found, conf)
        spec_mod.validate(conf, spec)
        extra = {"points": len(spec.points(conf)), "sweep": spec.canonical(conf)}
    kind = "sweep" if extra else "simulation"
    return ValidationResult._of({"valid": True, "errors": [], "kind": kind, **extra, "config": conf.resolved()},
                                config=conf)


@dataclass(frozen=True, kw_only=True)
class PlotResult(Result):
    """``fricobs plot``: the ``figure`` of ``kind`` drawn from ``input`` (a result file, or several), or with
    ``list_kinds`` the figure ``kinds`` valid for it (``default``: its main figure; ``described``: each kind with
    its one-line text)."""

    input: Any
    kind: str | None
    figure: str | None
    kinds: list | None
    default: str | None
    described: list | None = field(repr=False, default=None)


def plot(results: PathLike | Sequence[PathLike] | None = None, *, kind: str | None = None,
         output: PathLike | None = None, list_kinds: bool = False) -> PlotResult:
    """Draw a figure of a result file (``fricobs plot``; matplotlib, no display needed): ``kind`` (default the
    file's main figure), ``output`` (default beside the result, same stem, .png); several simulation results:
    one ``projection`` figure; ``list_kinds``: the kinds valid for the file (all kinds without one)."""
    from . import plots
    from ._files import check_output

    paths: list[str | Path] = [] if results is None else [Path(results)] if isinstance(results, (str, os.PathLike)) \
        else [Path(r) for r in results]
    output = None if output is None else Path(output)
    if len(paths) > 1:
        if list_kinds:
            raise UserError("plot --list-kinds: give at most one result file")
        res = plots.plot_many(paths, kind or "projection", output)
        return PlotResult._of({"input": [str(r) for r in paths], "kind": res.kind, "figure": str(res.output)})
    result = paths[0] if paths else None
    if list_kinds:
        described = plots.describe(plots.kinds_for(result))
        return PlotResult._of({"input": str(result) if result else None, "kinds": [k for k, _ in described],
                               "default": described[0][0] if result else None}, described=described)
    if result is None:
        raise UserError("plot: expected a result file (RESULT.h5), or --list-kinds")
    if output is not None:
        check_output(output, (".png", ".pdf", ".svg"), inputs=(result,))
    res = plots.plot(result, kind, output)
    return PlotResult._of({"input": str(result), "kind": res.kind, "figure": str(res.output)})


def critical_gain(cfg: ConfigLike = None, values: Values = None) -> CriticalGainResult:
    """The critical observer gain L_c (3.13) per friction side and overall, the config's L against it
    (``fricobs critical-gain``). An arm: the bound for several joints over its positions."""
    conf = load(cfg, values)
    res: CriticalGain | ArmCriticalGain
    if conf.plant.arm:
        from .analysis.arm_gain import critical_gain as arm_critical_gain

        res = arm_critical_gain(conf)
    else:
        from .analysis.critical_gain import critical_gain as compute

        res = compute(conf)
    return CriticalGainResult._of(res.as_dict(), config=conf, analysis=res)


def simulate(cfg: ConfigLike = None, values: Values = None, *, output: PathLike | None = None, plot: bool = False,
             progress: Callable[[float], None] | bool | None = None,
             command: str | None = None) -> SimulationResult:
    """Simulate the closed loop into an HDF5 file (``fricobs simulate``; default ``results/<config name>.h5``).

    ``plot``: also draw the ``states`` figure (an arm: ``joints``) beside it. ``progress(t)`` is called with
    the simulated time as the run advances (from the run's worker thread); ``progress=True`` shows a bar
    (:mod:`fricobs.progress`: in the notebook in Jupyter, else on stderr). The result's ``experiment`` keeps
    the trajectory's first and last rows (the rest streamed into the file, the classification read back from
    it); :func:`fricobs.run` keeps all of it in memory, :func:`fricobs.read` reads the file.
    """
    from . import experiment, results
    from ._files import check_output

    conf = load(cfg, values)
    inputs = _inputs(cfg, conf)
    out_path = check_output(_fs(output) or Path("results") / f"{conf.name}.h5", (".h5", ".hdf5"), inputs=inputs)
    if plot:
        check_output(out_path.with_suffix(".png"), (".png",), inputs=inputs, what="--plot")
    # the trajectory streams into the result's temporary file chunk by chunk (memory stays bounded by a
    # chunk and the classification's window); renamed into place only when the run and the file are done
    t_end = conf.simulation.t_end
    with _shown(progress, "simulate", t_end,
                lambda bar: lambda t: bar.update(min(t, t_end), text=f"t = {t:.4g} s")) as report, \
            results.SimulationWriter(out_path, conf, _command("simulate", command)) as sink:
        run = experiment.run(conf, progress=report, sink=sink)
        path = sink.finish(run.trajectory, run.summary)
    payload = run.as_json(str(path))
    if plot:  # drawn from the written file (every row), not from the run's kept window
        from . import plots

        payload["figure"] = str(plots.plot(path, "joints" if conf.plant.arm else "states",
                                           path.with_suffix(".png")).output)
    return SimulationResult._of(payload, config=conf, experiment=run)


# ------------------------------------------------------------------ analyses


def equilibrium_set(cfg: ConfigLike = None, values: Values = None, *, output: PathLike | None = None,
                    command: str | None = None) -> EquilibriumSetResult:
    """The equilibria of the non-smooth loop (5.8)-(5.10): every interval of xh at rest, x1 from (5.9)
    (``fricobs equilibrium-set``). An arm: its rest set (docs/arms.md, 'Rest sets of an arm'), written to
    ``output`` (HDF5) if given; the one-link set writes no file."""
    from .analysis import equilibria

    conf = load(cfg, values)
    if conf.plant.arm:
        return _arm_equilibrium_set(cfg, conf, output, command)
    res = equilibria.equilibrium_set(conf)
    return EquilibriumSetResult._of(res.as_dict(), config=conf, analysis=res)


def _arm_equilibrium_set(cfg: ConfigLike, conf: Config, output: PathLike | None,
                         command: str | None) -> EquilibriumSetResult:
    """``equilibrium-set`` of an arm: the analysis, and its file with ``output``."""
    from .analysis import arm_equilibrium

    out_path = None
    if output is not None:
        from ._files import check_output

        out_path = check_output(cast("str | Path", output), (".h5", ".hdf5"), inputs=_inputs(cfg, conf))
    res = arm_equilibrium.equilibrium_set(conf)
    if out_path is not None:
        from . import results

        res.output = str(results.write_groups(out_path, conf, "rest_set", *_rest_set_groups(res),
                                              _command("equilibrium_set", command)))
    return EquilibriumSetResult._of(res.as_dict(), config=conf, analysis=res)


def _rest_set_groups(res) -> tuple[dict, dict]:
    """The groups and attributes of an arm's rest-set file (docs/hdf5.md)."""
    import numpy as np

    names = list(res.q_ref)
    n = len(names)
    extremes = {"joint": np.array(names, dtype=object)}
    for key in ("q_ref", "error_min", "error_max", "x1_min", "x1_max", "xh_min", "xh_max"):
        extremes[key] = np.array([getattr(res, key)[j] for j in names])
    for side in ("min", "max"):
        for key in ("x1", "xh", "branch"):
            extremes[f"{key}_at_{side}"] = np.array([res.extreme_states[j][side][key] for j in names]).reshape(n, n)
    groups = {"extremes": extremes,
              "rest_points": {"x1": np.array([[p[j] for j in names] for p in res.rest_points])}}
    attrs = {"extremes": {"empty": res.empty, "worst_joint": res.worst_joint, "worst_error": res.worst_error,
                          "contains_set_point": res.contains_set_point, "set_point_margin": res.set_point_margin,
                          "gravity": res.gravity, "unique_rest_point": res.unique_rest_point, "note": res.note},
             "rest_points": {}}
    if res.arrays is not None:
        groups["map"] = {k: np.asarray(v) for k, v in res.arrays.items()}
        attrs["map"] = {"joints": names, "fraction": res.map["fraction"]}
    return groups, attrs


def _parse_map_axis(text: str) -> tuple[str, tuple[float, float, int]]:
    key, sep, spec = text.partition("=")
    parts = spec.split(":")
    if not sep or len(parts) != 3:
        raise UserError(f"--map {text!r}: expected dotted.key=start:stop:num, e.g. observer.L=10:200:96")
    try:
        start, stop, num = float(parts[0]), float(parts[1]), int(parts[2])
    except ValueError:
        raise UserError(f"--map {text!r}: start and stop must be numbers and num an integer") from None
    if not (math.isfinite(start) and math.isfinite(stop)):
        raise UserError(f"--map {text!r}: start and stop must be finite numbers")
    if not 2 <= num <= MAX_MAP_AXIS:
        raise UserError(f"--map {text!r}: num must be between 2 and {MAX_MAP_AXIS}")
    return key.strip(), (start, stop, num)


def gain_map(cfg: ConfigLike = None, values: Values = None, *,
             axes: Sequence[str | tuple[str, float, float, int]], output: PathLike | None = None,
             command: str | None = None) -> GainMapResult:
    """max |x1*| of the equilibrium set over two gains (figure 5.6; ``fricobs equilibrium-set --map``).

    ``axes``: two axes, ``"observer.L=10:200:48"`` or ``("observer.L", 10, 200, 48)`` (2 to 4096 points,
    two different keys). Writes ``output`` (default ``results/<config name>-gain-map.h5``) and its figure.
    """
    from . import results
    from ._files import check_output
    from .analysis import gain_map as gain_map_mod

    conf = load(cfg, values)
    if conf.plant.arm:
        raise UserError(f"{conf.source}: plant.kind: equilibrium-set --map (the gain map of figure 5.6) covers the "
                        "one-link loop (plant.kind: link) only; for an arm, equilibrium-set without --map gives its "
                        "rest set (for two joints with its map in the plane of the position errors)")
    if len(axes) != 2:
        raise UserError("--map: give exactly two axes, e.g. --map observer.L=10:200:96 --map controller.n1=0.05:1:96")
    parsed = [_parse_map_axis(a if isinstance(a, str) else f"{a[0]}={a[1]}:{a[2]}:{a[3]}") for a in axes]
    if parsed[0][0] == parsed[1][0]:
        raise UserError(f"--map: the two axes must be different keys, got {parsed[0][0]} twice")
    out_path = check_output(_fs(output) or Path("results") / f"{conf.name}-gain-map.h5", (".h5", ".hdf5"),
                            inputs=_inputs(cfg, conf))
    grid = gain_map_mod.compute(conf, parsed)
    path = results.write_gain_map(out_path, conf, grid.axes, grid.x1_max, grid.extra, _command("gain_map", command))
    figure = _figure(path, "gain_map")
    payload = {"output": str(path), "figure": figure, "axes": {k: list(map(float, v)) for k, v in grid.axes},
               "x1_max_max": float(grid.x1_max.max()), "x1_max_min": float(grid.x1_max.min()),
               "wall_s": grid.wall_s}
    return GainMapResult._of(payload, config=conf)


NOT_LINEARIZED = ("the loop's friction or compensation is discontinuous at zero velocity (only a smooth loop is "
                  "linearised: friction.model: smooth, or lugre with compensation.law: smooth); simulate or sweep it "
                  "instead")
NONSMOOTH_ORIGIN = ("non-smooth friction: the origin cannot be linearized (the vector field is discontinuous at "
                    "x2 = 0); the equilibrium set (5.8)-(5.10) is reported instead")


def stability(cfg: ConfigLike = None, values: Values = None) -> StabilityResult:
    """The smooth loop's Jacobian at the origin (5.2), eigenvalues, Routh test (5.3)-(5.5) and Hopf value r_b
    (5.6) (``fricobs stability``). Non-smooth friction: ``linearizable`` is False, ``message`` says why and
    the thesis's loop reports its equilibrium set instead. An arm: its set point's linearisation."""
    from .analysis.stability import smooth_loop
    from .model.assemble import is_thesis_loop

    conf = load(cfg, values)
    if conf.plant.arm:
        from .analysis.arm_stability import stability as arm_stability

        res = arm_stability(conf)
        return StabilityResult._of({"linearizable": True, **res.as_dict()}, config=conf, analysis=res)
    empty: dict[str, Any] = {"eigenvalues": [], "stable": None, "routh": None, "r_hopf": None, "omega_hopf": None,
             "lambda3_hopf": None}
    if not is_thesis_loop(conf) and not smooth_loop(conf):
        return StabilityResult._of({"linearizable": False, "message": NOT_LINEARIZED, **empty}, config=conf,
                                   analysis=None)
    if conf.friction.model != "smooth" and is_thesis_loop(conf):
        from .analysis import equilibria

        res = equilibria.equilibrium_set(conf)
        payload = {"linearizable": False, "message": NONSMOOTH_ORIGIN, **empty, "equilibrium_set": res.as_dict()}
        return StabilityResult._of(payload, config=conf, analysis=res)
    from .analysis.stability import stability as compute

    try:
        res = compute(conf)
    except ValueError as exc:
        raise UserError(f"{conf.source}: friction: {exc}") from None
    return StabilityResult._of({"linearizable": True, **res.as_dict()}, config=conf, analysis=res)


def lyapunov_regions(cfg: ConfigLike = None, values: Values = None, *, L: str | Sequence[float] = LYAPUNOV_GAINS,
                     range: float = 0.3, points: int = 301, output: PathLike | None = None,
                     command: str | None = None) -> LyapunovRegionsResult:
    """Where dV/dt > 0 for V = e^2/2 ((3.8), (4.21)) over the (x2, xh) plane per observer gain (figures 3.2,
    4.5; ``fricobs lyapunov-regions``). ``L``: the gains (``"35,73.5"`` or a list), ``range``: the grid's half
    width in rad/s, ``points`` per axis (11 to 4001). Writes ``output`` (default
    ``results/<config name>-lyapunov.h5``) and its figure."""
    from . import results
    from ._files import check_output
    from .analysis.lyapunov import regions

    gains = L if isinstance(L, str) else ",".join(str(v) for v in L)
    half_width = range
    conf = load(cfg, values, one_link="lyapunov-regions")
    try:
        L_values = [float(x) for x in gains.split(",") if x.strip()]
    except ValueError:
        raise UserError(f"--L {gains!r}: expected comma-separated numbers, e.g. --L 35,73.5") from None
    if not L_values or any(not (math.isfinite(v) and v > 0) for v in L_values):
        raise UserError(f"--L {gains!r}: expected positive, finite observer gains")
    if not (math.isfinite(half_width) and half_width > 0):
        raise UserError(f"--range {half_width}: expected a positive, finite half width in rad/s")
    if not 11 <= points <= 4001:
        raise UserError(f"--points {points}: expected 11 to 4001 grid points per axis")
    out_path = check_output(_fs(output) or Path("results") / f"{conf.name}-lyapunov.h5", (".h5", ".hdf5"),
                            inputs=_inputs(cfg, conf))
    res = regions(conf, L_values, half_width, points)
    extra = {"L_empty_grid": res.L_empty_grid, "L_empty_analytic": res.L_empty_analytic, "bound": res.bound,
             "positive_fraction": res.positive_area.tolist(), "model": conf.friction.label}
    path = results.write_lyapunov_regions(out_path, conf, res.x2, res.xh, res.L, res.vdot, extra,
                                          _command("lyapunov_regions", command))
    figure = _figure(path, "lyapunov")
    payload = {"output": str(path), "figure": figure, "L": res.L.tolist(),
               "positive_fraction": res.positive_area.tolist(), "L_empty_grid": res.L_empty_grid,
               "L_empty_analytic": res.L_empty_analytic, "bound": res.bound}
    return LyapunovRegionsResult._of(payload, config=conf, analysis=res)


# ------------------------------------------------------------------ continuation


def _parse_range(text: str | tuple[float, float] | None) -> tuple[float, float] | None:
    if text is None:
        return None
    if not isinstance(text, str):
        text = f"{text[0]}:{text[1]}"
    lo, sep, hi = text.partition(":")
    try:
        bounds = (float(lo), float(hi))
    except ValueError:
        raise UserError(f"--range {text!r}: expected LO:HI, e.g. --range 0.99:1.06") from None
    if not sep or not bounds[0] < bounds[1]:
        raise UserError(f"--range {text!r}: expected LO:HI with LO < HI")
    return bounds


def continue_branch(cfg: ConfigLike = None, values: Values = None, *, param: str = "compensation.r",
                    start: str = "hopf", max_points: int = 150, range: str | tuple[float, float] | None = None,
                    intervals: int = 64, orbit_stride: int = 5, shooting: bool = True, plot: bool = False,
                    output: PathLike | None = None, progress: Callable[[int, float, int], None] | bool | None = None,
                    command: str | None = None) -> BranchResult:
    """A branch of limit cycles (thesis section 5.1; ``fricobs continue``), written to ``output`` (default
    ``results/<config name>-branch.h5``); ``plot``: its ``branch`` figure beside it too (``figure``; else None).

    Options as the command's: ``param`` (``compensation.r``, ``observer.L``, ``controller.n2``,
    ``friction.eps``), ``start`` (``--from``: ``hopf`` or ``simulation``), ``max_points`` (at least 3),
    ``range`` (``"LO:HI"`` or ``(lo, hi)``), ``intervals`` (at least 8), ``orbit_stride`` (at least 1),
    ``shooting``. ``progress(points, value, total)`` is called per branch point (``total``: ``max_points``,
    or 40 for a non-smooth branch); ``progress=True`` shows a bar. See :func:`fold_curve` for ``--fold-curve``.
    """
    from ._files import check_output
    from .analysis.continuation import driver

    driver.check_parameter(param)
    if start not in driver.STARTS:
        raise UserError(f"--from {start!r}: expected one of {', '.join(driver.STARTS)}")
    if max_points < 3 or intervals < 8 or orbit_stride < 1:
        raise UserError("--max-points must be at least 3, --intervals at least 8, --orbit-stride at least 1")
    conf = load(cfg, values)
    if conf.plant.arm and conf.friction.model != "smooth":
        raise UserError(f"{conf.source}: friction.model: continue follows an arm's cycles by collocation, which needs "
                        "the smooth friction model (3.1) (friction.model: smooth and eps)")
    out_path = check_output(_fs(output) or Path("results") / f"{conf.name}-branch.h5", (".h5", ".hdf5"),
                            inputs=_inputs(cfg, conf))
    if plot:
        check_output(out_path.with_suffix(".png"), (".png",), inputs=_inputs(cfg, conf), what="--plot")

    nonsmooth_loop = conf.friction.model == "nonsmooth"
    if nonsmooth_loop and param != "compensation.r":
        raise UserError(f"--param {param}: the non-smooth branch is followed in compensation.r only")
    bounds = None if nonsmooth_loop else _parse_range(range)
    with _shown(progress, "continue", NONSMOOTH_BRANCH_POINTS if nonsmooth_loop else max_points,
                lambda bar: lambda points, value, total: bar.update(points, total, f"{param} = {value:.9g}")) as report:
        return _continue(conf, param, start, max_points, bounds, intervals, orbit_stride, shooting, out_path, report,
                         command, plot)


def _continue(conf, param, start, max_points, bounds, intervals, orbit_stride, shooting, out_path, progress,
              command, plot: bool = False) -> BranchResult:
    from . import results
    from .analysis.continuation import branch as B
    from .analysis.continuation import driver

    def reporting(total: int):
        return None if progress is None else (lambda points, value: progress(points, value, total))

    res: BranchAnalysis | NonsmoothResult
    if conf.friction.model == "nonsmooth":
        # figures 5.9, 5.10: the stable cycles for r > 1 by shooting (no smooth field to collocate)
        from .analysis.continuation import nonsmooth

        r0 = conf.compensation.r if conf.compensation.r > 1.0 else 1.05
        res = nonsmooth.run(conf, r_start=r0, progress=reporting(NONSMOOTH_BRANCH_POINTS))
    else:
        settings = driver.default_stop(param, start, B.Settings(max_points=max_points, bounds=bounds,
                                                                intervals=intervals), arm=conf.plant.arm)
        res = driver.run(conf, param, start, settings, confirm=shooting, progress=reporting(max_points))
    groups, attrs = res.tables(orbit_stride)
    path = results.write_branch(out_path, conf, groups, attrs, _command("continue_branch", command))
    payload = {**res.summary(str(path)), "figure": _figure(path, "branch") if plot else None}
    return BranchResult._of(payload, config=conf, analysis=res)


def fold_curve(cfg: ConfigLike = None, values: Values = None, *, second: str,
               range: str | tuple[float, float] | None = None, steps: int = 8,
               output: PathLike | None = None, command: str | None = None) -> FoldCurveResult:
    """The fold of cycles r_Fold and the Hopf value r_b against a second parameter ``second`` (``observer.L``,
    ``controller.n2`` or ``friction.eps``) from the config's value to both ends of ``range`` (default +/- 20 %)
    in ``steps`` steps a side (``fricobs continue --fold-curve KEY``). Writes ``output`` (default
    ``results/<config name>-fold-curve.h5``) and its figure; a branch without a fold raises RunError."""
    return _fold_curve(cfg, values, second, "compensation.r", "hopf", range, steps, output, command)


def _fold_curve(cfg, values, second, param, start, range_, steps, output, command) -> FoldCurveResult:
    from . import results
    from ._files import check_output
    from .analysis.continuation import driver
    from .analysis.continuation import fold_curve as FC
    from .analysis.stability import smooth_loop

    driver.check_parameter(param)
    if not FC.known_second(second):
        raise UserError(f"--fold-curve {second!r}: expected one of {', '.join(FC.SECOND)} (an arm: also "
                        "<section>.joints.<name>.<key> of one of them, e.g. observer.joints.elbow.L)")
    if param != "compensation.r" or start != "hopf":
        raise UserError("--fold-curve follows the fold in compensation.r from the Hopf point: leave out --param "
                        "and --from")
    if steps < 1:
        raise UserError("--fold-steps must be at least 1")
    conf = load(cfg, values)
    if not smooth_loop(conf):
        raise UserError(f"{conf.source}: friction.model: the fold curve needs a smooth loop: the smooth friction "
                        "model (3.1) (friction.model: smooth and eps), or LuGre with compensation.law: smooth")
    bounds = _parse_range(range_)
    out_path = check_output(_fs(output) or Path("results") / f"{conf.name}-fold-curve.h5", (".h5", ".hdf5"),
                            inputs=_inputs(cfg, conf))
    try:
        curve = FC.follow(conf, second, bounds, steps)
    except ValueError as exc:
        shown = range_ if range_ is None or isinstance(range_, str) else f"{range_[0]}:{range_[1]}"
        raise UserError(f"--range {shown}: {exc}") from None
    except FC.FoldNotFound as exc:
        raise RunError(str(exc)) from None
    groups, attrs = curve.tables()
    path = results.write_fold_curve(out_path, conf, groups, attrs, _command("fold_curve", command))
    payload = {**curve.summary(str(path)), "figure": _figure(path, "fold_curve")}
    return FoldCurveResult._of(payload, config=conf, analysis=curve)


# ------------------------------------------------------------------ sweeps

DRY_RUN_SHOWN = 5
"""The points a dry run lists (``first``)."""

AxesArg = Sequence[str] | Mapping[str, Any]
"""Sweep axes: ``["compensation.r=0.9,1.0"]`` (``--axis``) or ``{"compensation.r": [0.9, 1.0]}`` (as in the
``sweep: axes:`` section; a string value is read as ``--axis`` reads it)."""


def _axes(axes: AxesArg, base: Config) -> list:
    """:class:`fricobs.sweep.spec.Axis` objects of ``axes``: ``--axis`` texts, or a mapping read as the
    ``sweep: axes:`` section reads it (a string value as ``--axis`` reads it)."""
    from . import config as config_mod
    from .sweep import spec as spec_mod

    if not isinstance(axes, Mapping):
        if isinstance(axes, str):
            axes = [axes]
        return [spec_mod.parse_axis_option(a) for a in axes]
    found = []
    for key, value in axes.items():
        if isinstance(value, str):
            found.append(spec_mod.parse_axis_option(f"{key}={value}"))
        else:
            section = config_mod.Section("sweep", {"axes": {key: _plain(value)}}, "axes=", {}, set())
            found += spec_mod.parse(section, base).axes
    return found


@overload
def sweep(cfg: ConfigLike = ..., values: Values = ..., *, axes: AxesArg = ..., spec: Mapping | None = ...,
          zip: bool = ..., tail: float | None = ..., output: PathLike | None = ..., workers: int | None = ...,
          scheduler: str | None = ..., resume: bool = ..., fresh: bool = ..., junit: PathLike | None = ...,
          dry_run: Literal[False] = ..., progress: Callable[[int, int], None] | bool | None = ...,
          notify: Callable[[str], None] | None = ..., command: str | None = ...) -> SweepResult: ...


@overload
def sweep(cfg: ConfigLike = ..., values: Values = ..., *, axes: AxesArg = ..., spec: Mapping | None = ...,
          zip: bool = ..., tail: float | None = ..., output: PathLike | None = ..., workers: int | None = ...,
          scheduler: str | None = ..., resume: bool = ..., fresh: bool = ..., junit: PathLike | None = ...,
          dry_run: Literal[True], progress: Callable[[int, int], None] | bool | None = ...,
          notify: Callable[[str], None] | None = ..., command: str | None = ...) -> SweepPlan: ...


def sweep(cfg: ConfigLike = None, values: Values = None, *, axes: AxesArg = (), spec: Mapping | None = None,
          zip: bool = False, tail: float | None = None, output: PathLike | None = None,
          workers: int | None = None, scheduler: str | None = None, resume: bool = False, fresh: bool = False,
          junit: PathLike | None = None, dry_run: bool = False,
          progress: Callable[[int, int], None] | bool | None = None,
          notify: Callable[[str], None] | None = None, command: str | None = None) -> SweepResult | SweepPlan:
    """A family of experiments (``fricobs sweep``): the config's ``sweep:`` section (or ``spec``, a section as a
    mapping) and/or ``axes``, which replace equal keys. Writes ``output`` (default
    ``results/<config name>-sweep.h5``), ``OUT.csv`` and ``OUT.md`` beside it, and checks ``sweep.expect``.

    ``zip``: pair the axes; ``tail``: seconds for the steady-state metrics; ``workers`` (default all cores, 1
    in-process), ``scheduler`` (``tcp://HOST:PORT`` or ``local``: Dask), ``resume`` / ``fresh`` (an unfinished
    sweep's journal), ``junit`` (a JUnit XML report). ``progress(done, total)`` is called as points finish
    (``progress=True``: a bar),
    ``notify(message)`` with what the command prints on stderr. ``dry_run``: validate and return a
    :class:`SweepPlan`, run nothing. Failed points and violated expectations are in the result
    (``exit_code``, ``problems``); Ctrl-C (and SIGTERM) raises :class:`fricobs.sweep.runner.Interrupted`
    with the journal intact (``resume=True`` finishes it).
    """
    from ._files import check_output
    from .sweep import expect, runner
    from .sweep import junit as junit_mod
    from .sweep import spec as spec_mod

    if resume and fresh:
        raise UserError("--resume and --fresh exclude each other")
    base, section = _load_sweep(cfg, values, spec)
    extra = _axes(axes, base)
    sp = spec_mod.parse(section, base, extra, zip_=True if zip else None, tail=tail)
    spec_mod.validate(base, sp)
    out_path = Path(output) if output is not None else Path("results") / f"{base.name}-sweep.h5"
    if out_path.suffix not in (".h5", ".hdf5"):
        raise UserError(f"-o {out_path}: expected an .h5 file name")
    junit_path = Path(junit) if junit is not None else None
    if junit_path is not None:
        check_output(junit_path, (".xml",), inputs=(*_inputs(cfg, base), out_path), what="--junit")
    if dry_run:
        points = sp.points(base)
        first = [{"index": i, **p} for i, p in enumerate(points[:DRY_RUN_SHOWN])]
        payload = {"output": str(out_path), "points": len(points), "axes": sp.keys,
                   "initial_conditions": len(sp.ics(base)), "first": first}
        return SweepPlan._of(payload, config=base, spec=sp)
    command_line = _command("sweep", command)
    csv_path, md_path = out_path.with_suffix(".csv"), out_path.with_suffix(".md")
    checked: list = []  # the expectations' outcomes, one per rule

    def consolidate(table):
        from . import results

        checked[:] = expect.check(sp.expect, table.data, table.axes, len(table.states))
        results.write_sweep(out_path, base, table.columns, table.arrays(), table.wall_s, table.file_attrs(sp, base),
                            command_line)
        table.write_csv(csv_path)
        table.write_markdown(md_path, f"fricobs sweep: {out_path.name} ({base.name}, {len(table)} points)",
                             checked if sp.expect else None)
        if junit_path is not None:
            failed = [(table.data["index"][i], table.data["message"][i]) for i, s in enumerate(table.data["status"])
                      if s == "failed"]
            cases = junit_mod.expectation_cases(checked, f"fricobs.sweep.{base.name}", failed)
            junit_mod.write(junit_path, f"fricobs sweep {out_path.name}", cases, sum(table.wall_s))

    with _sigterm_as_interrupt(), _shown(progress, "sweep", None,
                                         lambda bar: lambda done, total: bar.update(done, total)) as report:
        outcome = runner.run(base, sp, out_path, workers=workers, scheduler=scheduler, resume=resume, fresh=fresh,
                             progress=report, notify=notify, consolidate=consolidate)
    payload = {**outcome.as_json(), "csv": str(csv_path), "markdown": str(md_path)}
    if sp.expect:
        payload["expectations"] = expect.summary(checked)
    if junit_path is not None:
        payload["junit"] = str(junit_path)
    return SweepResult._of(payload, config=base, spec=sp, table=outcome.table, checked=list(checked))


# ------------------------------------------------------------------ identification and design


def _fitted(base: Config, ident: Any, source: str, command: str) -> tuple[Config, str]:
    """``(config, YAML text)``: the base config with the fitted friction sets, validated (a UserError rather
    than a config that simulate would refuse)."""
    import yaml

    from . import config as config_mod

    data = base.resolved()
    fr = {k: v for k, v in data["friction"].items() if k not in ("Fs", "Fc", "vs", "b", "beta", "positive",
                                                                  "negative")}
    fr.update(ident.friction_sets())
    data["friction"] = fr
    if base.observer.b is None:
        data["observer"].pop("b", None)  # the observer takes the mean b of the fitted sides
    text = (f"# written by {command}\n# friction fitted from {ident.source['steady']}"
            + (f" and {ident.source['breakaway']}" if ident.source["breakaway"] else "") + "\n"
            + yaml.safe_dump(data, sort_keys=False, default_flow_style=None))
    return config_mod.loads(text, source), text


def _curve_groups(ident: Any) -> tuple[dict, dict]:
    """Datasets and attributes of an identification result file (data and fitted curve per side)."""
    import numpy as np

    groups, attrs = {}, {}
    for s in ident.sides:
        lo, hi = s.velocity_range
        v = np.geomspace(max(lo / 3.0, 1e-6), hi * 1.2, 400)
        groups[s.side] = {"velocity": s.data_velocity, "torque": s.data_torque, "curve_velocity": v,
                          "curve_torque": s.curve(v)}
        attrs[s.side] = {**{k: s.values[k] for k in s.values}, **{f"{k}_error": s.errors[k] for k in s.errors},
                         "rms_residual": s.rms_residual, "warnings": s.warnings, "fitted": s.fitted}
    return groups, attrs


def _write_text(path: Path, text: str) -> Path:
    from ._files import atomic_path

    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return path


def identify(cfg: ConfigLike = None, values: Values = None, *, steady: PathLike | None = None,
             breakaway: PathLike | None = None, beta: float | None = None, side: str = "both",
             output: PathLike | None = None, plot: bool = False, command: str | None = None) -> IdentifyResult:
    """Fit the Stribeck curve (2.2) plus viscous friction per side to constant-velocity experiments (``steady``:
    a CSV with columns ``velocity``, ``torque``), Fs from break-away ramps (``breakaway``: ``direction``,
    ``torque``) when given (Table 2.1, section 2.4; ``fricobs identify``). ``beta``: fix the shape instead of
    fitting it; ``side``: ``both``, ``positive`` or ``negative``; ``output``: write ``cfg`` (or the packaged
    default) with the fitted friction as YAML; ``plot``: figures 2.3/2.4 (an .h5 of the fit and a .png
    beside ``output``, else in ``results/``). Bad data raises UserError naming file, line and column."""
    from ._files import check_output
    from .identify import data, fit

    if steady is None:
        raise UserError("identify: give --steady FILE.csv (constant-velocity experiments), or --virtual CFG -o DIR")
    steady = Path(steady)
    breakaway = Path(breakaway) if breakaway is not None else None
    output = Path(output) if output is not None else None
    if side not in ("both", "positive", "negative"):
        raise UserError(f"--side {side!r}: expected both, positive or negative")
    cfg_input = None if _is_config(cfg) else cfg
    if output is not None:
        check_output(output, (".yaml", ".yml"), inputs=(cfg_input, steady, breakaway))
    h5 = None
    if plot:
        h5 = output.with_suffix(".h5") if output is not None else Path("results") / f"{steady.stem}-identify.h5"
        check_output(h5, (".h5",), inputs=(steady, breakaway), what="--plot")
    base = load(cfg, values) if output is not None or cfg is not None else None
    st = data.read_steady(steady)
    ba = data.read_breakaway(breakaway) if breakaway is not None else None
    sides = fit.SIDES if side == "both" else (side,)
    ident = fit.identify(st, ba, beta=beta, sides=sides)
    payload = ident.as_dict()
    command_line = _command("identify", command)
    fitted, text = _fitted(base or load(None, None), ident, str(output or "<fitted>"), command_line)
    if output is not None:
        payload["output"] = str(_write_text(output, text))
    if plot:
        from . import plots, results

        assert h5 is not None  # set above whenever plot is
        groups, attrs = _curve_groups(ident)
        attrs["fit"] = {"rms_residual": ident.rms_residual, "average": ident.average(), **ident.source}
        groups["fit"] = {}
        results.write_groups(h5, fitted, "identification", groups, attrs, command_line)
        payload["result"] = str(h5)
        payload["figure"] = str(plots.plot(h5, kind="friction_fit").output)
    return IdentifyResult._of(payload, config=fitted, yaml=text, analysis=ident)


def identify_virtual(cfg: ConfigLike = None, values: Values = None, *, output: PathLike,
                     quick: bool = False) -> VirtualExperimentsResult:
    """Run the identification experiments of section 2.4 on ``cfg``'s model (non-smooth friction) and write
    ``output/steady.csv`` and ``output/breakaway.csv`` (``fricobs identify --virtual CFG -o DIR``; ``quick``:
    6 velocities per side and 4 ramp positions instead of 16 and 16)."""
    import numpy as np

    from .identify import data, virtual

    if output is None:
        raise UserError("--virtual: give -o DIR, the folder for steady.csv and breakaway.csv")
    output = Path(output)
    if output.suffix:
        raise UserError(f"-o {output}: with --virtual, expected a folder name (steady.csv and breakaway.csv go in it)")
    if output.exists() and not output.is_dir():
        raise UserError(f"-o {output}: is a file, expected a folder")
    conf = load(cfg, values, one_link="identify --virtual")
    if conf.friction.model != "nonsmooth":
        raise UserError(f"{conf.source}: friction.model: the virtual experiments run the non-smooth friction model "
                        "(stick until the static level); expected model: nonsmooth")
    refs = virtual.velocities(6) if quick else None
    ex = virtual.run(conf, refs=refs, positions=4 if quick else virtual.POSITIONS)
    if np.any(~np.isfinite(ex.breakaway)):
        raise RunError("a break-away ramp ended without the link moving")
    output.mkdir(parents=True, exist_ok=True)
    how = (f"virtual experiments (fricobs identify --virtual) on {conf.source}: rate {ex.settings['rate']:g} Hz, "
           f"quantization {ex.settings['quantization']:g} rad, noise {ex.settings['noise']:g} rad")
    steady = data.write_csv(output / "steady.csv", ("velocity", "torque", "samples"),
                            [ex.velocity, ex.torque, ex.samples], how + "\nmean computed torque over one revolution")
    ramps = data.write_csv(output / "breakaway.csv", ("direction", "torque", "resolution"),
                           [ex.direction, ex.breakaway, ex.resolution],
                           how + f"\ntorque ramps at {virtual.RAMP_RATE} Nm/s until the link moves")
    payload = {"steady": str(steady), "breakaway": str(ramps), "velocities": len(ex.velocity),
               "ramps": len(ex.breakaway), "settings": ex.settings}
    return VirtualExperimentsResult._of(payload, config=conf)


def design(cfg: ConfigLike = None, values: Values = None, *, drift: float = 0.1, axes: AxesArg = (),
           verify: int = 0, seed: int = 0, workers: int | None = None, scheduler: str | None = None,
           resume: bool = False, sampled: bool = False, output: PathLike | None = None,
           progress: Callable[[int, int], None] | bool | None = None, command: str | None = None) -> DesignResult:
    """A robust choice of L, n1, n2, r when the friction levels may differ from the config's by a factor in
    [1 - drift, 1 + drift] (``fricobs design``): per grid point (``axes`` as in :func:`sweep`, keys
    ``observer.L``, ``controller.n1``, ``controller.n2``, ``compensation.r``; defaults around the config) the
    worst-case L_c, possible limit cycles and the worst-case error bound (5.10). Writes ``output`` (default
    ``results/<config name>-design.h5``) and the chart beside it. ``verify``: simulate the recommendation at
    that many drifted friction levels (seeded by ``seed``): a sweep (``OUTPUT-verify.h5``, journalled) on
    ``workers`` processes or a Dask ``scheduler`` as :func:`sweep` runs, reporting to ``progress(done, total)``
    (or True: a bar); ``resume`` finishes an interrupted verification from its journal. The verification runs
    the continuous loop the design analyses; ``sampled``: the digital loop of the config's ``sampling:``
    section instead (without ``sampled`` that section is left out). No recommendation or a failed
    verification: ``exit_code`` 1 and ``problems``; Ctrl-C during the verification raises
    :class:`VerificationInterrupted`."""
    from . import plots, results
    from ._files import check_output
    from .analysis import design as dz

    conf = load(cfg, values, one_link="design")
    dz.check_drift(drift)
    if verify < 0:
        raise UserError(f"--verify {verify}: expected a number of friction levels >= 0")
    if (sampled or resume or scheduler) and not verify:
        given = [f for f, on in (("--sampled", sampled), ("--resume", resume), ("--scheduler", scheduler)) if on]
        raise UserError(f"{', '.join(given)}: settings of the verification; add --verify N")
    if sampled and conf.sampling is None:
        raise UserError(f"{conf.source}: --sampled: the config has no sampling: section to verify on (add one, "
                        "e.g. sampling: {rate: 1000}, or leave out --sampled)")
    grid_axes = [(a.key, a.values) for a in _axes(axes, conf)]
    dz.check_axes(grid_axes)
    out_path = check_output(_fs(output) or Path("results") / f"{conf.name}-design.h5", (".h5", ".hdf5"),
                            inputs=_inputs(cfg, conf))
    res = dz.design(conf, drift, grid_axes)
    keys = [k for k, _ in res.axes]
    grid = {f"axis{i}": v for i, (_, v) in enumerate(res.axes)}
    grid.update({"error": res.error, "error_nominal": res.error_nominal,
                 "limit_cycle_possible": res.limit_cycle_possible,
                 "observer_unstable_possible": res.observer_unstable_possible})
    summary = res.as_dict()
    attrs = {"grid": {"keys": keys, **{k: v for k, v in summary.items() if k != "axes"}}}
    command_line = _command("design", command)
    path = results.write_groups(out_path, conf, "design", {"grid": grid}, attrs, command_line)
    payload = {"output": str(path), **summary}
    if res.recommended is not None:
        payload["figure"] = str(plots.plot(path, kind="design").output)
    if verify and res.recommended is not None:
        payload["verification"] = _verify(conf, res, verify, seed, out_path, progress, command_line,
                                          workers=workers, scheduler=scheduler, resume=resume, sampled=sampled)
    return DesignResult._of(payload, config=conf, analysis=res)


def _verify(conf, res, n: int, seed: int, out_path: Path, progress, command_line: str, *, workers, scheduler,
            resume: bool, sampled: bool) -> dict:
    from . import config as config_mod
    from . import results
    from .analysis import design as dz
    from .sweep import runner
    from .sweep import spec as spec_mod

    rec = res.recommended
    base = dz.verification_config(conf, rec)
    if not sampled and base.sampling is not None:  # the continuous loop, as the design analyses it
        base = config_mod.override(base, {"sampling": None})
    levels = dz.diagonal_levels(res.drift, n, seed)
    axes, factors = dz.verify_points(conf, rec, levels)
    spec = spec_mod.Spec([spec_mod.Axis(k, v, f"--verify ({k})") for k, v in axes], zip=True,
                         initial_conditions=dz.initial_states(conf), tail=None,
                         described={"verify": n, "seed": seed, "drift": res.drift, "levels": factors})
    spec_mod.validate(base, spec)
    sweep_path = out_path.with_name(out_path.stem + "-verify.h5")

    def consolidate(table):
        results.write_sweep(sweep_path, base, table.columns, table.arrays(), table.wall_s,
                            table.file_attrs(spec, base), command_line)
        table.write_csv(sweep_path.with_suffix(".csv"))

    try:
        with _sigterm_as_interrupt(), _shown(progress, "design: verify", None,
                                             lambda bar: lambda done, total: bar.update(done, total)) as report:
            outcome = runner.run(base, spec, sweep_path, workers=workers, scheduler=scheduler, resume=resume,
                                 fresh=not resume, progress=report, consolidate=consolidate)
    except runner.Interrupted as exc:  # the design file is written; the verification is not
        raise VerificationInterrupted(exc.outcome, out_path) from None
    ver = dz.check_table(conf, rec, factors, outcome.table)
    return {"output": str(sweep_path), "csv": str(sweep_path.with_suffix(".csv")), **ver.as_dict(),
            "levels": len(factors), "initial_states": len(spec.ics(base)), "resumed": outcome.resumed,
            "loop": "sampled" if base.sampling is not None else "continuous", "wall_s": outcome.wall_s}


# ------------------------------------------------------------------ comparison and the thesis


def compare(a: PathLike, b: PathLike, *, rtol: float | None = None, atol: float | None = None,
            allow_missing: bool = False, junit: PathLike | None = None) -> CompareResult:
    """Two sweep outputs (``.h5`` or ``.csv``) point by point (``fricobs compare A B``): classification changes,
    metric differences beyond ``rtol`` (default 1e-6) / ``atol`` (default 1e-9), points of one sweep only
    (which do not make them differ with ``allow_missing``); ``junit``: a JUnit XML report."""
    from ._files import check_output
    from .sweep import compare as compare_mod
    from .sweep import junit as junit_mod

    rtol = compare_mod.RTOL if rtol is None else rtol
    atol = compare_mod.ATOL if atol is None else atol
    a, b = Path(a), Path(b)
    for name, value in (("--rtol", rtol), ("--atol", atol)):
        if not value >= 0 or value == float("inf"):
            raise UserError(f"{name}: expected a finite number >= 0, got {value!r}")
    junit_path = Path(junit) if junit is not None else None
    if junit_path is not None:
        check_output(junit_path, (".xml",), inputs=(a, b), what="--junit")
    result = compare_mod.compare(compare_mod.load(a), compare_mod.load(b), rtol, atol, allow_missing)
    if junit_path is not None:
        junit_mod.write(junit_path, f"fricobs compare {a.name} {b.name}",
                        junit_mod.comparison_cases(result, "fricobs.compare"))
    payload = result.as_json()
    if junit_path is not None:
        payload["junit"] = str(junit_path)
    return CompareResult._of(payload, comparison=result)


def reproduce(chapter: int, *, out: PathLike = "results", quick: bool = False, force: bool = False,
              workers: int = 1, notify: Callable[[str], None] | None = None,
              progress: Callable[[int, int], None] | bool | None = None) -> ReproduceResult:
    """One thesis chapter (2 to 6) into ``out/chapterN/``: its runs from ``configs/thesis/``, figures and
    REPORT.md (``fricobs reproduce``; ``quick``: shorter runs, ``force``: recompute cached runs, ``workers``:
    sweep processes). ``notify(message)`` is called per run with what the command prints, ``progress(done, total)``
    with the chapter's runs done (``progress=True``: a bar). Rows that are
    unexplained or failed are in ``failure`` (``exit_code`` 1), after the report is written."""
    from .thesis import chapters, runner
    from .thesis.report import failure_message

    try:
        ch = chapters.get(chapter)
    except KeyError:
        raise UserError(f"--chapter {chapter}: expected one of {', '.join(map(str, chapters.NUMBERS))}") from None
    t0 = time.perf_counter()
    say = notify or (lambda msg: None)
    say(f"chapter {chapter}: {ch.title}{' (quick)' if quick else ''}")
    total = len(ch.runs)
    with _shown(progress, f"reproduce chapter {chapter}", total,
                lambda bar: lambda done, total: bar.update(done, total)) as report:
        done = [0]

        def per_run(message: str) -> None:  # run_chapter says one line per run (run, cached or skipped)
            say(message)
            done[0] += 1
            if report is not None:
                report(min(done[0], total), total)

        if report is not None:
            report(0, total)
        res = runner.run_chapter(ch, Path(out), quick=quick, force=force, workers=workers, notify=per_run)
    data = res.as_dict()
    wall = time.perf_counter() - t0
    payload = {"chapter": chapter, "report": str(res.folder / "REPORT.md"), "counts": data["counts"],
               "rows": len(res.rows), "wall_s": wall, "cached": sum(r["cached"] for r in res.runs),
               "runs": len(res.runs)}
    return ReproduceResult._of(payload, failure=failure_message([data]), analysis=res)


def thesis_report(out: PathLike = "results") -> ThesisReportResult:
    """Assemble ``out/chapterN/`` into ``out/REPORT.md`` and a self-contained ``out/REPORT.html`` (``fricobs
    report``; UserError if no chapter has been reproduced). Unexplained or failed rows: ``failure``."""
    from .thesis import report as thesis_report_mod

    try:
        md, page, totals = thesis_report_mod.assemble(Path(out))
    except FileNotFoundError as exc:
        raise UserError(str(exc)) from None
    payload = {"markdown": str(md), "html": str(page), "counts": totals}
    failure = thesis_report_mod.failure_message(thesis_report_mod.load_chapters(Path(out)))
    return ThesisReportResult._of(payload, failure=failure)


__all__ = [
    "ARM_COMMANDS", "BranchResult", "CompareResult", "ConfigLike", "CriticalGainResult", "DesignResult",
    "EquilibriumSetResult", "FoldCurveResult", "GainMapResult", "IdentifyResult", "LyapunovRegionsResult",
    "ReproduceResult", "Result", "SimulationResult", "StabilityResult", "SweepPlan", "SweepResult",
    "ThesisReportResult", "Values", "VerificationInterrupted", "VirtualExperimentsResult", "compare",
    "continue_branch", "critical_gain", "design", "equilibrium_set", "fold_curve", "gain_map", "identify",
    "identify_virtual", "load", "lyapunov_regions", "reproduce", "simulate", "stability", "sweep", "thesis_report",
]
