"""Study 2: does the digital loop oscillate at the super-critical gain L = 100 > L_c+ = 94.4 (figures 6.4, 6.5)?

A factorial of sample rate x quantization x one-sample delay for ``r = 1, 1.01, 1.05``
(``configs/experiments/oscillation.yaml``) against the continuous loop, and at ``r = 1`` the same
with the switch model. :func:`run` simulates everything into :class:`Outcome` lists;
:func:`findings` reads which combinations oscillate and which effect alone is enough
(:class:`Findings`); :func:`markdown` and :func:`checks` print them.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from .._format import fmt
from ..thesis.checks import Check, Value
from .common import OSC_COUNTS, SWITCH, Run, Study, continuous, load_study, run_one
from .report import Section, checked, table

NAME = "oscillation"
TITLE = "Oscillation at the super-critical gain L = 100 (figures 6.4, 6.5)"
QUICK = (["simulation.t_end=40", "sweep.tail=15", "sweep.initial_conditions.list=[[0.5, 0.0, 0.0]]"],
         ["compensation.r=1.0,1.05", "sampling.rate=1000", "sampling.delay=0"])
SHORT = {"rest": "rest", "oscillation": "**osc**", "settling": "settling", "dither": "dither", "failed": "failed"}
CONTINUOUS = "continuous"  # the key of the continuous loop among the switch model's runs
Combo = tuple[float, float, int]  # a digital implementation: (rate Hz, quantization rad, delay samples)


# ------------------------------------------------------------------ running


@dataclass(frozen=True)
class Outcome:
    """One run: its :func:`~fricobs.studies.common.verdict`, max |x1| over the tail (rad) and whether the
    solver failed (then no steady state)."""

    verdict: str
    amp: float
    failed: bool = False

    @property
    def oscillates(self) -> bool:
        return self.verdict == "oscillation"

    @classmethod
    def of(cls, run: Run) -> Outcome:
        return cls(run.verdict, run.amp, run.failed)


@dataclass
class Runs:
    """Every run's :class:`Outcome`, one per initial state: ``sampled`` by ``(r, combo)``, ``continuous`` by
    ``r``, ``switch`` (r = 1, switch model) by combo or :data:`CONTINUOUS`; ``notes``: the continuous
    references' reruns."""

    sampled: dict[tuple, list[Outcome]]
    continuous: dict[float, list[Outcome]]
    switch: dict[Combo | str, list[Outcome]]
    notes: list[str]


def _combos(keys) -> list[Combo]:
    """The combinations of the sweep, fastest rate first, then without quantization and delay first."""
    return sorted({k[1:] for k in keys}, key=lambda c: (-c[0], c[1], c[2]))


def run(st: Study) -> Runs:
    """Simulate every point, the continuous loop for every r and (if r = 1 is swept) r = 1 with the switch model."""
    tail, ics = st.tail, st.ics
    sampled: dict[tuple, list[Outcome]] = {}
    for ov in st.points:
        key = (float(ov["compensation.r"]), float(ov["sampling.rate"]), float(ov["sampling.quantization"]),
               int(ov["sampling.delay"]))
        sampled.setdefault(key, []).append(Outcome.of(run_one(st.config(ov), tail)))
    rs = sorted({k[0] for k in sampled})
    refs = {r: [continuous(st, {"compensation.r": r, "simulation.x0": x0}) for x0 in ics] for r in rs}
    # the switch model where it may differ: exact compensation
    switch: dict[Combo | str, list[Outcome]] = {}
    if 1.0 in rs:
        for c in _combos(sampled):
            switch[c] = [Outcome.of(run_one(st.config({**SWITCH, "compensation.r": 1.0, "sampling.rate": c[0],
                                                       "sampling.quantization": c[1], "sampling.delay": c[2],
                                                       "simulation.x0": x0}), tail)) for x0 in ics]
        switch[CONTINUOUS] = [Outcome.of(run_one(st.config({**SWITCH, "sampling": None, "compensation.r": 1.0,
                                                            "simulation.x0": x0}), tail)) for x0 in ics]
    notes = sorted({run.note for runs in refs.values() for run in runs if run.note})
    return Runs(sampled, {r: [Outcome.of(x) for x in runs] for r, runs in refs.items()}, switch, notes)


# ------------------------------------------------------------------ findings


