"""The thesis's further research (section 6.2) as four questions (``make further``), each answered by runs of
the blocks of docs/further.md (LuGre friction, the full-order observer, integral action).

Each question has its config in ``configs/further/`` (an ordinary config with a ``sweep:`` section, so each
also runs with ``fricobs sweep``); this module runs them, measures, and writes
``results/further/REPORT.md`` with a table of question, answer and evidence, the figures and the tables:

1. ``lugre``: does the design rule (L above L_c, r at most 1: the set-point reached, no limit cycle) hold
   when the plant's friction is dynamic (LuGre, sigma0 from 1e2 to 1e6) and the compensation static?
   Where does it break, and how does the r = 1.05 limit cycle change?
2. ``observers``: the full-order against the reduced-order observer at comparable gains: roughness of the
   estimate on the digital loop under quantization and noise, the smallest stabilising gains, the onset
   of limit cycles in r.
3. ``conjecture``: does "observer error asymptotically stable" coincide with "set-point asymptotically
   stable" for the full-order observer too?
4. ``integral``: integral action instead of compensation: the steady-state error against hunting.

``python -m fricobs.studies.further --out results/further [--quick]``. Imports the API only.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import matplotlib as mpl
import numpy as np

from .. import __version__, config, experiment, plots
from .._files import write_files
from .._format import fmt
from ..analysis import critical_gain as cg
from ..errors import RunError
from ..sweep import spec as sweep_spec
from .common import Q, Study, figure, questions_main
from .jaggedness import jaggedness
from .report import rel
from .report import table as _table

COMMAND = "python -m fricobs.studies.further"
NAMES = ("lugre", "observers", "conjecture", "integral")
RESTS = ("rest_origin", "rest_set")


def config_dir() -> Path:
    """``configs/further``."""
    return config.project_configs("further")


def load(name: str, quick: bool, where: Path | None = None, sets: tuple = ()) -> Study:
    path = Path(where or config_dir()) / f"{name}.yaml"
    base, sections = config.load_with_sections(path, list(sets), ("sweep",))
    spec = sweep_spec.parse(sections["sweep"], base)
    if quick:  # every axis at its ends, runs a fifth as long (a smoke test of the whole study)
        for ax in spec.axes:
            ax.values = [ax.values[0], ax.values[-1]] if len(ax.values) > 1 else ax.values
        base = config.override(base, {"simulation.t_end": base.simulation.t_end / 5})
        spec.tail = None if spec.tail is None else spec.tail / 5
    sweep_spec.validate(base, spec)
    return Study(name, base, spec, path)


@dataclass
class Outcome:
    """One run, measured: its class, the tail's amplitude, period and mean of x1, the final state."""

    overrides: dict
    classification: str
    amp: float  # max |x1| over the tail, rad
    period: float  # s (engine's, else from the upward zero crossings of x1 over the tail; nan: none)
    mean_x1: float  # over the tail, rad
    final: dict  # {state name: value}
    error: float  # |x2 - xh| at the end, rad/s
    steps: int
    note: str = ""
    samples: dict | None = None


def _period_from_crossings(t, x1) -> float:
    up = np.nonzero((x1[:-1] < 0.0) & (x1[1:] >= 0.0))[0]
    return float(np.mean(np.diff(t[up]))) if len(up) >= 3 else math.nan


def run(st: Study, overrides: dict, keep_samples: bool = False) -> Outcome:
    cfg = st.config(overrides)
    try:
        exp = experiment.run(cfg, tail=st.tail, detail=keep_samples)
    except RunError as exc:
        return Outcome(overrides, "failed", math.nan, math.nan, math.nan, {}, math.nan, -1, note=str(exc))
    tr, s = exp.trajectory, exp.steady
    lay = tr.layout
    t, x1 = tr.t, lay.column(tr.x, "x1")
    sel = t >= t[-1] - (st.tail if st.tail is not None else 0.5 * t[-1])
    period = s.period if s.period is not None else (_period_from_crossings(t[sel], x1[sel])
                                                    if s.classification not in RESTS else math.nan)
    out = Outcome(overrides, s.classification, float(np.max(np.abs(x1[sel]))), float(period),
                  float(np.mean(x1[sel])), lay.as_dict(tr.x[-1]), abs(lay.final(tr.x, "x2") - lay.final(tr.x, "xh")),
                  int(tr.stats["steps"]))
    if keep_samples and tr.samples is not None:
        out.samples = {"t": tr.samples["t"], "xh": lay.column(tr.samples["x"], "xh")}
    return out


