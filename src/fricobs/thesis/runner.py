"""Run a chapter: its configs through the fricobs API, its figures, its checks.

Every run writes into ``OUT/chapterN/`` what the matching ``fricobs`` command writes (HDF5 with the
root attribute ``config_sha256``, the sweep's CSV and Markdown, figures as PNG). A run is skipped
when ``cache.json`` there records the same key (the resolved config, the expanded sweep spec, the
run's options and a hash of fricobs's own source) and its files exist, so a rerun only computes what
changed.
"""

from __future__ import annotations

import functools
import hashlib
import json
import time
from dataclasses import dataclass, field
from pathlib import Path

from .. import __version__, config, experiment, plots, results
from .._jit import source_hash
from ..analysis.steady_state import classify
from ..sweep import runner as sweep_runner
from ..sweep import spec as sweep_spec
from .checks import Chapter, Run, counts, evaluate

COMMAND = "fricobs reproduce"


def config_dir() -> Path:
    """``configs/thesis`` (:func:`fricobs.config.project_configs`)."""
    return config.project_configs("thesis")


@dataclass
class Loaded:
    """A run's config: the base, the expanded sweep spec (empty for a plain config), its points."""

    base: config.Config
    spec: sweep_spec.Spec
    points: list[dict]

    def config(self, i: int = 0) -> config.Config:
        return config.override(self.base, self.points[i])


def load(run: Run, quick: bool, where: Path | None = None) -> Loaded:
    """Load ``run.config`` with the run's ``--set`` overrides (and its quick ones)."""
    sets = list(run.sets) + (list(run.quick) if quick else [])
    path = (where or config_dir()) / run.config
    base, sections = config.load_with_sections(path, sets, ("sweep",))
    if sections["sweep"].data is None:  # a plain config: one point, its own x0
        spec = sweep_spec.Spec([])
    else:
        spec = sweep_spec.parse(sections["sweep"], base)
        sweep_spec.validate(base, spec)
    return Loaded(base, spec, spec.points(base))


def options(run: Run, quick: bool) -> dict:
    """The run's options, with ``options['quick']`` (a dict of replacements) merged in for ``--quick``."""
    opts = {k: v for k, v in run.options.items() if k != "quick"}
    if quick and isinstance(run.options.get("quick"), dict):
        opts.update(run.options["quick"])
    return opts


def skipped(run: Run, quick: bool) -> bool:
    """A run marked ``options={'quick': None}`` is left out of ``--quick`` (its checks say so)."""
    return quick and "quick" in run.options and run.options["quick"] is None


@functools.cache
def code_hash() -> str:
    """Hash of every source file of the installed fricobs package: results computed by other code
    (a changed integrator, classifier or check) are not reused."""
    return source_hash((".",))


def run_key(run: Run, loaded: Loaded, quick: bool = False) -> str:
    data = {"kind": run.kind, "config_yaml": loaded.base.to_yaml(), "spec": loaded.spec.canonical(loaded.base),
            "options": run.options, "code": code_hash()}
    if "quick" in run.options:  # the options differ between --quick and the full run
        data["options"] = options(run, quick)
    return hashlib.sha256(json.dumps(data, sort_keys=True, default=str).encode()).hexdigest()


@dataclass
class Sim:
    """One stored simulation with its steady state over the run's tail."""

    t: object
    x: object
    e: object
    log10_abs_e: object
    u: object
    mode: object
    cfg: config.Config
    steady: object
    path: Path
    layout: object  # the states of x (fricobs.model.layout.Layout)

    def state(self, name: str):
        """The column of state ``name`` of ``x``."""
        return self.layout.column(self.x, name)

    def final(self, name: str) -> float:
        """State ``name`` at the end of the run."""
        return self.layout.final(self.x, name)