@dataclass(frozen=True)
class PerR:
    """What one r shows: the combinations that oscillate (in any initial state), whether the continuous loop
    does, and per effect (rate, quantization, delay) changed alone from the first combination, the
    combinations of it that oscillate (effects with none left out)."""

    r: float
    oscillating: tuple[Combo, ...]
    continuous: bool
    enough: tuple[tuple[str, tuple[Combo, ...]], ...]
    combinations: int

    @property
    def none(self) -> bool:
        """No combination and not the continuous loop oscillates."""
        return not self.oscillating and not self.continuous

    @property
    def every(self) -> bool:
        """Every combination and the continuous loop oscillate."""
        return len(self.oscillating) == self.combinations and self.continuous


@dataclass(frozen=True)
class SwitchRow:
    """r = 1 with the exact (event) model against the switch model: ``combo`` (None: the continuous loop)."""

    combo: Combo | None
    event: tuple[Outcome, ...]
    switch: tuple[Outcome, ...]

    @property
    def same(self) -> bool:
        """The same verdict from every initial state."""
        return [a.verdict for a in self.event] == [b.verdict for b in self.switch]


@dataclass(frozen=True)
class Findings:
    """What the study finds.

    ``rs``, ``combos``: the swept r and digital implementations (:func:`_combos` order); ``cells``: the
    outcomes by ``(r, *combo)``, ``continuous`` by r; ``notes``: the continuous references' reruns;
    ``per_r``: :class:`PerR`; ``switch``: :class:`SwitchRow` (empty without r = 1); ``nominal_oscillates``:
    some digital implementation oscillates at r = 1 (None: r = 1 not swept); ``over``: the r > 1;
    ``over_all_oscillate``: every combination oscillates for every r > 1.
    """

    rs: tuple[float, ...]
    combos: tuple[Combo, ...]
    cells: dict[tuple, tuple[Outcome, ...]]
    continuous: dict[float, tuple[Outcome, ...]]
    notes: tuple[str, ...]
    per_r: tuple[PerR, ...]
    switch: tuple[SwitchRow, ...]
    nominal_oscillates: bool | None
    over: tuple[float, ...]
    over_all_oscillate: bool

    def at(self, r: float) -> PerR:
        return self.per_r[self.rs.index(r)]


def _osc(outcomes) -> bool:
    return any(o.oscillates for o in outcomes)


def findings(runs: Runs) -> Findings:
    """The :class:`Findings` of the runs."""
    cells = {k: tuple(v) for k, v in runs.sampled.items()}
    rs = tuple(sorted({k[0] for k in cells}))
    combos = tuple(_combos(cells))
    base = combos[0]
    alone = {"rate": [c for c in combos if c[0] != base[0] and c[1:] == base[1:]],
             "quantization": [c for c in combos if c[1] != base[1] and (c[0], c[2]) == (base[0], base[2])],
             "delay": [c for c in combos if c[2] != base[2] and c[:2] == base[:2]]}
    per_r = []
    for r in rs:
        enough = tuple((name, tuple(c for c in cs if _osc(cells[(r, *c)]))) for name, cs in alone.items()
                       if any(_osc(cells[(r, *c)]) for c in cs))
        per_r.append(PerR(r, tuple(c for c in combos if _osc(cells[(r, *c)])), _osc(runs.continuous[r]), enough,
                          len(combos)))
    switch = tuple(SwitchRow(None if c == CONTINUOUS else c,
                             tuple(runs.continuous[1.0] if c == CONTINUOUS else cells[(1.0, *c)]), tuple(outcomes))
                   for c, outcomes in runs.switch.items())
    over = tuple(r for r in rs if r > 1.0)
    return Findings(rs=rs, combos=combos, cells=cells, continuous={r: tuple(v) for r, v in runs.continuous.items()},
                    notes=tuple(runs.notes), per_r=tuple(per_r), switch=switch,
                    nominal_oscillates=any(_osc(v) for k, v in cells.items() if k[0] == 1.0) if 1.0 in rs else None,
                    over=over, over_all_oscillate=all(_osc(cells[(r, *c)]) for r in over for c in combos))


# ------------------------------------------------------------------ prose


def _combo(c: Combo) -> str:
    return f"{fmt(c[0])} Hz" + (", q" if c[1] else "") + (", delay" if c[2] else "")


def _cell(outcomes) -> str:
    return " / ".join("failed" if o.failed else f"{SHORT[o.verdict]} {fmt(o.amp, 2)}" for o in outcomes)


def _label(combo: Combo | None) -> list[str]:
    if combo is None:
        return ["continuous", "-", "-"]
    return [fmt(combo[0], 3, missing="-"), "q" if combo[1] else "-", fmt(combo[2])]