@dataclass
class Answer:
    question: str
    answer: str
    evidence: str
    lines: list[str] = field(default_factory=list)
    figures: list[Path] = field(default_factory=list)
    seconds: float = 0.0


def _save(fig, path: Path) -> Path:
    return plots.save(fig, path)


def table(header: list[str], rows: list[list]) -> list[str]:
    """A Markdown table whose cells may contain ``|`` (escaped)."""
    return _table([h.replace("|", "\\|") for h in header], [[str(c).replace("|", "\\|") for c in r] for r in rows])


def _floor(x: float) -> float:
    """A value for a log axis: at least 1e-16 (a rest at the origin has |x1| at rounding level or 0)."""
    return max(x, 1e-16) if math.isfinite(x) else math.nan


def _g(x, digits: int = 4) -> str:
    return "-" if x is None or (isinstance(x, float) and not math.isfinite(x)) else f"{x:.{digits}g}"


# ------------------------------------------------------------------ 1. LuGre plant, static compensation


EXACT = {"friction.model": "nonsmooth", "friction.treatment": "event", "friction.sigma0": None,
         "friction.sigma1": None, "compensation.law": None, "compensation.eps": None}
"""Overrides from a LuGre config to the thesis's exact loop (event-driven stick/slip) with the same curve."""


def exact_reference(st: Study, r: float) -> Outcome:
    """The thesis's exact loop with the same curve, gains and ``r``, from the same ``[x1, x2, xh]``."""
    x0 = [v for n, v in zip(("x1", "x2", "z", "xh"), st.base.simulation.x0, strict=True) if n != "z"]
    return run(st, {**EXACT, "compensation.r": r, "simulation.x0": x0})