@dataclass
class Outputs:
    """What the checks read: each run's files, configs and derived results, loaded on first use."""

    chapter: Chapter
    folder: Path
    quick: bool
    where: Path | None = None
    _loaded: dict = field(default_factory=dict)
    _memo: dict = field(default_factory=dict)

    def run(self, name: str) -> Run:
        for run in self.chapter.runs:
            if run.name == name:
                return run
        raise KeyError(f"chapter {self.chapter.number} has no run {name!r}")

    def loaded(self, name: str) -> Loaded:
        if name not in self._loaded:
            self._loaded[name] = load(self.run(name), self.quick, self.where)
        return self._loaded[name]

    def configs(self, name: str) -> list[config.Config]:
        ld = self.loaded(name)
        return [ld.config(i) for i in range(len(ld.points))]

    def cfg(self, name: str, i: int = 0) -> config.Config:
        return self.loaded(name).config(i)

    def tail(self, name: str) -> float | None:
        return self.run(name).options.get("tail", self.loaded(name).spec.tail)

    def options(self, name: str) -> dict:
        return options(self.run(name), self.quick)

    def skipped(self, name: str) -> bool:
        return skipped(self.run(name), self.quick)

    def paths(self, name: str) -> list[Path]:
        run, ld = self.run(name), self.loaded(name)
        if skipped(run, self.quick):
            return []
        if run.kind in PER_POINT and len(ld.points) > 1:
            return [self.folder / f"{name}-{i}.h5" for i in range(len(ld.points))]
        if run.kind == "analysis":
            return []
        return [self.folder / f"{name}.h5"]

    def _memoized(self, key, make):
        if key not in self._memo:
            self._memo[key] = make()
        return self._memo[key]

    def sim(self, name: str, i: int = 0) -> Sim:
        def make():
            path = self.paths(name)[i]
            group = results.read(path)["groups"]["trajectory"]
            tr, layout = group["data"], results.layout_of(group)
            cfg = self.cfg(name, i)
            steady = classify(tr["t"], tr["x"], tr["e"], tail=self.tail(name), layout=layout)
            return Sim(tr["t"], tr["x"], tr["e"], tr["log10_abs_e"], tr["u"], tr["mode"], cfg, steady, path, layout)

        return self._memoized(("sim", name, i), make)

    def samples(self, name: str, i: int = 0) -> dict:
        """The ``samples`` group of a sampled-data run: ``data`` (t, x at t_k, y, u, ...), ``attrs`` and
        ``layout`` (the states of x)."""
        def make():
            group = results.read(self.paths(name)[i])["groups"]["samples"]
            return {**group, "layout": results.layout_of(group)}

        return self._memoized(("samples", name, i), make)

    def sims(self, name: str) -> list[Sim]:
        return [self.sim(name, i) for i in range(len(self.loaded(name).points))]

    def sweep(self, name: str) -> dict:
        """The sweep table: ``data`` (one array per column), ``axes``, ``base`` and ``spec``."""

        def make():
            data = results.read(self.paths(name)[0])["groups"]["sweep"]
            ld = self.loaded(name)
            return {"data": data["data"], "axes": json.loads(data["attrs"].get("axes") or "[]"), "base": ld.base,
                    "spec": ld.spec, "tail": self.tail(name)}

        return self._memoized(("sweep", name), make)

    def attractors(self, name: str) -> list:
        """The distinct attractors of a sweep's first swept value (:func:`fricobs.thesis.measures.attractors`)."""
        from . import measures

        def make():
            path = self.folder / f"{name}.attractors.json"
            try:
                known = json.loads(path.read_text())
            except (OSError, ValueError):
                known = {}
            found = measures.attractors(self.sweep(name), known=known)
            path.write_text(json.dumps(known, sort_keys=True))
            return found

        return self._memoized(("attractors", name), make)

    def analysis(self, name: str) -> list:
        """``run.options['what']`` (critical_gain, stability, equilibrium_set) at every point of the config."""

        def make():
            from ..analysis import critical_gain, equilibria, stability

            key = self.run(name).options.get("what")
            if key is None:
                return []
            what = {"critical_gain": critical_gain.critical_gain, "stability": stability.stability,
                    "equilibrium_set": equilibria.equilibrium_set}[key]
            return [what(c) for c in self.configs(name)]

        return self._memoized(("analysis", name), make)

    def branch(self, name: str, i: int = 0) -> dict:
        """A stored branch (``fricobs continue``): ``{group: data}``, ``attrs`` ({group: attributes, JSON decoded})
        and ``cfg`` (the point's config)."""

        def make():
            got = results.read(self.paths(name)[i])["groups"]
            out = {g: v["data"] for g, v in got.items()}
            out["attrs"] = {g: {k: _json(v) for k, v in got[g]["attrs"].items()} for g in got}
            out["layouts"] = {g: results.layout_of(v) for g, v in got.items()}
            out["cfg"] = self.cfg(name, i)
            return out

        return self._memoized(("branch", name, i), make)

    def branches(self, name: str) -> list[dict]:
        return [self.branch(name, i) for i in range(len(self.paths(name)))]

    def group(self, name: str, group: str) -> dict:
        return self._memoized(("group", name, group), lambda: results.read(self.paths(name)[0])["groups"][group])


