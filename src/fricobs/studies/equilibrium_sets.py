"""Study 3: rest states from many initial states at L = 95 for r = 0.8 and r = 0 (figures 6.6, 6.7).

The final states of the digital loop (``configs/experiments/equilibrium-sets.yaml``) against the
line (5.9), on which every equilibrium lies, and the equilibrium set (5.8)-(5.10) of the continuous
model. :func:`run` simulates the points, :func:`findings` measures the rest states per r
(:class:`Findings`), :func:`markdown` and :data:`CHECKS` print them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import matplotlib as mpl
import numpy as np

from .. import plots
from .._format import fmt
from ..analysis.equilibria import EquilibriumSet, equilibrium_set
from ..thesis.checks import Check, Value
from .common import Q, Run, Study, figure, load_study, run_one
from .report import Section, checked, table

NAME = "equilibrium-sets"
TITLE = "Equilibrium sets at L = 95 (figures 6.6, 6.7)"
QUICK = (["simulation.t_end=10", "sweep.tail=3", "sweep.initial_conditions.random.n=3"], [])
NUMBERS = {0.8: "6.6", 0.0: "6.7"}  # the thesis's figure per r
ON_LINE = 1e-9  # rad/s: a rest state this close to the line (5.9) is on it


def run(st: Study) -> dict[float, list[Run]]:
    """Every point, kept with its samples, by r."""
    by_r: dict[float, list[Run]] = {}
    for ov in st.points:
        by_r.setdefault(float(ov["compensation.r"]), []).append(run_one(st.config(ov), st.tail, keep="samples"))
    return by_r


def slope(cfg) -> float:
    """``(b + L J + n2) / n1``: the line (5.9) is ``x1 = -slope xh`` (b: the observer's)."""
    return (cfg.observer_b() + cfg.observer.L * cfg.plant.J + cfg.controller.n2) / cfg.controller.n1


# ------------------------------------------------------------------ findings


@dataclass(frozen=True)
class PerR:
    """The rest states of one r: ``runs`` started, ``at_rest`` (verdict rest), ``worst`` (max |x1| at rest,
    rad; NaN if none), ``inside`` (at rest within the predicted set ``eq``, one count allowed) and
    ``distance`` (max |xh_N + y_N / slope| at rest, rad/s; 0 if none)."""

    r: float
    runs: int
    at_rest: int
    worst: float
    inside: int
    distance: float
    eq: EquilibriumSet

    @property
    def all_rest_inside(self) -> bool:
        return self.at_rest == self.runs and self.inside == self.at_rest


def per_r(r: float, runs: list[Run], line: float) -> PerR:
    """:class:`PerR` of the runs of one r (``line``: :func:`slope`)."""
    eq = equilibrium_set(runs[0].cfg)
    at_rest = [x for x in runs if x.verdict == "rest"]
    finals = np.array([x.samples["x1"][-1] for x in at_rest]) if at_rest else np.zeros(0)
    inside = int(np.sum((finals >= eq.x1_min - Q) & (finals <= eq.x1_max + Q)))
    dist = [abs(x.samples["xh"][-1] + x.samples["y"][-1] / line) for x in at_rest]
    worst = float(np.max(np.abs(finals))) if finals.size else math.nan
    return PerR(r, len(runs), len(at_rest), worst, inside, float(max(dist, default=0.0)), eq)


@dataclass(frozen=True)
class Findings:
    """What the study finds: ``slope`` of the line (5.9), ``b_obs``, ``L``, and :class:`PerR` by r, largest first.

    ``compared``: both r = 0.8 and r = 0 were run; ``on_line``: every rest state of every r is on the line;
    ``agrees``: all runs of both rest inside the set, on the line, and the error without compensation is
    larger than with r = 0.8.
    """

    slope: float
    b_obs: float
    L: float
    per_r: tuple[PerR, ...]

    def at(self, r: float) -> PerR:
        return next(p for p in self.per_r if p.r == r)

    @property
    def compared(self) -> bool:
        return {0.8, 0.0} <= {p.r for p in self.per_r}

    @property
    def on_line(self) -> bool:
        return bool(max(p.distance for p in self.per_r) < ON_LINE)

    @property
    def agrees(self) -> bool:
        under, none = self.at(0.8), self.at(0.0)
        return bool(under.all_rest_inside and none.all_rest_inside and none.worst > under.worst and self.on_line)


def findings(st: Study, by_r: dict[float, list[Run]]) -> Findings:
    line = slope(st.base)
    return Findings(line, st.base.observer_b(), st.base.observer.L,
                    tuple(per_r(r, runs, line) for r, runs in sorted(by_r.items(), reverse=True)))


# ------------------------------------------------------------------ prose


def _virtual(f: Findings) -> Value:
    return Value(f.agrees, shown=("all rest on the line inside the set" if f.agrees else "see the table")
                 + f"; max |x1| {fmt(f.at(0.8).worst, 2, unit='rad')} (r = 0.8) vs "
                 f"{fmt(f.at(0.0).worst, 2, unit='rad')} (r = 0)")


CHECKS = [
    Check(NAME, "rest states against the line (5.9) and the set (5.8)-(5.10)",
          "measurements end close to the line (5.9); without compensation the largest steady-state error is much "
          "larger than for r = 0.8 (6.6, 6.7)", get=_virtual, expect=True, why="partly"),
]


def checks(f: Findings) -> list[Check]:
    """:data:`CHECKS` if both r = 0.8 and r = 0 were run."""
    return CHECKS if f.compared else []


def _cell(x) -> str:
    return fmt(x, 3, missing="-")


def markdown(st: Study, f: Findings) -> list[str]:
    """The section's Markdown: the setup, the rest states per r and the answer."""
    lines = [f"Config `{st.path.as_posix()}`: L = {fmt(f.L)}, 1 kHz, quantization {fmt(Q, unit='rad')}, "
             f"{fmt(len(st.ics))} seeded random initial states, each state between -1 and 1, t_end = "
             f"{fmt(st.base.simulation.t_end, unit='s')}. Line (5.9): x1 = -{fmt(f.slope, 4)} xh (b = observer b = "
             f"{fmt(f.b_obs, 4)}). Predicted set: (5.8)-(5.10) of the continuous model; 'inside' allows "
             "one count. Distance from the line: |xh_N + y_N / slope| at the last sample.", ""]
    rows = [[_cell(p.r), f"{fmt(p.at_rest)} / {fmt(p.runs)}", _cell(p.worst),
             f"[{fmt(p.eq.x1_min, 3)}, {fmt(p.eq.x1_max, 3)}]", f"{fmt(p.inside)} / {fmt(p.at_rest)}",
             _cell(p.distance) if p.at_rest else "-"] for p in f.per_r]
    lines += table(["r", "at rest", "max abs x1 at rest [rad]", "predicted set x1 [rad]", "inside set",
                    "max distance from the line [rad/s]"], rows, "---:|---:|---:|---|---:|---:|")
    if f.compared:
        under, none = f.at(0.8), f.at(0.0)
        lines += ["", f"**Answer.** At rest: r = 0.8 {fmt(under.at_rest)}/{fmt(under.runs)}, r = 0 "
                  f"{fmt(none.at_rest)}/{fmt(none.runs)}; "
                  + ("all on the line (5.9) (at rest xh converges to -b1 y / b4, the zoh observer's fixed point); "
                     if f.on_line else "not all on the line (5.9); ")
                  + f"inside the predicted set: {fmt(under.inside)}/{fmt(under.at_rest)} and "
                  f"{fmt(none.inside)}/{fmt(none.at_rest)}. Largest error: {fmt(under.worst, 3, unit='rad')} for "
                  f"r = 0.8, {fmt(none.worst, 3, unit='rad')} for r = 0 ({fmt(none.worst / under.worst, 2)} x; "
                  f"predicted bounds {fmt(under.eq.x1_max_abs, 3)} and {fmt(none.eq.x1_max_abs, 3, unit='rad')})."]
    return lines


# ------------------------------------------------------------------ figures


def figure_path(out: Path, r: float) -> Path:
    return out / f"fig-{NUMBERS.get(r, f'r{fmt(r)}')}.png"


def equilibrium_figure(runs: list[Run], eq: EquilibriumSet, line: float, r: float, L: float, path: Path) -> Path:
    """The runs in the projection xh against the measured position, with the line (5.9) and the set."""
    with mpl.rc_context(plots.STYLE):
        fig = figure(11.5, 5.0)
        left, right = fig.subplots(1, 2)
        end_y, end_xh = [], []
        for i, run in enumerate(runs):
            y, xh = run.samples["y"], run.samples["xh"]
            for ax in (left, right):
                ax.plot(y, xh, color=f"C{i % 10}", lw=0.8)
            end_y.append(y[-1])
            end_xh.append(xh[-1])
        span = max(abs(eq.x1_min), abs(eq.x1_max), float(np.max(np.abs(end_y))), 10 * Q) * 1.3
        x = np.linspace(-span, span, 3)
        for ax in (left, right):
            ax.plot(x, -x / line, "k--", lw=1.0, label=r"$x_1 = -\frac{b + LJ + n_2}{n_1}\hat{x}_2$ (5.9)")
            ax.plot(end_y, end_xh, "k*", ms=7, label="rest states")
            ax.set_xlabel("$x_1$ (measured) [rad]")
            ax.set_ylabel(plots.XH)
        if not eq.empty:
            right.plot([eq.x1_min, eq.x1_max], [-eq.x1_min / line, -eq.x1_max / line], color="C3", lw=4,
                       alpha=0.4, label="equilibrium set (5.8)-(5.10)")
        right.set_xlim(-span, span)
        right.set_ylim(-1.6 * span / line, 1.6 * span / line)
        right.ticklabel_format(axis="both", style="sci", scilimits=(-3, 4), useMathText=True)
        left.set_title(f"{fmt(len(runs))} virtual measurements")
        right.set_title("zoom on the equilibrium set")
        right.legend(fontsize=7, loc="upper right")
        fig.suptitle(f"Projection on $x_2 = 0$: L = {fmt(L)}, r = {fmt(r)}, 1 kHz, encoder {fmt(Q, unit='rad')} "
                     f"(thesis figure {NUMBERS.get(r, '')})")
        return plots.save(fig, path)


# ------------------------------------------------------------------ the study


def study(out: Path, quick: bool = False, where: Path | None = None) -> Section:
    """Run the study into ``out``: its figures and report section (with its :class:`Findings`)."""
    st = load_study(NAME, QUICK if quick else None, where)
    by_r = run(st)
    f = findings(st, by_r)
    figs = [equilibrium_figure(by_r[p.r], p.eq, f.slope, p.r, f.L, figure_path(out, p.r)) for p in f.per_r]
    return Section(TITLE, markdown(st, f), figs, checked(checks(f), f), f)