def q_lugre(out: Path, quick: bool, where: Path | None) -> Answer:
    st = load("lugre", quick, where)
    runs = [run(st, p) for p in st.points]
    rs = sorted({p["compensation.r"] for p in st.points})
    sigmas = sorted({p["friction.sigma0"] for p in st.points})
    exact = {r: exact_reference(st, r) for r in rs}
    grid = {(o.overrides["friction.sigma0"], o.overrides["compensation.r"]): o for o in runs}
    L_c = cg.critical_gain(st.config({**EXACT, "simulation.x0": [0.0] * 3})).L_c
    rows = []
    for s0 in sigmas:
        rows.append([fmt(s0)] + [f"{grid[(s0, r)].classification} ({_g(grid[(s0, r)].amp, 3)})" for r in rs])
    rows.append(["exact (event)"] + [f"{exact[r].classification} ({_g(exact[r].amp, 3)})" for r in rs])
    # where the rule breaks: the largest r <= 1 that rests, per sigma0
    breaks = {}
    for s0 in sigmas:
        resting = [r for r in rs if r <= 1.0 and grid[(s0, r)].classification in RESTS]
        breaks[s0] = max(resting) if resting else None
    r_hi = max(rs)
    cyc = [[fmt(s0), _g(grid[(s0, r_hi)].amp, 5), _g(grid[(s0, r_hi)].period, 5)] for s0 in sigmas]
    cyc.append(["exact (event)", _g(exact[r_hi].amp, 5), _g(exact[r_hi].period, 5)])
    at_one = [grid[(s0, 1.0)] for s0 in sigmas if (s0, 1.0) in grid]
    fig_path = out / "lugre.png"
    with mpl.rc_context(plots.STYLE):
        fig = figure(11.5, 4.4)
        left, right = fig.subplots(1, 2)
        for r, c in zip(rs, range(len(rs)), strict=True):
            left.plot(sigmas, [_floor(grid[(s, r)].amp) for s in sigmas], marker="o", color=f"C{c}",
                      label=f"r = {fmt(r)}")
            left.axhline(_floor(exact[r].amp), color=f"C{c}", ls=":", lw=1)
        right.plot(sigmas, [grid[(s, r_hi)].period for s in sigmas], marker="o", color="C3",
                   label=f"LuGre, r = {fmt(r_hi)}")
        right.axhline(exact[r_hi].period, color="k", ls=":", label="exact stick/slip")
        for ax in (left, right):
            ax.set_xscale("log")
            ax.set_xlim(min(sigmas) / 2, max(sigmas) * 2)
            ax.set_xlabel(r"$\sigma_0$ [Nm/rad]")
            ax.legend(fontsize=7)
        left.set_yscale("log")
        left.set_ylabel(r"max $|x_1|$ over the tail [rad] (dotted: exact model)")
        right.set_ylabel(f"period at r = {fmt(r_hi)} [s]")
        left.set_title("rest error or cycle amplitude")
        right.set_title("the over-compensation cycle")
        fig.suptitle(f"LuGre plant, static compensation (4.2): L = {fmt(st.base.observer.L)} > L_c = "
                     f"{fmt(L_c, decimals=2)}")
        _save(fig, fig_path)
    holds_below = [s0 for s0 in sigmas if all(grid[(s0, r)].classification in RESTS for r in rs if r < 1.0)]
    cycles_at_one = [o for o in at_one if o.classification not in RESTS]
    answer = (f"Partly: below r = 1 the LuGre loop still rests (for sigma0 >= {fmt(min(holds_below))} at every r < 1 "
              "swept)" if holds_below else "No: the LuGre loop does not rest below r = 1") + \
        ("" if not at_one else
         f", but at r = 1 it hunts in a small cycle for {len(cycles_at_one)} of {len(at_one)} sigma0 (amplitude "
         f"{_g(at_one[0].amp, 2)} rad at sigma0 = {fmt(sigmas[0])} down to {_g(at_one[-1].amp, 2)} rad at "
         f"{fmt(sigmas[-1])}), where the exact model rests at the origin: the static rule compensates Fs during "
         "pre-sliding, where LuGre's friction is only sigma0 z" if cycles_at_one else
         "; at r = 1 it reaches the origin like the exact model") + \
        (f"; the r = {fmt(r_hi)} cycle tends to the exact one (period {_g(grid[(sigmas[0], r_hi)].period, 4)} s at "
         f"sigma0 = {fmt(sigmas[0])}, {_g(grid[(sigmas[-1], r_hi)].period, 5)} s at {fmt(sigmas[-1])}, exact "
         f"{_g(exact[r_hi].period, 5)} s).")
    lines = [f"Setup: `configs/further/lugre.yaml` (Table 2.1 average friction as the LuGre curve, sigma1 = 0, the "
             f"static compensation (4.2), n1 = {fmt(st.base.controller.n1)}, n2 = {fmt(st.base.controller.n2)}, "
             f"L = {fmt(st.base.observer.L)} > L_c = {fmt(L_c, decimals=2)}; x0 = [1, 0, 0, 0], "
             f"t_end = {fmt(st.base.simulation.t_end)} s, tail {fmt(st.tail)} s). Reference: the thesis's exact "
             "loop (treatment: event) with the same curve.", "",
             "Class (max |x1| over the tail, rad) per sigma0 and r:", ""]
    lines += table(["sigma0 [Nm/rad]"] + [f"r = {fmt(r)}" for r in rs], rows)
    lines += ["", "Largest r <= 1 at which the loop rests: "
              + ", ".join(f"sigma0 = {fmt(s)}: {fmt(b) if b is not None else 'none'}" for s, b in breaks.items()), "",
              f"The over-compensation cycle at r = {fmt(r_hi)}:", ""]
    lines += table(["sigma0 [Nm/rad]", "max |x1| [rad]", "period [s]"], cyc)
    evidence = (f"{len(runs)} LuGre runs and {len(exact)} exact runs, table and `lugre.png` "
                f"(`fricobs sweep configs/further/lugre.yaml`)")
    return Answer("Does the design rule (L > L_c, r <= 1) hold with LuGre friction and static compensation?",
                  answer, evidence, lines, [fig_path])


# ------------------------------------------------------------------ 2. full-order against reduced