def _json(value):
    if isinstance(value, str) and value[:1] in "[{":
        try:
            return json.loads(value)
        except ValueError:
            return value
    return value


# ------------------------------------------------------------------ executing runs

PER_POINT = ("simulate", "branch")  # one file per point of the config (a sweep config's axes expanded)


def _cache(folder: Path) -> dict:
    path = folder / "cache.json"
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return {}


def _save_cache(folder: Path, cache: dict) -> None:
    tmp = folder / "cache.json.tmp"
    tmp.write_text(json.dumps(cache, indent=1, sort_keys=True))
    tmp.replace(folder / "cache.json")


def _fresh(out: Outputs, run: Run, key: str, cache: dict) -> bool:
    if cache.get(run.name) != key:
        return False
    for path in out.paths(run.name):
        try:
            attrs = results.read(path)["attrs"]
        except OSError:
            return False
        if attrs.get("config_sha256") != _sha(out, run, path):
            return False
    return True


def _sha(out: Outputs, run: Run, path: Path) -> str:
    paths = out.paths(run.name)
    cfg = out.cfg(run.name, paths.index(path)) if run.kind in PER_POINT else out.loaded(run.name).base
    return hashlib.sha256(cfg.to_yaml().encode()).hexdigest()


def execute(out: Outputs, run: Run, workers: int | None) -> None:
    """Run ``run`` now, writing its files (no cache check)."""
    ld = out.loaded(run.name)
    command = f"{COMMAND} --chapter {out.chapter.number} ({run.name}, configs/thesis/{run.config})"
    if run.kind == "simulate":
        for i, path in enumerate(out.paths(run.name)):
            cfg = ld.config(i)
            exp = experiment.run(cfg, tail=out.tail(run.name))
            results.write_simulation(path, exp.trajectory, cfg, exp.summary, command)
    elif run.kind == "sweep":
        _sweep(out.paths(run.name)[0], ld, workers, command)
        out.folder.joinpath(f"{run.name}.attractors.json").unlink(missing_ok=True)  # re-simulated on demand
    elif run.kind == "branch":
        for i, path in enumerate(out.paths(run.name)):
            _branch(path, ld.config(i), _point_options(out.options(run.name), i), command)
    elif run.kind == "nonsmooth_branch":
        _nonsmooth_branch(out.paths(run.name)[0], ld.base, out.options(run.name), command)
    elif run.kind == "lyapunov":
        from ..analysis.lyapunov import regions

        o = run.options
        res = regions(ld.base, o["L"], o.get("range", 0.3), o.get("points", 301))
        extra = {"L_empty_grid": res.L_empty_grid, "L_empty_analytic": res.L_empty_analytic, "bound": res.bound,
                 "positive_fraction": res.positive_area.tolist(), "model": ld.base.friction.label}
        results.write_lyapunov_regions(out.paths(run.name)[0], ld.base, res.x2, res.xh, res.L, res.vdot, extra,
                                       command)
    elif run.kind == "gain_map":
        from ..analysis import gain_map

        grid = gain_map.compute(ld.base, [(k, tuple(v)) for k, v in run.options["axes"]])
        results.write_gain_map(out.paths(run.name)[0], ld.base, grid.axes, grid.x1_max, grid.extra, command)
    elif run.kind != "analysis":
        raise ValueError(f"run {run.name}: unknown kind {run.kind!r}")


def _sweep(path: Path, ld: Loaded, workers: int | None, command: str) -> None:
    base, spec = ld.base, ld.spec

    def consolidate(table):
        results.write_sweep(path, base, table.columns, table.arrays(), table.wall_s, table.file_attrs(spec, base),
                            command)
        table.write_csv(path.with_suffix(".csv"))
        table.write_markdown(path.with_suffix(".md"), f"{command}: {path.name} ({len(table)} points)")

    sweep_runner.run(base, spec, path, workers=workers, fresh=True, consolidate=consolidate)


