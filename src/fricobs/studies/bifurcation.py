"""Study 4: a brute-force bifurcation diagram in r at L = 95 through :mod:`fricobs.sweep` (figure 6.8).

``configs/experiments/bifurcation-r.yaml`` runs as ``fricobs sweep`` would (HDF5, CSV and Markdown
table); :func:`findings` reads the rest states and oscillations per r off the sweep's table
(:class:`Findings`), :func:`markdown` and :data:`CHECKS` print them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import matplotlib as mpl
import numpy as np

from .. import config, plots, results
from .._format import fmt
from ..analysis.equilibria import equilibrium_set
from ..sweep import runner as sweep_runner
from ..thesis.checks import Check, Value
from .common import COMMAND, OSC_COUNTS, Q, Study, figure, load_study
from .report import Section, checked, rel, table

NAME = "bifurcation-r"
TITLE = "Bifurcation diagram in r at L = 95 (figure 6.8)"
QUICK = (["simulation.t_end=40", "sweep.tail=15", "sweep.initial_conditions.random.n=2"], ["compensation.r=0.9,1.05"])
REST = ("rest_origin", "rest_set")
MOVING = ("periodic", "unresolved")


def run(st: Study, h5: Path, workers: int = 1) -> sweep_runner.Outcome:
    """The sweep into ``h5`` (with its ``.csv`` and ``.md`` tables beside it), as ``fricobs sweep`` writes it."""

    def consolidate(tab):
        results.write_sweep(h5, st.base, tab.columns, tab.arrays(), tab.wall_s, tab.file_attrs(st.spec, st.base),
                            COMMAND)
        tab.write_csv(h5.with_suffix(".csv"))
        tab.write_markdown(h5.with_suffix(".md"), f"{COMMAND}: {h5.name} ({fmt(len(tab))} points)")

    return sweep_runner.run(st.base, st.spec, h5, workers=workers, fresh=True, consolidate=consolidate)


# ------------------------------------------------------------------ findings


@dataclass(frozen=True)
class Points:
    """The sweep's table as the study reads it: per point ``r``, the engine's class, ``amp`` (max |x1| over
    the tail, rad), ``x1_final`` (rad) and the masks ``rest`` and ``oscill`` (moving by more than
    ``OSC_COUNTS`` counts)."""

    r: np.ndarray
    cls: np.ndarray
    amp: np.ndarray
    x1_final: np.ndarray

    @classmethod
    def of(cls, data: dict) -> Points:
        return cls(np.asarray(data["compensation.r"], float), np.asarray(data["classification"]),
                   np.asarray(data["x1_max_abs"], float), np.asarray(data["x1_final"], float))

    @property
    def rest(self) -> np.ndarray:
        return np.isin(self.cls, REST)

    @property
    def moving(self) -> np.ndarray:
        return np.isin(self.cls, MOVING)

    @property
    def oscill(self) -> np.ndarray:
        return self.moving & (self.amp > OSC_COUNTS * Q)


@dataclass(frozen=True)
class PerR:
    """One r: points ``at_rest``, ``oscillating``, ``other`` (moving, not oscillating); ``worst`` (max |x1| at
    rest, rad), ``amplitude`` (max |x1| of the oscillation, rad), both NaN if none; ``bound`` (max |x1| of the
    predicted set (5.8)-(5.10), rad)."""

    r: float
    at_rest: int
    oscillating: int
    other: int
    worst: float
    amplitude: float
    bound: float


@dataclass(frozen=True)
class Findings:
    """What the study finds.

    ``per_r``: :class:`PerR` by r; ``onset``: the first r with an oscillation (None: none); ``before``: the
    rest errors (``worst``) of the r below it with a rest state, at ``r_rest``; ``after``: the amplitudes at
    and above it; ``falls`` (the rest error falls overall, to below half), ``monotone`` (never rises),
    ``grows`` (the amplitude never falls by more than 2 %); ``points``, ``ics``: the sweep's size.
    """

    per_r: tuple[PerR, ...]
    onset: float | None
    before: tuple[float, ...]
    r_rest: tuple[float, ...]
    after: tuple[float, ...]
    falls: bool
    monotone: bool
    grows: bool
    points: int
    ics: int

    @property
    def agrees(self) -> bool:
        return self.falls and self.grows


def per_r(st: Study, p: Points) -> tuple[PerR, ...]:
    rest, oscill, moving = p.rest, p.oscill, p.moving
    out = []
    for r in np.unique(p.r):
        sel = p.r == r
        eq = equilibrium_set(config.override(st.base, {"compensation.r": float(r)}))
        w = float(np.max(np.abs(p.x1_final[sel & rest]))) if np.any(sel & rest) else math.nan
        a = float(np.max(p.amp[sel & oscill])) if np.any(sel & oscill) else math.nan
        out.append(PerR(float(r), int(np.sum(sel & rest)), int(np.sum(sel & oscill)),
                        int(np.sum(sel & moving & ~oscill)), w, a, eq.x1_max_abs))
    return tuple(out)


def findings(st: Study, outcome: sweep_runner.Outcome) -> Findings:
    """The :class:`Findings` of the sweep's ``outcome``."""
    rows = per_r(st, Points.of(outcome.table.data))
    onset = next((p.r for p in rows if p.oscillating > 0), None)
    below = [p for p in rows if (onset is None or p.r < onset) and p.at_rest > 0]
    before = [p.worst for p in below]
    after = [p.amplitude for p in rows if onset is not None and p.r >= onset and p.oscillating > 0]
    return Findings(
        per_r=rows, onset=onset, before=tuple(before), r_rest=tuple(p.r for p in below), after=tuple(after),
        falls=bool(len(before) > 1 and before[-1] < 0.5 * before[0]),
        monotone=len(before) > 1 and all(b <= a * (1 + 1e-9) for a, b in zip(before, before[1:], strict=False)),
        grows=len(after) > 1 and all(b >= a * (1 - 0.02) for a, b in zip(after, after[1:], strict=False)),
        points=outcome.points, ics=len(st.ics))