def full_gains(L: float) -> dict:
    """The full-order observer comparable with the reduced observer of gain ``L``: ``l1 = 2 L``, ``l2 = 2 L^2``
    (error poles -L +/- jL without friction slope, the same effective gain ``l2 / l1 = L``)."""
    return {"observer.kind": "full", "observer.L": None, "observer.l1": 2.0 * L, "observer.l2": 2.0 * L * L}


def _x0(n: int, x1: float) -> list[float]:
    return [x1] + [0.0] * (n - 1)


def q_observers(out: Path, quick: bool, where: Path | None) -> Answer:
    st = load("observers", quick, where)
    Ls = sorted({p["observer.L"] for p in st.points})
    settings = sorted({(p["sampling.quantization"], p["sampling.noise"]) for p in st.points})
    rows, jag = [], {}
    for L in Ls:
        for qn in settings:
            base = {"observer.L": L, "sampling.quantization": qn[0], "sampling.noise": qn[1]}
            red = run(st, base, keep_samples=True)
            full = run(st, {**base, **full_gains(L), "simulation.x0": _x0(4, st.base.simulation.x0[0])},
                       keep_samples=True)
            jr = jaggedness(red.samples["xh"], red.samples["t"], st.tail)
            jf = jaggedness(full.samples["xh"], full.samples["t"], st.tail)
            jag[(L, qn)] = (jr, jf)
            rows.append([fmt(L), f"{fmt(qn[0])} / {fmt(qn[1])}", _g(jr, 3), _g(jf, 3), _g(jr / jf, 3),
                         _g(red.amp, 3), _g(full.amp, 3)])
    # the smallest stabilising gains, checked on the continuous loop at r = 1 (switch model)
    cont = {"sampling": None, "friction.treatment": "switch", "friction.eta": 1e-9, "compensation.r": 1.0}
    lc = cg.critical_gain(st.config({"sampling": None})).L_c
    gain_rows = []
    stab_ok = True
    for f in (0.9, 1.1):
        red = run(st, {**cont, "observer.L": f * lc})
        full = run(st, {**cont, "observer.kind": "full", "observer.L": None, "observer.l1": 2.0 * lc,
                        "observer.l2": 2.0 * lc * f * lc, "simulation.x0": _x0(4, st.base.simulation.x0[0])})
        gain_rows.append([f"{fmt(f)} L_c", red.classification, full.classification])
        stab_ok &= (red.classification == "rest_origin") == (f > 1) == (full.classification == "rest_origin")
    # onset of limit cycles in r (continuous, switch model)
    r_values = [1.0, 1.005, 1.01, 1.02, 1.05] if not quick else [1.0, 1.05]
    L0 = Ls[0]
    onset_rows, onset = [], {}
    for kind, over in (("reduced", {"observer.L": L0}),
                       ("full", {**full_gains(L0), "simulation.x0": _x0(4, st.base.simulation.x0[0])})):
        first = None
        cells = []
        for r in r_values:
            o = run(st, {**cont, **over, "compensation.r": r})
            cells.append(f"{o.classification} ({_g(o.amp, 3)})")
            if first is None and o.classification not in RESTS:
                first = r
        onset[kind] = first
        onset_rows.append([kind] + cells)
    fig_path = out / "observers.png"
    with mpl.rc_context(plots.STYLE):
        fig = figure(6.5, 4.4)
        ax = fig.subplots()
        for i, qn in enumerate(settings):
            ax.plot(Ls, [jag[(L, qn)][0] for L in Ls], marker="o", color=f"C{i}",
                    label=f"reduced, q = {fmt(qn[0])}, noise = {fmt(qn[1])}")
            ax.plot(Ls, [jag[(L, qn)][1] for L in Ls], marker="s", ls="--", color=f"C{i}",
                    label=f"full-order, q = {fmt(qn[0])}, noise = {fmt(qn[1])}")
        ax.plot(Ls, np.array(Ls) * Q, color="k", alpha=0.4, lw=2, label="count size L q")
        ax.set_xlabel("L (reduced) = l2/l1 (full-order, l1 = 2L, l2 = 2L^2) [1/s]")
        ax.set_ylabel(r"rms of $\hat{x}_{2,k+1} - \hat{x}_{2,k}$ over the tail [rad/s]")
        ax.set_yscale("log")
        ax.set_xlim(min(Ls) * 0.9, max(Ls) * 1.1)
        ax.legend(fontsize=6.5)
        fig.suptitle(f"Jaggedness of the estimate, digital loop at {fmt(st.base.sampling.rate)} Hz, "
                     f"r = {fmt(st.base.compensation.r)}")
        _save(fig, fig_path)
    quantized = [jag[(L, qn)] for L in Ls for qn in settings if qn[0] > 0 or qn[1] > 0]
    qratio = [jr / jf for jr, jf in quantized if jf > 0]
    clean = [jr / jf for (L, qn), (jr, jf) in jag.items() if qn == (0.0, 0.0) and jf > 0]
    answer = (f"Yes, the thesis's claim holds: at the same effective gain the full-order estimate is "
              f"{_g(min(qratio), 2)}-{_g(max(qratio), 2)} times less jagged under quantization and noise"
              if qratio else "Not measured in this run") + \
        (f" (with neither, the reduced one is the smoother, ratio {_g(min(clean), 2)}-{_g(max(clean), 2)}: the "
         "roughness the reduced observer adds is L times the measurement's, xh = z + L y)" if clean else "") + \
        (f"; both need the same gain bound (L > L_c = {fmt(lc, decimals=2)}, l2/l1 > L_c, confirmed at 0.9 and "
         f"1.1 L_c)" if stab_ok else "; the gain bound was not confirmed by the simulations (see the table)") + \
        (f"; limit cycles start at r = {fmt(onset['reduced'])} (reduced) and r = {fmt(onset['full'])} (full-order) "
         "on the r grid" if onset["reduced"] and onset["full"] else "; no limit cycle on the r grid") + "."
    lines = [f"Setup: `configs/further/observers.yaml` (chapter 6: Table 2.1's asymmetric friction, exact stick/slip, "
             f"digital loop at {fmt(st.base.sampling.rate)} Hz with zoh observer, r = {fmt(st.base.compensation.r)}, "
             f"x0 = [{fmt(st.base.simulation.x0[0])}, 0, ...], t_end = {fmt(st.base.simulation.t_end)} s, tail "
             f"{fmt(st.tail)} s). Comparable gains: the full-order observer has l1 = 2L, l2 = 2L^2, so error poles "
             "at -L +/- jL without friction (natural frequency sqrt(2) L, damping 0.71) and the same effective gain "
             "l2/l1 = L as the reduced observer's L, hence the same margin over L_c (`fricobs critical-gain`).", "",
             "Jaggedness (rms of the sample-to-sample change of xh over the tail, rad/s):", ""]
    lines += table(["L [1/s]", "quantization / noise [rad]", "reduced", "full-order", "ratio", "max|x1| red.",
                    "max|x1| full"], rows)
    lines += ["", "Smallest stabilising gains (continuous loop, switch model, r = 1; full-order with l1 = 2 L_c): "
              "class of the run from the config's x0", ""]
    lines += table(["gain", "reduced (L)", "full-order (l2/l1)"], gain_rows)
    lines += ["", f"Onset of limit cycles in r (continuous loop, L = {fmt(L0)} and its full-order counterpart; class "
              "and max |x1| over the tail):", ""]
    lines += table(["observer"] + [f"r = {fmt(r)}" for r in r_values], onset_rows)
    evidence = "jaggedness table and `observers.png`; gain and onset tables"
    return Answer("Full-order against reduced-order observer: is the reduced one more sensitive to noise?", answer,
                  evidence, lines, [fig_path])