def _point_options(opts: dict, i: int) -> dict:
    """A branch run's options for point ``i`` of its config: a list under ``until`` holds one value per point."""
    until = opts.get("until")
    if isinstance(until, (list, tuple)):
        return {**opts, "until": until[i] if i < len(until) else None}
    return opts


def _branch(path: Path, cfg: config.Config, opts: dict, command: str) -> None:
    """``fricobs continue`` from the Hopf point: the branch through its fold and ``after_fold`` points beyond
    (and, with ``opts['until']``, on until it passes that parameter value after the fold: the continuation's
    ``until_after_fold`` stop rule; ``max_points`` stays the cap), plus the cycles at each parameter value in
    ``opts['at']`` (group ``at``, Newton-corrected there)."""
    from ..analysis.continuation import branch as B
    from ..analysis.continuation import driver

    until = opts.get("until")
    settings = B.Settings(max_points=opts.get("max_points", 150), intervals=opts.get("intervals", 32),
                          stop_after_folds=1, points_after_fold=opts.get("after_fold", 2), until_after_fold=until)
    res = driver.run(cfg, "compensation.r", "hopf", settings, confirm=opts.get("confirm", True))
    short = until is not None and not res.branch.stop.startswith("passed")
    groups, attrs = res.tables(opts.get("stride", 5))
    attrs["branch"]["messages"] = res.messages + res.branch.log
    if until is not None:
        folds = [x.index for x in res.branch.special if x.kind == "fold"]
        attrs["branch"]["until"] = until
        attrs["branch"]["points_after_fold"] = len(res.branch.points) - 1 - folds[0] if folds else 0
        if short:
            attrs["branch"]["messages"].append(f"did not reach {until:g} after the fold: stopped ({res.branch.stop})")
    at = _cycles_at(res, opts.get("at", ()))
    if at:
        groups["at"] = at
        attrs["at"] = {"states": list(res.branch.system.layout.names)}
    results.write_branch(path, cfg, groups, attrs, command)


def _cycles_at(res, values, samples: int = 400) -> dict:
    """The branch's cycles at the given parameter values: the nearest point's orbit corrected by Newton."""
    import dataclasses

    import numpy as np

    from ..analysis.continuation import collocation as col
    from ..analysis.continuation import floquet

    pts, system = res.branch.points, res.branch.system
    v = np.array([p.value for p in pts])
    rows = {"value": [], "period": [], "stable": [], "leading": [], "trivial_error": [], "x": [], "near": []}
    for a in values:
        for i in np.nonzero((v[:-1] - a) * (v[1:] - a) <= 0.0)[0]:
            j = int(i if abs(v[i] - a) <= abs(v[i + 1] - a) else i + 1)
            try:
                orbit, _ = col.correct(system, dataclasses.replace(pts[j].orbit, value=float(a)))
            except col.NewtonFailure:
                continue
            prob = col.Problem(system, orbit.tau, orbit.m)
            mult = floquet.multipliers(prob.monodromy(orbit, 2))
            rows["value"].append(float(a))
            rows["period"].append(orbit.T)
            rows["stable"].append(mult.stable)
            rows["leading"].append(abs(mult.leading))
            rows["trivial_error"].append(mult.trivial_error)
            rows["x"].append(orbit(np.linspace(0.0, 1.0, samples)))
            rows["near"].append(j)
    if not rows["value"]:
        return {}
    out = {k: np.array(val) for k, val in rows.items()}
    out["tau"] = np.linspace(0.0, 1.0, samples)
    return out


def _nonsmooth_branch(path: Path, cfg: config.Config, opts: dict, command: str) -> None:
    """``fricobs continue`` on the switch model: stable cycles from r_start towards 1 by shooting; then
    ``opts['probe']``: simulations at r = 1 + d from the last cycle's section state (group ``probe``)."""
    import numpy as np

    from ..analysis.continuation import nonsmooth

    res = nonsmooth.run(cfg, r_start=opts.get("r_start", 1.05))
    groups, attrs = res.tables()
    probe = opts.get("probe", ())
    if probe and res.branch.points:
        last = res.branch.points[-1]
        x0 = [float(last.z[0]), 0.0, float(-last.z[1])]
        rows = {"offset": [], "classification": [], "x1_max_abs": [], "period": []}
        for d in probe:
            c = config.override(cfg, {"compensation.r": 1.0 + d, "simulation.x0": x0,
                                      "simulation.t_end": opts.get("probe_t_end", 300.0)})
            exp = experiment.run(c, tail=opts.get("probe_tail", 100.0), detail=False)
            rows["offset"].append(d)
            rows["classification"].append(exp.steady.classification)
            rows["x1_max_abs"].append(exp.steady.x1_max_abs)
            rows["period"].append(exp.steady.period if exp.steady.period else float("nan"))
        groups["probe"] = {k: np.array(v, dtype=object if k == "classification" else float) for k, v in rows.items()}
        attrs["probe"] = {"x0": x0, "from_r": last.r}
    results.write_branch(path, cfg, groups, attrs, command)