def answer(p: PerR) -> str:
    """What r = ``p.r`` shows, in words."""
    if p.none:
        return (f"r = {fmt(p.r)}: no oscillation in any of the {fmt(p.combinations)} combinations nor the continuous "
                "loop: none of rate, quantization and delay, alone or combined, makes it")
    if p.every:
        return (f"r = {fmt(p.r)}: every combination oscillates, and so does the continuous loop: the "
                "over-compensation alone is enough, no digital effect is needed")
    enough = ", ".join(f"{name} ({', '.join(_combo(c) for c in cs)})" for name, cs in p.enough)
    return (f"r = {fmt(p.r)}: oscillation in {fmt(len(p.oscillating))} of {fmt(p.combinations)} combinations "
            f"({', '.join(_combo(c) for c in p.oscillating) or 'none'}); continuous: {fmt(p.continuous)}; "
            f"enough alone: {enough or 'none'}")


def _nominal(f: Findings) -> Value:
    # answer() starts with "r = 1:" as well; the doubled prefix is kept as the report has always printed it
    return Value(f.nominal_oscillates, shown="r = 1: " + (
        answer(f.at(1.0)) if f.nominal_oscillates else
        "no combination of rate, quantization and delay oscillates (rest within a count, or settling)"))


def _over(f: Findings) -> Value:
    return Value(f.over_all_oscillate, shown=", ".join(f"r = {fmt(r)}" for r in f.over) + (
        ": every combination oscillates (as the continuous loop does)" if f.over_all_oscillate else ": see the table"))


NOMINAL = Check(NAME, "oscillation at r = 1",
                "persistent oscillation at L = 100 > L_c with the nominal compensation (6.5)",
                get=_nominal, expect=True, why="no")
OVER = Check(NAME, "oscillation at r > 1",
             "the oscillation at L = 35, 100 is matched by the model with r = 1.01 .. 1.05 (6.4, 6.5)",
             get=_over, expect=True, basis="over-compensation, not the digital loop, causes it", why="partly")


def checks(f: Findings) -> list[Check]:
    """The thesis's observations this study answers: :data:`NOMINAL` if r = 1 is swept, :data:`OVER` if some
    r > 1 is."""
    return [c for c, swept in ((NOMINAL, f.nominal_oscillates is not None), (OVER, bool(f.over))) if swept]


def markdown(st: Study, f: Findings) -> list[str]:
    """The section's Markdown: the setup, the factorial's table, the answer and the switch model's check."""
    lines = [f"Config `{st.path.as_posix()}`: L = {fmt(st.base.observer.L)} (L_c+ = 94.4), exact stick/slip, initial "
             f"states {', '.join(fmt(x) for x in st.ics)}, t_end = {fmt(st.base.simulation.t_end, unit='s')}, "
             f"classified over the last {fmt(st.tail, unit='s')}. Cells: verdict per initial state and max |x1| over "
             f"the tail (rad); **osc** = persistent oscillation (engine: periodic, or unresolved without decay and "
             f"over {fmt(OSC_COUNTS)} counts peak to peak), settling = still decaying, dither = persistent motion "
             f"under {fmt(OSC_COUNTS)} counts, rest = the engine's rest_origin/rest_set.", ""]
    header = ["rate [Hz]", "quantization", "delay"] + [f"r = {fmt(r)}" for r in f.rs]
    rows = [_label(None) + [_cell(f.continuous[r]) for r in f.rs]]
    rows += [_label(c) + [_cell(f.cells[(r, *c)]) for r in f.rs] for c in f.combos]
    lines += table(header, rows, "---:|---|---:|" + "---|" * len(f.rs))
    if f.notes:
        lines += ["", "Continuous reference: " + "; ".join(f.notes) + "."]
    lines += ["", "**Answer.** " + "; ".join(answer(p) for p in f.per_r) + "."]
    if f.switch:
        rows = [_label(s.combo) + [_cell(s.event), _cell(s.switch), "same" if s.same else "**differs**"]
                for s in f.switch]
        differs = [" ".join(_label(s.combo)) for s in f.switch if not s.same]
        lines += ["", "Check with the switch model (eta = 1e-9) at r = 1:", ""]
        lines += table(["rate [Hz]", "quantization", "delay", "event (exact)", "switch", "verdict"], rows,
                       "---:|---|---:|---|---|---|")
        lines += ["", "The switch model " + (f"differs in: {'; '.join(differs)}." if differs else
                                             "gives the same verdicts as the exact model everywhere.")]
    return lines


# ------------------------------------------------------------------ the study


def study(out: Path, quick: bool = False, where: Path | None = None) -> Section:
    """Run the study (it writes no files): its report section with its :class:`Findings`."""
    st = load_study(NAME, QUICK if quick else None, where)
    f = findings(run(st))
    return Section(TITLE, markdown(st, f), [], checked(checks(f), f), f)