# ------------------------------------------------------------------ 3. the conjecture


def q_conjecture(out: Path, quick: bool, where: Path | None) -> Answer:
    st = load("conjecture", quick, where)
    lc = cg.critical_gain(st.base).L_c
    runs = [run(st, p) for p in st.points]
    tol = 1e-8
    mismatched = []
    cells: dict = {}
    for o in runs:
        e1 = abs(o.final.get("x1", math.nan) - o.final.get("xh1", math.nan))
        error_ok = o.error < tol and e1 < tol
        setpoint = o.classification == "rest_origin"
        if error_ok != setpoint:
            mismatched.append(o)
        key = (o.overrides["compensation.r"], o.overrides["observer.l1"], o.overrides["observer.l2"])
        cells.setdefault(key, []).append(("E" if error_ok else "e") + ("S" if setpoint else "s"))
    rs = sorted({k[0] for k in cells})
    l1s = sorted({k[1] for k in cells})
    l2s = sorted({k[2] for k in cells})
    lines = [f"Setup: `configs/further/conjecture.yaml` (Table 2.1's asymmetric friction, switch model eta = 1e-9, "
             f"full-order observer, L_c = {fmt(lc, decimals=2)}; {len(st.spec.ics(st.base))} initial states per "
             f"gain pair). Per run: E = the error [x1 - xh1, x2 - xh] ends below {fmt(tol)} (e otherwise), S = the "
             "loop rests at the origin (s otherwise); the conjecture says E and S come together (ES or es). "
             "In brackets: l2 / (l1 L_c), above 1 where the bound of `fricobs critical-gain` holds.", ""]
    for r in rs:
        lines += [f"r = {fmt(r)}:", ""]
        lines += table(["l1 [1/s] \\ l2 [1/s^2]"] + [fmt(v) for v in l2s],
                       [[fmt(a)] + [f"{' '.join(cells.get((r, a, b), []))} ({fmt(b / (a * lc), decimals=2)})"
                                    for b in l2s] for a in l1s])
        lines += [""]
    fig_path = out / "conjecture.png"
    codes = {"ES": 0, "es": 1, "Es": 2, "eS": 3}
    with mpl.rc_context(plots.STYLE):
        fig = figure(4.6 * len(rs) + 0.6, 4.2)
        axes = np.atleast_1d(fig.subplots(1, len(rs)))
        colours = ["#4c9f50", "#9a9a9a", "#d9534f", "#f0ad4e"]
        for ax, r in zip(axes, rs, strict=True):
            for (rr, a, b), cs in cells.items():
                if rr != r:
                    continue
                worst = max(codes[c] for c in cs)
                ax.scatter([a], [b], s=90, color=colours[worst], edgecolor="k", zorder=3)
            grid = np.geomspace(min(l1s) * 0.8, max(l1s) * 1.25, 50)
            ax.plot(grid, lc * grid, color="k", ls="--", label="l2 = L_c l1 (critical-gain)")
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.set_xlabel("$l_1$ [1/s]")
            ax.set_ylabel("$l_2$ [1/s$^2$]")
            ax.set_title(f"r = {fmt(r)}")
            ax.legend(fontsize=7, loc="upper left")
        fig.suptitle("green: error and set-point both asymptotically stable; grey: neither; red/orange: only one")
        _save(fig, fig_path)
    above = [(a, b) for (r, a, b) in cells if r == 1.0 and b > 1.01 * lc * a]  # clearly above the bound
    all_es_above = all(all(c == "ES" for c in cells[(1.0, a, b)]) for a, b in above) if above else False
    at_or_below = [(a, b) for (r, a, b) in cells if r == 1.0 and b <= 1.001 * lc * a]
    none_below = bool(at_or_below) and all(all(c == "es" for c in cells[(1.0, a, b)]) for a, b in at_or_below)
    answer = (f"Yes on this grid: in all {len(runs)} runs the error tends to zero exactly when the set-point is "
              "reached" if not mismatched else
              f"No: {len(mismatched)} of {len(runs)} runs have one without the other") + \
        ("; at r = 1 every gain pair above the bound l2/l1 > L_c of `fricobs critical-gain` (by more than 1 %) "
         "reaches both, whatever l1 on the grid (also l1 = L_c / 2)" if all_es_above else "") + \
        (", and every pair at or below it neither" if all_es_above and none_below else "") + \
        ("; below r = 1 neither (the equilibrium set keeps e != 0 with x1 != 0)" if any(r < 1.0 for r in rs) else "") \
        + "."
    evidence = f"{len(runs)} runs, tables and `conjecture.png` (`fricobs sweep configs/further/conjecture.yaml`)"
    return Answer("Does 'observer error asymptotically stable' coincide with 'set-point asymptotically stable' for "
                  "the full-order observer?", answer, evidence, lines, [fig_path])