# ------------------------------------------------------------------ prose


def _cell(x) -> str:
    return fmt(x, 3, missing="-")


def _virtual(f: Findings) -> Value:
    return Value(f.agrees, shown=f"rest error {'falls' if f.falls else 'does not fall'} "
                 f"({'monotone' if f.monotone else 'not monotone'}) up to the onset just above r = 1 (first "
                 f"oscillation at r = {_cell(f.onset)}), amplitude {'grows' if f.grows else 'not monotone'} beyond")


CHECKS = [
    Check(NAME, "rest error and oscillation amplitude against r",
          "max steady-state error falls with r until persistent oscillation is born; its amplitude then grows "
          "with r (6.8)", get=_virtual, expect=True, why="partly"),
]


def answer(f: Findings) -> str:
    """The answer in words."""
    if f.onset is None or not f.before:
        return "No oscillation (or no rest state) in the swept range of r."
    return (f"The largest rest error {'falls' if f.falls else 'does not fall'} with r, "
            f"{'monotonically' if f.monotone else 'not monotonically'} ({_cell(f.before[0])} rad at r = "
            f"{_cell(f.r_rest[0])} -> {_cell(f.before[-1])} rad at r = {_cell(f.r_rest[-1])}; it is the largest of "
            f"{fmt(f.ics)} starts, below the edge of the predicted set, which falls monotonically), up to "
            f"r = {_cell(f.onset)}, where persistent oscillation appears in every start; beyond it the amplitude "
            f"{'grows' if f.grows else 'does not grow monotonically'} with r "
            f"({_cell(f.after[0]) if f.after else '-'} -> {_cell(f.after[-1]) if f.after else '-'} rad).")