def draw(out: Outputs, run: Run, redraw: bool) -> list[dict]:
    """The run's figures (``fricobs plot``), as report entries {label, caption, file}."""
    entries = []
    ld = out.loaded(run.name)
    paths = out.paths(run.name)
    for kind, label in run.figures:
        for i, path in enumerate(paths):
            png = path.with_name(f"{path.stem}-{kind}.png")
            if redraw or not png.exists():
                plots.plot(path, kind, png)
            what = run.caption or run.name
            if len(paths) > 1:
                point = {k: v for k, v in ld.points[i].items()}
                what += " (" + ", ".join(f"{k} = {_short(v)}" for k, v in point.items()) + ")"
            entries.append({"label": label, "caption": f"{what}; fricobs plot --kind {kind}; "
                            f"configs/thesis/{run.config}", "file": png.name})
    return entries


def _short(value) -> str:
    if isinstance(value, list):
        return "[" + ", ".join(f"{v:g}" for v in value) + "]"
    return f"{value:g}" if isinstance(value, float) else str(value)


@dataclass
class ChapterResult:
    chapter: Chapter
    folder: Path
    rows: list
    figures: list
    runs: list  # {name, config, kind, cached, wall_s}
    wall_s: float
    quick: bool

    def as_dict(self) -> dict:
        return {"number": self.chapter.number, "title": self.chapter.title, "intro": self.chapter.intro,
                "quick": self.quick, "wall_s": self.wall_s, "fricobs_version": __version__,
                "counts": counts(self.rows), "rows": [r.as_dict() for r in self.rows], "figures": self.figures,
                "runs": self.runs}


def run_chapter(chapter: Chapter, out_root: Path, quick: bool = False, force: bool = False,
                workers: int | None = 1, where: Path | None = None, notify=None) -> ChapterResult:
    """Run ``chapter`` into ``out_root/chapterN``: runs (cached), figures, checks, ``chapter.json``, ``REPORT.md``."""
    from . import report

    t0 = time.perf_counter()
    notify = notify or (lambda msg: None)
    folder = Path(out_root) / f"chapter{chapter.number}"
    folder.mkdir(parents=True, exist_ok=True)
    out = Outputs(chapter, folder, quick, where)
    cache = {} if force else _cache(folder)
    runs, figures = [], []
    for run in chapter.runs:
        t1 = time.perf_counter()
        if skipped(run, quick):
            runs.append({"name": run.name, "config": run.config, "kind": run.kind, "cached": False, "wall_s": 0.0,
                         "skipped": True})
            notify(f"  {run.name:28s} {run.kind:9s} skipped (--quick)")
            continue
        key = run_key(run, out.loaded(run.name), quick)
        cached = _fresh(out, run, key, cache)
        if not cached:
            execute(out, run, workers)
            cache[run.name] = key
            _save_cache(folder, cache)
        figures += draw(out, run, redraw=not cached)
        wall = time.perf_counter() - t1
        runs.append({"name": run.name, "config": run.config, "kind": run.kind, "cached": cached, "wall_s": wall})
        notify(f"  {run.name:28s} {run.kind:9s} {'cached' if cached else f'{wall:6.2f} s'}")
    for fig in chapter.figures:
        png = folder / f"{fig.name}.png"
        fig.draw(out, png)
        figures.append({"label": fig.label, "caption": fig.caption, "file": png.name})
    rows = [evaluate(c, out) for c in chapter.checks]
    result = ChapterResult(chapter, folder, rows, figures, runs, time.perf_counter() - t0, quick)
    report.write_chapter(result)
    return result