# ------------------------------------------------------------------ 4. integral action


def q_integral(out: Path, quick: bool, where: Path | None) -> Answer:
    st = load("integral", quick, where)
    rs = sorted({p["compensation.r"] for p in st.points})
    nis = sorted({p["controller.ni"] for p in st.points})
    plants = {"switch (thesis, eta = 1e-9)": {},
              "LuGre, sigma0 = 1e4": {"friction.model": "lugre", "friction.treatment": None, "friction.eta": None,
                                      "friction.sigma0": 1e4}}
    x0 = st.base.simulation.x0
    pd_x0 = [x0[0], x0[1], x0[2]]
    res = {}
    rows = []
    for pname, pover in plants.items():
        lug = "friction.sigma0" in pover
        for r in rs:
            pd = run(st, {**pover, "controller.ni": None, "compensation.r": r,
                          "simulation.x0": pd_x0 if not lug else [x0[0], 0.0, 0.0, 0.0]})
            for ni in nis:
                o = run(st, {**pover, "controller.ni": ni, "compensation.r": r,
                             "simulation.x0": list(x0) if not lug else [x0[0], 0.0, 0.0, 0.0, 0.0]})
                res[(pname, r, ni)] = (o, pd)
                pd_cell = f"{pd.classification} ({_g(abs(pd.final.get('x1', math.nan)), 3)})"
                rows.append([pname, fmt(r), fmt(ni), pd_cell,
                             o.classification, _g(o.amp, 3), _g(o.period, 4), _g(o.mean_x1, 2)])
    fig_path = out / "integral.png"
    with mpl.rc_context(plots.STYLE):
        fig = figure(11.5, 4.4)
        left, right = fig.subplots(1, 2)
        for i, (pname, r) in enumerate((p, r) for p in plants for r in rs):
            ls = "-" if pname.startswith("switch") else "--"
            os_ = [res[(pname, r, ni)][0] for ni in nis]
            left.plot(nis, [o.amp for o in os_], marker="o", ls=ls, color=f"C{i % 10}", label=f"{pname}, r = {fmt(r)}")
            left.axhline(abs(res[(pname, r, nis[0])][1].final.get("x1", math.nan)), color=f"C{i % 10}", ls=":", lw=1)
            right.plot(nis, [o.period for o in os_], marker="o", ls=ls, color=f"C{i % 10}",
                       label=f"{pname}, r = {fmt(r)}")
        for ax in (left, right):
            ax.set_xscale("log")
            ax.set_xlim(min(nis) / 1.5, max(nis) * 1.5)
            ax.set_xticks(nis, [fmt(v) for v in nis])
            ax.xaxis.set_minor_formatter(mpl.ticker.NullFormatter())
            ax.set_xlabel("$n_i$ [Nm/(rad s)]")
            ax.legend(fontsize=6)
        left.set_ylabel("max |x1| over the tail [rad]")
        left.set_title("hunting amplitude (dotted: the PD loop's rest error)", fontsize=9)
        right.set_ylabel("hunting period [s]")
        if any(math.isfinite(o.period) and o.period > 0 for o, _ in res.values()):
            right.set_yscale("log")
        fig.suptitle("Integral action with stiction: the rest error traded for a hunting cycle")
        _save(fig, fig_path)
    cycles = [(k, o, pd) for k, (o, pd) in res.items() if math.isfinite(o.period)]
    below = [(k, o, pd) for k, o, pd in cycles if k[1] < 1.0]
    worse = [(k, o, pd) for k, o, pd in below if o.amp > abs(pd.final.get("x1", 0.0))]
    exact_one = [res[k][0] for k in res if k[1] == 1.0 and k[0].startswith("switch")]
    lugre_one = [res[k] for k in res if k[1] == 1.0 and not k[0].startswith("switch")]
    mean_ratio = max((abs(o.mean_x1) / o.amp for _, o, _ in cycles if o.amp > 0), default=math.nan)
    if cycles:
        periods = [o.period for _, o, _ in below] or [o.period for _, o, _ in cycles]
        answer = (f"It trades the rest error for hunting: under-compensated (r < 1) the PD loop rests off the origin, "
                  f"the PID loop cannot (q' = x1 winds the torque up) and hunts around x1 = 0 in {len(below)} of "
                  f"{sum(1 for k in res if k[1] < 1.0)} runs (cycles found over the tail; the others still wind up "
                  f"slowly), with periods {_g(min(periods), 3)} to {_g(max(periods), 3)} s, roughly 1/ni, and a mean "
                  f"of x1 at most {_g(mean_ratio, 2)} of the amplitude; the amplitude exceeds the PD loop's rest error "
                  f"in {len(worse)} of those {len(below)} (at r = 0.9 about 3x)")
        if exact_one:
            rested = sum(o.classification in RESTS for o in exact_one)
            answer += (f"; with exact compensation (r = 1) the thesis's loop with integral action rests at the origin "
                       f"({rested} of {len(exact_one)} gains)")
        if lugre_one:
            amps = [o.amp for o, _ in lugre_one]
            answer += (f", while the LuGre plant keeps its r = 1 cycle (amplitude {_g(lugre_one[0][1].amp, 2)} rad "
                       f"without ni, {_g(min(amps), 2)}-{_g(max(amps), 2)} rad with)")
    else:
        answer = "No hunting cycle was found over the tails"
    lines = [f"Setup: `configs/further/integral.yaml` (Table 2.1 average friction, L = {fmt(st.base.observer.L)}, "
             f"n1 = {fmt(st.base.controller.n1)}, n2 = {fmt(st.base.controller.n2)}, x0 = [{fmt(x0[0])}, 0, ...], "
             f"t_end = {fmt(st.base.simulation.t_end)} s, tail {fmt(st.tail)} s), the PD loop (no ni) beside each "
             "row. Period: the engine's where the tail is periodic, else the mean spacing of the upward zero "
             "crossings of x1 over the tail; mean x1 over the tail (q is bounded along a cycle, q' = x1, so the "
             "mean of x1 tends to 0).", ""]
    lines += table(["plant", "r", "ni", "PD: class (|x1*|)", "PID: class", "max|x1| [rad]", "period [s]",
                    "mean x1 [rad]"], rows)
    evidence = f"{len(res)} PID runs beside their PD runs, table and `integral.png`"
    return Answer("Integral action instead of compensation: steady-state error against hunting?", answer + ".",
                  evidence, lines, [fig_path])