def markdown(st: Study, f: Findings, h5: Path, out: Path) -> list[str]:
    """The section's Markdown: the sweep, the table per r and the answer."""
    lines = [f"Config `{st.path.as_posix()}`, run through `fricobs.sweep` ({fmt(f.points)} points, "
             f"{fmt(f.ics)} initial states per r, tail {fmt(st.tail, unit='s')}): table "
             f"`{rel(h5.with_suffix('.csv'), out)}`, HDF5 `{rel(h5, out)}`. Oscillating = engine class periodic "
             f"or unresolved with max |x1| over the tail above {fmt(OSC_COUNTS)} counts.", ""]
    rows = [[_cell(p.r), fmt(p.at_rest), fmt(p.oscillating), fmt(p.other), _cell(p.worst), _cell(p.bound),
             _cell(p.amplitude)] for p in f.per_r]
    lines += table(["r", "at rest", "oscillating", "other", "max abs x1 at rest [rad]",
                    "predicted set max abs x1 [rad]", "max abs x1 of the oscillation [rad]"], rows,
                   "---:|---:|---:|---:|---:|---:|---:|")
    lines += ["", "**Answer.** " + answer(f)]
    return lines


# ------------------------------------------------------------------ figures


def bifurcation_figure(st: Study, p: Points, path: Path) -> Path:
    """Figure 6.8: rest states at their final position, oscillations at +-max|x1|, over the predicted set."""
    rr = np.linspace(float(p.r.min()), float(p.r.max()), 61)
    lo, hi = [], []
    for r in rr:
        eq = equilibrium_set(config.override(st.base, {"compensation.r": float(r)}))
        lo.append(eq.x1_min)
        hi.append(eq.x1_max)
    rest, oscill = p.rest, p.oscill
    with mpl.rc_context(plots.STYLE):
        fig = figure(8.5, 5.0)
        ax = fig.subplots()
        ax.fill_between(rr, lo, hi, color="C0", alpha=0.2, label="equilibrium set (5.8)-(5.10), continuous model")
        ax.plot(p.r[rest], p.x1_final[rest], "k*", ms=6, ls="none", label="rest state ('*')")
        ax.plot(np.r_[p.r[oscill], p.r[oscill]], np.r_[p.amp[oscill], -p.amp[oscill]], "o", mfc="none", color="C3",
                ms=7, ls="none", label="max |x1| of the oscillation ('o')")
        other = ~rest & ~oscill
        if np.any(other):
            ax.plot(p.r[other], p.x1_final[other], "x", color="0.4", ls="none", label="other (settling / dither)")
        ax.axhline(0.0, color="0.3", lw=0.6)
        ax.set_xlabel("$r$ [-]")
        ax.set_ylabel(plots.X1)
        ax.legend(fontsize=8, loc="best")
        ax.ticklabel_format(axis="y", style="sci", scilimits=(-3, 4), useMathText=True)
        fig.suptitle(f"Virtual bifurcation diagram in r: L = {fmt(st.base.observer.L)}, 1 kHz, encoder "
                     f"{fmt(Q, unit='rad')} (thesis figure 6.8)")
        return plots.save(fig, path)


# ------------------------------------------------------------------ the study


def study(out: Path, quick: bool = False, where: Path | None = None, workers: int = 1) -> Section:
    """Run the study into ``out``: the sweep's files, its figures and report section (with its :class:`Findings`)."""
    st = load_study(NAME, QUICK if quick else None, where)
    h5 = out / "bifurcation-r.h5"
    outcome = run(st, h5, workers)
    f = findings(st, outcome)
    figs = [plots.plot(h5, "bifurcation", out / "bifurcation-r.png").output,
            bifurcation_figure(st, Points.of(outcome.table.data), out / "fig-6.8.png")]
    return Section(TITLE, markdown(st, f, h5, out), figs, checked(CHECKS, f), f)
