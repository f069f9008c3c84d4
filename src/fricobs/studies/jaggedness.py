"""Study 1: the jaggedness of the estimate xh against L, the sample rate, quantization and noise (figures 6.3-6.5).

Metric: the rms of the sample-to-sample change of ``xh`` over the tail, against the closed-form count
size ``L q``. :func:`run` simulates the sweep of ``configs/experiments/jaggedness.yaml`` and measures
every point (:class:`Row`); :func:`findings` compares the rows (:class:`Findings`: plain numbers and
booleans); :func:`markdown` and :data:`CHECKS` print them; the figures draw the rows and the kept runs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from pathlib import Path

import matplotlib as mpl
import numpy as np

from .. import plots
from .._format import fmt
from ..thesis.checks import Check, Value
from .common import Q, Run, Study, continuous, figure, load_study, run_one, tail_mask, write_run
from .report import Section, checked, table

NAME = "jaggedness"
TITLE = "Jaggedness of the estimate (figures 6.3-6.5)"
# --quick: (--set overrides, --axis replacements)
QUICK = (["simulation.t_end=30", "sweep.tail=10"], ["observer.L=10,100", "sampling.rate=1000", "sampling.noise=0.0"])
NUMBERS = {10.0: "6.3", 35.0: "6.4", 100.0: "6.5"}  # the thesis's figure per L
NOMINAL_RATE = 1000.0  # Hz: the runs drawn in the figures


# ------------------------------------------------------------------ metrics


def jaggedness(xh, t=None, tail: float | None = None) -> float:
    """Jaggedness of an estimate: the rms of its sample-to-sample change.

    Parameters
    ----------
    xh : array_like
        The estimate ``xh_k`` at the samples, rad/s.
    t : array_like, optional
        The sample times ``t_k``, s; needed with ``tail``.
    tail : float, optional
        Use only the samples in the last ``tail`` seconds (the steady state).

    Returns
    -------
    float
        ``sqrt(mean((xh_{k+1} - xh_k)^2))`` over the selected samples, rad/s.

    Notes
    -----
    A count of the encoder moves ``y`` by ``q`` and so ``xh = z + L y`` by ``L q`` at once; if a
    count changes on a fraction ``p`` of the sample intervals, quantization alone contributes about
    ``L q sqrt(p)`` (:func:`count_prediction`).
    """
    xh = np.asarray(xh, dtype=float)
    if tail is not None:
        if t is None:
            raise ValueError("jaggedness: tail needs the sample times t")
        xh = xh[tail_mask(t, tail)]
    if xh.size < 2:
        raise ValueError("jaggedness: needs at least two samples")
    d = np.diff(xh)
    return float(np.sqrt(np.mean(d * d)))


def count_fraction(x1, q: float = Q) -> float:
    """Fraction of sample intervals in which the encoder count ``rint(x1 / q)`` of ``x1(t_k)`` changes."""
    counts = np.rint(np.asarray(x1, dtype=float) / q)
    return float(np.mean(np.diff(counts) != 0.0)) if counts.size > 1 else 0.0


def count_size(L: float, q: float = Q) -> float:
    """The step of the estimate for one encoder count, ``L q`` (rad/s)."""
    return L * q


def count_prediction(L: float, q: float, x1) -> float:
    """Closed-form jaggedness of quantization alone: the count size ``L q`` times ``sqrt(mean f (1 - f))``.

    Parameters
    ----------
    L : float
        Observer gain, 1/s: one count moves ``xh = z + L y`` by ``L q``.
    q : float
        Encoder resolution, rad per count.
    x1 : array_like
        The true position at the samples, rad.

    Returns
    -------
    float
        The rms of ``L (eps_{k+1} - eps_k)``, ``eps = y - x1`` the quantization error, predicted from the
        motion alone, rad/s.

    Notes
    -----
    With ``d = |x1_{k+1} - x1_k| / q`` counts moved in an interval and its fractional part ``f``, and the
    position within a count uniformly distributed, the count changes by ``floor(d) + 1`` with
    probability ``f`` and by ``floor(d)`` otherwise, so the quantization error changes by
    ``q (1 - f)`` or ``-q f``: mean 0, variance ``q^2 f (1 - f)``. For slow motion (``d < 1``) ``f`` is the
    probability ``p`` of a count change in the interval: the estimate jumps by ``L q`` on a fraction
    ``p`` of the samples, rms ``L q sqrt(p (1 - p))``; for fast motion the error is white with variance
    ``q^2 / 6``.
    """
    d = np.abs(np.diff(np.asarray(x1, dtype=float))) / q
    f = d - np.floor(d)
    return count_size(L, q) * math.sqrt(float(np.mean(f * (1.0 - f)))) if f.size else 0.0


def noise_prediction(L: float, sigma: float) -> float:
    """Jaggedness of white measurement noise alone: ``L (n_{k+1} - n_k)`` has rms ``sqrt(2) L sigma``."""
    return math.sqrt(2.0) * L * sigma


# ------------------------------------------------------------------ running


@dataclass(frozen=True)
class Row:
    """One point of the sweep, measured over the tail (a row of the study's table).

    Measured by :func:`measure`: ``L`` (1/s), ``rate`` (Hz), ``q`` (quantization, rad), ``noise`` (sigma,
    rad); ``J`` (jaggedness, rad/s), ``xh_rms`` (std of xh, rad/s), ``p`` (count-change fraction), ``Jq``
    (:func:`count_prediction`, rad/s), ``x1_max`` (max abs x1, rad), ``verdict``. Compared with the other
    points by :func:`compare`: ``J0`` (J of the same L and rate without quantization and noise),
    ``pred`` (the prediction sqrt(J0^2 + Jq^2 + 2 L^2 sigma^2), rad/s), ``ratio`` (J / pred); NaN until
    then, or where there is no such point.
    """

    L: float
    rate: float
    q: float
    noise: float
    J: float
    xh_rms: float
    p: float
    Jq: float
    x1_max: float
    verdict: str
    J0: float = math.nan
    pred: float = math.nan
    ratio: float = math.nan

    @property
    def key(self) -> tuple[float, float, float, float]:
        return (self.L, self.rate, self.q, self.noise)

    @property
    def roughness(self) -> float:
        """J / J0: the jaggedness beyond the smooth change per sample."""
        return self.J / self.J0

    @property
    def relative(self) -> float:
        """J / std(xh): the jaggedness relative to the size of the estimate."""
        return self.J / self.xh_rms


def measure(point: dict, run: Run, tail: float | None) -> Row:
    """The :class:`Row` of a run kept with its samples (``point``: its sweep overrides)."""
    t, x1, xh = run.samples["t"], run.samples["x1"], run.samples["xh"]
    sel = tail_mask(t, tail)
    L = float(point["observer.L"])
    return Row(L=L, rate=float(point["sampling.rate"]), q=float(point["sampling.quantization"]),
               noise=float(point["sampling.noise"]), J=jaggedness(xh[sel]), xh_rms=float(np.std(xh[sel])),
               p=count_fraction(x1[sel], Q), Jq=count_prediction(L, Q, x1[sel]), x1_max=float(np.max(np.abs(x1[sel]))),
               verdict=run.verdict)


@dataclass
class Runs:
    """What :func:`run` keeps: every point's :class:`Row` (in point order), the nominal runs' samples by
    ``(L, q, sigma)`` and the continuous references' samples by ``(L, r)``."""

    rows: list[Row]
    kept: dict[tuple[float, float, float], Run]
    continuous: dict[tuple[float, float], Run]


def run(st: Study, out: Path) -> Runs:
    """Simulate every point; write the nominal quantized runs and the continuous references to ``out/runs``.

    The nominal runs (1 kHz, or every run of a single rate) keep their samples for the figures; the
    continuous references (r = 1.01 and 1.05, exact model with the switch model as fallback) are the
    model curves of the projection figure.
    """
    runs_dir = out / "runs"
    runs_dir.mkdir(parents=True, exist_ok=True)
    one_rate = len({p["sampling.rate"] for p in st.points}) == 1
    rows, kept = [], {}
    for ov in st.points:
        L, q, sigma = float(ov["observer.L"]), float(ov["sampling.quantization"]), float(ov["sampling.noise"])
        nominal = float(ov["sampling.rate"]) == NOMINAL_RATE or one_rate
        r = run_one(st.config(ov), st.tail, keep="all" if nominal else "samples")
        if nominal and q > 0:  # a virtual measurement of figures 6.3-6.5: written for the projection figure
            what = "encoder" if sigma == 0.0 else "encoder-noise"
            write_run(runs_dir / f"sampled-L{fmt(L)}-{what}.h5", r)
        r.exp = None  # keep the samples only
        rows.append(measure(ov, r, st.tail))
        if nominal:
            kept[(L, q, sigma)] = r
        else:
            r.samples = None
    refs = {}
    for L in sorted({k[0] for k in kept}):
        for ratio in (1.01, 1.05):
            ref = continuous(st, {"observer.L": L, "compensation.r": ratio}, keep="all")
            write_run(runs_dir / f"continuous-L{fmt(L)}-r{fmt(ratio)}.h5", ref)
            ref.exp = None
            refs[(L, ratio)] = ref
    return Runs(rows, kept, refs)


# ------------------------------------------------------------------ findings


def compare(rows: list[Row]) -> list[Row]:
    """The rows with ``J0``, ``pred`` and ``ratio`` from the unquantized, noise-free point of each L and rate."""
    by = {r.key: r for r in rows}
    done = []
    for r in rows:
        clean = by.get((r.L, r.rate, 0.0, 0.0))
        J0 = clean.J if clean else math.nan
        extra = (r.Jq ** 2 if r.q > 0 else 0.0) + noise_prediction(r.L, r.noise) ** 2
        pred = math.sqrt(J0 ** 2 + extra)
        done.append(replace(r, J0=J0, pred=pred, ratio=r.J / pred if pred > 0 else math.nan))
    return done


@dataclass(frozen=True)
class Findings:
    """What the study finds, as numbers.

    ``rows``: every point (:class:`Row`, compared); ``Ls``, ``rates``: the swept values; ``mid``: the
    rate the answer reads (1 kHz if swept); at ``mid`` with the encoder alone, per L having that point:
    ``quantized_Ls``, ``roughness`` (J / J0), ``relative`` (J / std(xh)), and ``relative_clean`` (J /
    std(xh) without quantization); ``ratios``: J / prediction of every quantized, noise-free point;
    ``grows``: roughness and relative jaggedness both grow with L; ``explained``: every ratio within
    0.7 .. 1.3.
    """

    rows: tuple[Row, ...]
    Ls: tuple[float, ...]
    rates: tuple[float, ...]
    mid: float
    quantized_Ls: tuple[float, ...]
    roughness: tuple[float, ...]
    relative: tuple[float, ...]
    relative_clean: tuple[float, ...]
    ratios: tuple[float, ...]
    grows: bool
    explained: bool

    @property
    def agrees(self) -> bool:
        """Quantization alone explains the roughness, and it grows with L (as the thesis saw)."""
        return self.explained and self.grows

    @property
    def worst_error(self) -> float:
        """The largest relative error of the prediction, max |1 - J / prediction|."""
        return max(abs(1 - x) for x in self.ratios)


def _increasing(xs) -> bool:
    return all(b > a for a, b in zip(xs, xs[1:], strict=False))


def findings(rows: list[Row]) -> Findings:
    """The :class:`Findings` of the measured rows (:func:`measure`, compared or not)."""
    rows = compare(rows)
    by = {r.key: r for r in rows}
    Ls = tuple(sorted({r.L for r in rows}))
    rates = tuple(sorted({r.rate for r in rows}))
    mid = NOMINAL_RATE if NOMINAL_RATE in rates else rates[len(rates) // 2]
    qrows = [by[(L, mid, Q, 0.0)] for L in Ls if (L, mid, Q, 0.0) in by]
    crows = [by[(L, mid, 0.0, 0.0)] for L in Ls if (L, mid, 0.0, 0.0) in by]
    roughness = tuple(r.roughness for r in qrows)
    relative = tuple(r.relative for r in qrows)
    ratios = tuple(r.ratio for r in rows if r.q > 0 and r.noise == 0.0)
    return Findings(rows=tuple(rows), Ls=Ls, rates=rates, mid=mid, quantized_Ls=tuple(r.L for r in qrows),
                    roughness=roughness, relative=relative, relative_clean=tuple(r.relative for r in crows),
                    ratios=ratios, grows=len(qrows) > 1 and _increasing(roughness) and _increasing(relative),
                    explained=bool(ratios) and all(0.7 <= x <= 1.3 for x in ratios))


# ------------------------------------------------------------------ prose


def _virtual(f: Findings) -> str:
    if not (f.roughness and f.ratios):
        return "-"
    return (f"encoder alone, {fmt(f.mid)} Hz: roughness J / J0 = {fmt(f.roughness[0], 2)} -> "
            f"{fmt(f.roughness[-1], 2)} and J / std(xh) = {fmt(f.relative[0], 2)} -> {fmt(f.relative[-1], 2)} for "
            f"L = {fmt(f.Ls[0])} -> {fmt(f.Ls[-1])}; the count size L q ({fmt(count_size(f.Ls[0]), 2)} -> "
            f"{fmt(count_size(f.Ls[-1]), 2, unit='rad/s')}) predicts J within "
            f"{fmt(100 * f.worst_error, decimals=0, unit='%')}")


CHECKS = [
    Check(NAME, "why xh gets rougher with L",
          "xh more jagged at L = 35 than at 10, 'very noisy' at L = 100 (6.3-6.5); cause left open "
          "(unmodelled dynamics or noise), the disturbance looks deterministic",
          get=lambda f: Value(f.agrees, shown=_virtual(f)), expect=True,
          basis="quantization alone is enough", why="partly"),
]


def _cell(x, digits: int = 3) -> str:
    return fmt(x, digits, missing="-")


def _table_row(r: Row) -> list[str]:
    return [_cell(r.L), _cell(r.rate), "q" if r.q else "-", _cell(r.noise) if r.noise else "-", _cell(r.J),
            _cell(r.roughness) if r.J0 > 0 else "-", _cell(count_size(r.L)), _cell(r.p, 2), _cell(r.Jq),
            _cell(r.pred), _cell(r.ratio), _cell(r.relative), _cell(r.x1_max, 2), r.verdict]


def _join(xs, digits: int = 3) -> str:
    return ", ".join(fmt(x, digits) for x in xs)


def markdown(st: Study, f: Findings) -> list[str]:
    """The section's Markdown: the setup, the table of every point and the answer."""
    lines = [
        f"Config `{st.path.as_posix()}`: r = {fmt(st.base.compensation.r)} (the loop keeps oscillating, as the "
        f"setup did), x0 = {fmt(st.points[0]['simulation.x0'])}, t_end = {fmt(st.base.simulation.t_end, unit='s')}, "
        f"metrics over the last {fmt(st.tail, unit='s')}. J = rms of xh_(k+1) - xh_k; J0 = J of the same L and rate "
        "without quantization and noise; p = fraction of sample intervals in which the encoder count of x1(t_k) "
        "changes; L q = the jump of xh for one count (closed form); Jq = L q sqrt(mean f (1 - f)), the "
        "quantization part predicted from the count size and the motion (f = fractional part of the counts "
        "moved per interval; for slow motion f = p, a jump of L q on a fraction p of the samples); prediction = "
        "sqrt(J0^2 + Jq^2 [quantized] + 2 L^2 sigma^2 [noise]); ratio = J / prediction.", ""]
    header = ["L [1/s]", "rate [Hz]", "quantization", "noise sigma [rad]", "J [rad/s]", "J / J0", "L q [rad/s]",
              "p", "Jq [rad/s]", "prediction [rad/s]", "J / prediction", "J / std(xh)", "max abs x1 [rad]", "verdict"]
    rows = [_table_row(r) for r in sorted(f.rows, key=lambda r: r.key)]
    lines += table(header, rows, "---:|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|")
    lines += ["", f"**Answer.** J itself mixes the smooth change of xh per sample (J0, set by the cycle and the "
              f"rate) with the roughness. At {fmt(f.mid)} Hz with the encoder alone the roughness J / J0 is "
              + _join(f.roughness) + " and J / std(xh) " + _join(f.relative) + " for L = " + _join(f.Ls, 6)
              + " (unquantized: J / std(xh) " + _join(f.relative_clean) + "). "
              + (f"Over all quantized, noise-free runs J / prediction is {fmt(min(f.ratios), decimals=2)} .. "
                 f"{fmt(max(f.ratios), decimals=2)}: " if f.ratios else "")
              + ("the count size L q, on the samples where the count changes, accounts for the extra "
                 "roughness, and it grows in proportion to L while the smooth part does not: quantization alone "
                 "explains why the estimate gets rougher with L."
                 if f.agrees else
                 "the closed-form count size does not account for all of it (see the table).")
              + " The jump per count (L q) does not depend on the rate; the rate changes how many samples see "
              "a jump and the smooth change per sample, so J per sample falls with a faster rate while the "
              "visible steps of L q stay. White noise of one count adds sqrt(2) L sigma at every sample "
              "(larger than the encoder's effect) and spreads the projection out, unlike the deterministic "
              "quantization, which matches the thesis's remark that the disturbance looks deterministic."]
    return lines


# ------------------------------------------------------------------ figures


def jaggedness_figure(rows: list[Row], path: Path) -> Path:
    """J and J / std(xh) against L, per rate, with and without quantization and noise."""
    with mpl.rc_context(plots.STYLE):
        fig = figure(11.5, 4.6)
        left, right = fig.subplots(1, 2)
        rates = sorted({r.rate for r in rows})
        Ls = np.array(sorted({r.L for r in rows}))
        for i, rate in enumerate(rates):
            for q, sigma, ls, what in ((0.0, 0.0, ":", "no quantization"), (Q, 0.0, "-", "quantized"),
                                       (0.0, Q, "--", "noise"), (Q, Q, "-.", "quantized + noise")):
                sel = sorted((r for r in rows if r.rate == rate and r.q == q and r.noise == sigma),
                             key=lambda r: r.L)
                if not sel:
                    continue
                left.plot([r.L for r in sel], [r.J for r in sel], ls=ls, marker="o", ms=4, color=f"C{i}",
                          label=f"{fmt(rate)} Hz, {what}")
                if q > 0 and sigma == 0.0:
                    right.plot([r.L for r in sel], [r.relative for r in sel], marker="o", ms=4,
                               color=f"C{i}", label=f"{fmt(rate)} Hz, quantized")
                elif q == 0.0 and sigma == 0.0:
                    right.plot([r.L for r in sel], [r.relative for r in sel], ls=":", marker="o",
                               ms=4, color=f"C{i}", label=f"{fmt(rate)} Hz, no quantization")
        left.plot(Ls, Ls * Q, color="k", lw=2, alpha=0.5, label="count size $L q$")
        for ax in (left, right):
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.set_xlabel("$L$ [1/s]")
        left.set_ylabel(r"rms of $\hat{x}_{2,k+1} - \hat{x}_{2,k}$ [rad/s]")
        right.set_ylabel(r"jaggedness / std($\hat{x}_2$) [-]")
        left.set_title("jaggedness of the estimate over the tail")
        right.set_title("relative to the size of the estimate")
        left.legend(fontsize=6.5, ncol=2, loc="best")
        right.legend(fontsize=7, loc="best")
        fig.suptitle("Virtual experiment: jaggedness of $\\hat{x}_2$ (thesis figures 6.3-6.5), r = 1.01")
        return plots.save(fig, path)


def xh_time_figure(kept: dict, tail: float | None, path: Path) -> Path:
    """The estimate over the last 10 s of the nominal runs, one panel per L."""
    Ls = sorted({k[0] for k in kept})
    with mpl.rc_context(plots.STYLE):
        fig = figure(11.0, 2.4 + 2.2 * len(Ls))
        axes = np.atleast_1d(fig.subplots(len(Ls), 1, squeeze=False).ravel())
        for ax, L in zip(axes, Ls, strict=True):
            for (q, sigma), colour, what in (((0.0, 0.0), "C0", "no quantization"), ((Q, 0.0), "C3", "quantized"),
                                             ((Q, Q), "C2", "quantized + noise")):
                r = kept.get((L, q, sigma))
                if r is None:
                    continue
                t, xh = r.samples["t"], r.samples["xh"]
                window = t >= t[-1] - min(tail or 10.0, 10.0)
                ax.plot(t[window], xh[window], color=colour, lw=0.8, label=what)
            ax.set_ylabel(plots.XH)
            ax.set_title(f"L = {fmt(L)} 1/s: one count moves the estimate by L q = "
                         f"{fmt(count_size(L), 2, unit='rad/s')}")
            ax.legend(fontsize=7, loc="upper right")
        axes[-1].set_xlabel(plots.T)
        fig.suptitle("Estimate over the last 10 s at 1 kHz (thesis figures 6.3-6.5, left)")
        return plots.save(fig, path)


def projection_figure(st: Study, runs: Runs, path: Path) -> Path:
    """Figures 6.3-6.5 (right): the virtual measurements against the continuous model for r = 1.01 (1.05).

    The continuous runs are in ``out/runs`` beside the virtual measurements, so any of them can also be
    overlaid with ``fricobs plot A.h5 B.h5 --kind projection``.
    """
    Ls = sorted({k[0] for k in runs.kept})
    with mpl.rc_context(plots.STYLE):
        fig = figure(5.0 * len(Ls), 5.0)
        axes = np.atleast_1d(fig.subplots(1, len(Ls), squeeze=False)[0])
        for ax, L in zip(axes, Ls, strict=True):
            for ratio, ls in ((1.01, "-."), (1.05, "--")):
                s = runs.continuous[(L, ratio)].samples
                sel = tail_mask(s["t"], st.tail)
                ax.plot(s["x1"][sel], s["xh"][sel], ls=ls, color="k", lw=1.1,
                        label=f"model (5.7), continuous, r = {fmt(ratio)}")
            for (q, sigma), colour, what in (((Q, 0.0), "C3", "virtual measurement: 1 kHz, encoder"),
                                             ((Q, Q), "C2", "same + noise of one count")):
                r = runs.kept.get((L, q, sigma))
                if r is None:
                    continue
                sel = tail_mask(r.samples["t"], st.tail)
                ax.plot(r.samples["y"][sel], r.samples["xh"][sel], color=colour, lw=0.7, label=what,
                        zorder=1 if sigma else 2)
            ax.set_title(f"L = {fmt(L)} 1/s (thesis figure {NUMBERS.get(L, '-')})")
            ax.set_xlabel("$x_1$ (measured) [rad]")
            ax.set_ylabel(plots.XH)
        axes[0].legend(fontsize=7, loc="best")
        fig.suptitle(f"Projection on $x_2 = 0$ over the last {fmt(st.tail, unit='s')}, "
                     f"r = {fmt(st.base.compensation.r)} for the virtual measurements (thesis figures 6.3-6.5, right)")
        return plots.save(fig, path)


# ------------------------------------------------------------------ the study


def study(out: Path, quick: bool = False, where: Path | None = None) -> Section:
    """Run the study into ``out``: its runs, figures and report section (with its :class:`Findings`)."""
    st = load_study(NAME, QUICK if quick else None, where)
    runs = run(st, out)
    f = findings(runs.rows)
    figs = [jaggedness_figure(list(f.rows), out / "jaggedness.png"),
            xh_time_figure(runs.kept, st.tail, out / "xh-time.png"),
            projection_figure(st, runs, out / "fig-6.3-6.5-projection.png")]
    return Section(TITLE, markdown(st, f), figs, checked(CHECKS, f), f)