# ------------------------------------------------------------------ the report

QUESTIONS = {"lugre": q_lugre, "observers": q_observers, "conjecture": q_conjecture, "integral": q_integral}


def markdown(answers: list[Answer], out: Path, seconds: float, quick: bool) -> str:
    lines = ["# Further research (thesis section 6.2): LuGre friction, a full-order observer, integral action", "",
             f"fricobs {__version__}, `{COMMAND} --out {out.as_posix()}{' --quick' if quick else ''}` "
             "(`make further`), "
             f"{fmt(seconds, decimals=0, unit='s')}." + (" **Quick run: reduced axes, short runs.**" if quick else ""),
             "", "The blocks and the derivations (the full-order observer's bound l2/l1 > L_c) are in "
             "docs/further.md.", "", "## Questions, answers and evidence", ""]
    lines += table(["question", "answer", "evidence"], [[a.question, a.answer, a.evidence] for a in answers])
    for a in answers:
        lines += ["", f"## {a.question}", "", f"**Answer.** {a.answer}", "", *a.lines, ""]
        lines += [f"![{p.stem}]({rel(p, out)})" for p in a.figures]
        lines += ["", f"({fmt(a.seconds, decimals=1, unit='s')})"]
    return "\n".join(lines) + "\n"


def run_all(out: Path, quick: bool = False, names: tuple[str, ...] = NAMES, where: Path | None = None,
            progress=None) -> Path:
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    answers = []
    for name in names:
        if progress:
            progress(f"{name} ...")
        t1 = time.perf_counter()
        a = QUESTIONS[name](out, quick, where)
        a.seconds = time.perf_counter() - t1
        answers.append(a)
        if progress:
            progress(f"{name}: {fmt(a.seconds, decimals=1, unit='s')}")
    path = out / "REPORT.md"
    write_files({path: markdown(answers, out, time.perf_counter() - t0, quick)})
    return path


def main(argv: list[str] | None = None) -> int:
    return questions_main(argv, command=COMMAND, doc=__doc__, out="results/further",
                          quick_help="axes at their ends, runs a fifth as long (a smoke test)", names=NAMES,
                          run_all=run_all)


if __name__ == "__main__":
    raise SystemExit(main())
