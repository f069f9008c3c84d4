"""Virtual experiments of thesis chapter 6 on the sampled-data loop (``make experiments``).

The thesis's chapter 6 ran the controller on a dSPACE board with an incremental encoder
(3.835e-5 rad per count at the link) and could only measure the position and the estimate. Four
studies repeat those experiments on the digital loop of DESIGN.md section 7, each from one config in
``configs/experiments/`` (an ordinary config with a ``sweep:`` section, so each also runs with
``fricobs sweep``):

* ``jaggedness``: the rms of the sample-to-sample change of the estimate over the tail against the
  observer gain, the sample rate, quantization and noise, beside the closed-form count size ``L q``
  (figures 6.3-6.5);
* ``oscillation``: at ``L = 100 > L_c+ = 94.4``, a factorial of sample rate x quantization x delay for
  ``r = 1, 1.01, 1.05`` against the continuous loop (figures 6.4, 6.5);
* ``equilibrium-sets``: rest states from many initial states at ``L = 95`` for ``r = 0.8`` and
  ``r = 0``, against the line (5.9) and the equilibrium set (5.8)-(5.10) (figures 6.6, 6.7);
* ``bifurcation-r``: a brute-force bifurcation diagram in ``r`` through :mod:`fricobs.sweep`
  (figure 6.8).

``python -m fricobs.studies.sampled --out results/experiments`` runs them and writes
``REPORT.md`` with the figures, the HDF5 runs drawn in them and the sweep's table; ``--quick`` runs
a reduced version of every study (for tests). This module imports the API only (config, experiment,
results, plots, sweep), never the CLI or rich.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import matplotlib as mpl
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from .. import __version__, config, experiment, plots, results
from ..analysis.equilibria import equilibrium_set
from ..analysis.measured import measured as measured_signals
from ..errors import RunError
from ..sweep import runner as sweep_runner
from ..sweep import spec as sweep_spec

Q = 3.835e-5  # rad per encoder count at the link (thesis chapter 6)
OSC_COUNTS = 10  # motion over the tail smaller than this many counts (peak to peak) is "dither"
DECAY = 0.5  # an unresolved tail whose second half moves less than DECAY x the first half is "settling"
COMMAND = "python -m fricobs.studies.sampled"
STUDIES = ("jaggedness", "oscillation", "equilibrium-sets", "bifurcation-r")
SWITCH = {"friction.treatment": "switch", "friction.eta": 1e-9}  # the thesis's band model, for the checks
# continuous references with the exact model: approaching the origin, its stick/slip phases accumulate
# (ever shorter phases); a small step budget turns that into a quick failure and the switch model reruns it
CONTINUOUS_STEPS = 200_000

# --quick: (--set overrides, --axis replacements) per study; every section is still produced
QUICK = {
    "jaggedness": (["simulation.t_end=30", "sweep.tail=10"],
                   ["observer.L=10,100", "sampling.rate=1000", "sampling.noise=0.0"]),
    "oscillation": (["simulation.t_end=40", "sweep.tail=15", "sweep.initial_conditions.list=[[0.5, 0.0, 0.0]]"],
                    ["compensation.r=1.0,1.05", "sampling.rate=1000", "sampling.delay=0"]),
    "equilibrium-sets": (["simulation.t_end=10", "sweep.tail=3", "sweep.initial_conditions.random.n=3"], []),
    "bifurcation-r": (["simulation.t_end=40", "sweep.tail=15", "sweep.initial_conditions.random.n=2"],
                      ["compensation.r=0.9,1.05"]),
}


# ------------------------------------------------------------------ metrics


def tail_mask(t, tail: float | None) -> np.ndarray:
    """Boolean mask of the samples in the last ``tail`` seconds of ``t`` (all samples for ``None``)."""
    t = np.asarray(t, dtype=float)
    if tail is None:
        return np.ones(t.shape, dtype=bool)
    return t >= t[-1] - tail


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


def verdict(classification: str, t, x1, tail: float | None, q: float = Q) -> str:
    """Refine the engine's classification of a run into ``rest``, ``oscillation``, ``settling`` or ``dither``.

    ``rest`` is the engine's ``rest_origin`` / ``rest_set``. Otherwise the motion of ``x1`` over the
    tail is compared in its two halves: ``settling`` if the second half moves less than ``DECAY``
    times the first, ``dither`` if it keeps moving by less than ``OSC_COUNTS`` encoder counts peak to
    peak, else ``oscillation`` (a quantized limit cycle is persistent but not exactly periodic, so
    the engine calls it ``unresolved``).
    """
    if classification in ("rest_origin", "rest_set"):
        return "rest"
    if classification == "failed":
        return "failed"
    t = np.asarray(t, dtype=float)
    x1 = np.asarray(x1, dtype=float)
    sel = tail_mask(t, tail)
    ts, xs = t[sel], x1[sel]
    mid = ts[0] + 0.5 * (ts[-1] - ts[0])
    first, second = np.ptp(xs[ts < mid]), np.ptp(xs[ts >= mid])
    if classification != "periodic" and second < DECAY * first:
        return "settling"
    if second < OSC_COUNTS * q:
        return "dither"
    return "oscillation"


# ------------------------------------------------------------------ configs and runs


def config_dir() -> Path:
    """``configs/experiments`` (:func:`fricobs.config.project_configs`)."""
    return config.project_configs("experiments")


@dataclass
class Study:
    """One study's config: the base config and its expanded sweep spec."""

    name: str
    base: config.Config
    spec: sweep_spec.Spec
    path: Path

    @property
    def points(self) -> list[dict]:
        return self.spec.points(self.base)

    @property
    def tail(self) -> float | None:
        return self.spec.tail


def load_study(name: str, quick: bool = False, where: Path | None = None) -> Study:
    """Load ``configs/experiments/NAME.yaml`` (with the reduced axes of :data:`QUICK` if ``quick``)."""
    path = Path(where or config_dir()) / f"{name}.yaml"
    sets, axes = QUICK[name] if quick else ([], [])
    base, sections = config.load_with_sections(path, sets, ("sweep",))
    spec = sweep_spec.parse(sections["sweep"], base, extra_axes=[sweep_spec.parse_axis_option(a) for a in axes])
    sweep_spec.validate(base, spec)
    return Study(name, base, spec, path)


@dataclass
class Run:
    """One finished run, kept small: its config, steady state, verdict and what the report needs.

    ``samples`` (``t``, ``y``, ``x1``, ``xh`` at the samples, or along the dense output of a
    continuous run) and ``exp`` (the whole experiment) are kept only on request: a 200 s run at 4 kHz
    holds about a million dense rows.
    """

    cfg: config.Config
    steady: object | None
    verdict: str
    note: str = ""
    amp: float = math.nan  # max |x1| over the tail
    samples: dict | None = None
    exp: experiment.Experiment | None = None


def measured(traj) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(t, y, x1, xh)``: the samples of a sampled run, else the dense output (``y = x1``)."""
    m = measured_signals(traj.t, traj.x, traj.layout, traj.samples)
    return m.t, m.y, m.x1, m.xh


def run_one(cfg, tail: float | None, fallback: dict | None = None, keep: str = "none") -> Run:
    """Run ``cfg`` and give it a :func:`verdict`; on a solver failure retry with ``fallback`` overrides.

    Parameters
    ----------
    cfg : fricobs.config.Config
        The run.
    tail : float or None
        Seconds at the end for the steady state (None: the second half).
    fallback : dict, optional
        Overrides for a second attempt if the first fails (:class:`~fricobs.errors.RunError`).
    keep : {"none", "samples", "all"}
        Keep nothing but the verdict, also ``t, y, x1, xh``, or also the whole experiment.

    Returns
    -------
    Run
    """
    note = ""
    try:
        exp = experiment.run(cfg, tail=tail)
    except RunError as exc:
        if fallback is None:
            return Run(cfg, None, "failed", note=str(exc))
        note = f"{exc} -> rerun with {', '.join(f'{k}={v}' for k, v in fallback.items())}"
        cfg = config.override(cfg, fallback)
        exp = experiment.run(cfg, tail=tail)
    t, y, x1, xh = measured(exp.trajectory)
    run = Run(cfg, exp.steady, verdict(exp.steady.classification, t, x1, tail), note=note,
              amp=float(np.max(np.abs(x1[tail_mask(t, tail)]))))
    if keep in ("samples", "all"):
        run.samples = {"t": t.copy(), "y": y.copy(), "x1": x1.copy(), "xh": xh.copy()}
    if keep == "all":
        run.exp = exp
    return run


def _g(x, digits: int = 3) -> str:
    """A number for a table: ``-`` for None/NaN, else ``digits`` significant digits."""
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "-"
    return f"{x:.{digits}g}"


def _table(header: list[str], rows: list[list], align: str | None = None) -> list[str]:
    align = align or ("---|" * len(header))
    return ["| " + " | ".join(header) + " |", "|" + align] + ["| " + " | ".join(str(c) for c in r) + " |"
                                                              for r in rows]


def _figure(width: float, height: float) -> Figure:
    fig = Figure(figsize=(width, height), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


@dataclass
class Section:
    """One study's part of the report: Markdown lines, figures written, findings for the summary."""

    title: str
    lines: list[str]
    figures: list[Path]
    findings: list[tuple[str, str, str]]  # (thesis observation, virtual experiment, agree?)
    seconds: float = 0.0


def _rel(path: Path, out: Path) -> str:
    return path.relative_to(out).as_posix()


# ------------------------------------------------------------------ study 1: jaggedness


def study_jaggedness(out: Path, quick: bool = False, where: Path | None = None) -> Section:
    """Jaggedness of xh against L, the sample rate, quantization and noise (figures 6.3-6.5)."""
    st = load_study("jaggedness", quick, where)
    rows, kept = [], {}
    runs_dir = out / "runs"
    runs_dir.mkdir(parents=True, exist_ok=True)
    one_rate = len({p["sampling.rate"] for p in st.points}) == 1
    for ov in st.points:
        L, rate = float(ov["observer.L"]), float(ov["sampling.rate"])
        q, sigma = float(ov["sampling.quantization"]), float(ov["sampling.noise"])
        nominal = rate == 1000.0 or one_rate  # the runs drawn in the figures
        run = run_one(config.override(st.base, ov), st.tail, keep="all" if nominal else "samples")
        if nominal and q > 0:  # a virtual measurement of figures 6.3-6.5: written for the projection figure
            what = "encoder" if sigma == 0.0 else "encoder-noise"
            results.write_simulation(runs_dir / f"sampled-L{L:g}-{what}.h5", run.exp.trajectory, run.cfg,
                                     run.exp.summary, COMMAND)
        run.exp = None  # keep the samples only
        t, x1, xh = run.samples["t"], run.samples["x1"], run.samples["xh"]
        sel = tail_mask(t, st.tail)
        row = {"L": L, "rate": rate, "q": q, "noise": sigma, "J": jaggedness(xh[sel]),
               "xh_rms": float(np.std(xh[sel])), "p": count_fraction(x1[sel], Q), "verdict": run.verdict,
               "x1_max": float(np.max(np.abs(x1[sel]))), "Jq": count_prediction(L, Q, x1[sel])}
        rows.append(row)
        if nominal:
            kept[(L, q, sigma)] = run
        else:
            run.samples = None
    by = {(r["L"], r["rate"], r["q"], r["noise"]): r for r in rows}
    for r in rows:
        clean = by.get((r["L"], r["rate"], 0.0, 0.0))
        r["J0"] = clean["J"] if clean else math.nan
        extra = (r["Jq"] ** 2 if r["q"] > 0 else 0.0) + noise_prediction(r["L"], r["noise"]) ** 2
        r["pred"] = math.sqrt(r["J0"] ** 2 + extra)
        r["ratio"] = r["J"] / r["pred"] if r["pred"] > 0 else math.nan
    figs = [_jaggedness_figure(rows, out / "jaggedness.png")]
    figs.append(_xh_time_figure(kept, st.tail, out / "xh-time.png"))
    figs += _projection_figures(st, kept, out)

    Ls = sorted({r["L"] for r in rows})
    rates = sorted({r["rate"] for r in rows})
    lines = [
        f"Config `{st.path.as_posix()}`: r = {st.base.compensation.r:g} (the loop keeps oscillating, as the "
        f"setup did), x0 = {st.points[0]['simulation.x0']}, t_end = {st.base.simulation.t_end:g} s, metrics over "
        f"the last {st.tail:g} s. J = rms of xh_(k+1) - xh_k; J0 = J of the same L and rate without "
        "quantization and noise; p = fraction of sample intervals in which the encoder count of x1(t_k) "
        "changes; L q = the jump of xh for one count (closed form); Jq = L q sqrt(mean f (1 - f)), the "
        "quantization part predicted from the count size and the motion (f = fractional part of the counts "
        "moved per interval; for slow motion f = p, a jump of L q on a fraction p of the samples); prediction = "
        "sqrt(J0^2 + Jq^2 [quantized] + 2 L^2 sigma^2 [noise]); ratio = J / prediction.", ""]
    header = ["L [1/s]", "rate [Hz]", "quantization", "noise sigma [rad]", "J [rad/s]", "J / J0", "L q [rad/s]",
              "p", "Jq [rad/s]", "prediction [rad/s]", "J / prediction", "J / std(xh)", "max abs x1 [rad]", "verdict"]
    table = []
    for r in sorted(rows, key=lambda r: (r["L"], r["rate"], r["q"], r["noise"])):
        table.append([_g(r["L"]), _g(r["rate"]), "q" if r["q"] else "-", _g(r["noise"]) if r["noise"] else "-",
                      _g(r["J"]), _g(r["J"] / r["J0"]) if r["J0"] > 0 else "-", _g(count_size(r["L"])),
                      _g(r["p"], 2), _g(r["Jq"]), _g(r["pred"]), _g(r["ratio"]), _g(r["J"] / r["xh_rms"]),
                      _g(r["x1_max"], 2), r["verdict"]])
    lines += _table(header, table, "---:|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|")
    # the answer, from the numbers
    mid = 1000.0 if 1000.0 in rates else rates[len(rates) // 2]
    qrows = [by[(L, mid, Q, 0.0)] for L in Ls if (L, mid, Q, 0.0) in by]
    crow = [by[(L, mid, 0.0, 0.0)] for L in Ls if (L, mid, 0.0, 0.0) in by]
    rough_q = [r["J"] / r["J0"] for r in qrows]
    rel_q = [r["J"] / r["xh_rms"] for r in qrows]
    rel_c = [r["J"] / r["xh_rms"] for r in crow]
    grows_q = len(qrows) > 1 and all(b > a for a, b in zip(rough_q, rough_q[1:], strict=False)) and \
        all(b > a for a, b in zip(rel_q, rel_q[1:], strict=False))
    ratios = [r["ratio"] for r in rows if r["q"] > 0 and r["noise"] == 0.0]
    explained = bool(ratios) and all(0.7 <= x <= 1.3 for x in ratios)
    lines += ["", f"**Answer.** J itself mixes the smooth change of xh per sample (J0, set by the cycle and the "
              f"rate) with the roughness. At {mid:g} Hz with the encoder alone the roughness J / J0 is "
              + ", ".join(f"{x:.3g}" for x in rough_q) + " and J / std(xh) "
              + ", ".join(f"{x:.3g}" for x in rel_q) + " for L = " + ", ".join(f"{L:g}" for L in Ls)
              + " (unquantized: J / std(xh) " + ", ".join(f"{x:.3g}" for x in rel_c) + "). "
              + (f"Over all quantized, noise-free runs J / prediction is {min(ratios):.2f} .. {max(ratios):.2f}: "
                 if ratios else "")
              + ("the count size L q, on the samples where the count changes, accounts for the extra "
                 "roughness, and it grows in proportion to L while the smooth part does not: quantization alone "
                 "explains why the estimate gets rougher with L."
                 if explained and grows_q else
                 "the closed-form count size does not account for all of it (see the table).")
              + " The jump per count (L q) does not depend on the rate; the rate changes how many samples see "
              "a jump and the smooth change per sample, so J per sample falls with a faster rate while the "
              "visible steps of L q stay. White noise of one count adds sqrt(2) L sigma at every sample "
              "(larger than the encoder's effect) and spreads the projection out, unlike the deterministic "
              "quantization, which matches the thesis's remark that the disturbance looks deterministic."]
    thesis = ("xh more jagged at L = 35 than at 10, 'very noisy' at L = 100 (6.3-6.5); cause left open "
              "(unmodelled dynamics or noise), the disturbance looks deterministic")
    virtual = (f"encoder alone, {mid:g} Hz: roughness J / J0 = {rough_q[0]:.2g} -> {rough_q[-1]:.2g} and "
               f"J / std(xh) = {rel_q[0]:.2g} -> {rel_q[-1]:.2g} for L = {Ls[0]:g} -> {Ls[-1]:g}; the count size "
               f"L q ({count_size(Ls[0]):.2g} -> {count_size(Ls[-1]):.2g} rad/s) predicts J within "
               f"{100 * max(abs(1 - x) for x in ratios):.0f} %" if qrows and ratios else "-")
    findings = [(thesis, virtual, "yes: quantization alone is enough" if explained and grows_q else "partly")]
    return Section("Jaggedness of the estimate (figures 6.3-6.5)", lines, figs, findings)


def _jaggedness_figure(rows: list[dict], path: Path) -> Path:
    with mpl.rc_context(plots.STYLE):
        fig = _figure(11.5, 4.6)
        left, right = fig.subplots(1, 2)
        rates = sorted({r["rate"] for r in rows})
        Ls = np.array(sorted({r["L"] for r in rows}))
        for i, rate in enumerate(rates):
            for q, sigma, ls, what in ((0.0, 0.0, ":", "no quantization"), (Q, 0.0, "-", "quantized"),
                                       (0.0, Q, "--", "noise"), (Q, Q, "-.", "quantized + noise")):
                sel = sorted((r for r in rows if r["rate"] == rate and r["q"] == q and r["noise"] == sigma),
                             key=lambda r: r["L"])
                if not sel:
                    continue
                left.plot([r["L"] for r in sel], [r["J"] for r in sel], ls=ls, marker="o", ms=4, color=f"C{i}",
                          label=f"{rate:g} Hz, {what}")
                if q > 0 and sigma == 0.0:
                    right.plot([r["L"] for r in sel], [r["J"] / r["xh_rms"] for r in sel], marker="o", ms=4,
                               color=f"C{i}", label=f"{rate:g} Hz, quantized")
                elif q == 0.0 and sigma == 0.0:
                    right.plot([r["L"] for r in sel], [r["J"] / r["xh_rms"] for r in sel], ls=":", marker="o",
                               ms=4, color=f"C{i}", label=f"{rate:g} Hz, no quantization")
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


def _xh_time_figure(kept: dict, tail: float | None, path: Path) -> Path:
    Ls = sorted({k[0] for k in kept})
    with mpl.rc_context(plots.STYLE):
        fig = _figure(11.0, 2.4 + 2.2 * len(Ls))
        axes = np.atleast_1d(fig.subplots(len(Ls), 1, squeeze=False).ravel())
        for ax, L in zip(axes, Ls, strict=True):
            for (q, sigma), colour, what in (((0.0, 0.0), "C0", "no quantization"), ((Q, 0.0), "C3", "quantized"),
                                             ((Q, Q), "C2", "quantized + noise")):
                run = kept.get((L, q, sigma))
                if run is None:
                    continue
                t, xh = run.samples["t"], run.samples["xh"]
                window = t >= t[-1] - min(tail or 10.0, 10.0)
                ax.plot(t[window], xh[window], color=colour, lw=0.8, label=what)
            ax.set_ylabel(XH_LABEL)
            ax.set_title(f"L = {L:g} 1/s: one count moves the estimate by L q = {count_size(L):.2g} rad/s")
            ax.legend(fontsize=7, loc="upper right")
        axes[-1].set_xlabel("$t$ [s]")
        fig.suptitle("Estimate over the last 10 s at 1 kHz (thesis figures 6.3-6.5, left)")
        return plots.save(fig, path)


XH_LABEL = r"$\hat{x}_2$ [rad/s]"


def _projection_figures(st: Study, kept: dict, out: Path) -> list[Path]:
    """Figures 6.3-6.5 (right): the virtual measurements against the continuous model for r = 1.01 (1.05).

    The continuous runs are written to ``out/runs`` beside the virtual measurements, so any of them can
    also be overlaid with ``fricobs plot A.h5 B.h5 --kind projection``.
    """
    runs = out / "runs"
    Ls = sorted({k[0] for k in kept})
    with mpl.rc_context(plots.STYLE):
        fig = _figure(5.0 * len(Ls), 5.0)
        axes = np.atleast_1d(fig.subplots(1, len(Ls), squeeze=False)[0])
        for ax, L in zip(axes, Ls, strict=True):
            for r, ls in ((1.01, "-."), (1.05, "--")):
                cfg = config.override(st.base, {"sampling": None, "observer.L": L, "compensation.r": r,
                                                "simulation.max_steps": CONTINUOUS_STEPS})
                run = run_one(cfg, st.tail, fallback={**SWITCH, "simulation.max_steps": 5_000_000}, keep="all")
                results.write_simulation(runs / f"continuous-L{L:g}-r{r:g}.h5", run.exp.trajectory, run.cfg,
                                         run.exp.summary, COMMAND)
                t, _, x1, xh = measured(run.exp.trajectory)
                sel = tail_mask(t, st.tail)
                ax.plot(x1[sel], xh[sel], ls=ls, color="k", lw=1.1, label=f"model (5.7), continuous, r = {r:g}")
            for (q, sigma), colour, what in (((Q, 0.0), "C3", "virtual measurement: 1 kHz, encoder"),
                                             ((Q, Q), "C2", "same + noise of one count")):
                run = kept.get((L, q, sigma))
                if run is None:
                    continue
                sel = tail_mask(run.samples["t"], st.tail)
                ax.plot(run.samples["y"][sel], run.samples["xh"][sel], color=colour, lw=0.7, label=what,
                        zorder=1 if sigma else 2)
            ax.set_title(f"L = {L:g} 1/s (thesis figure {NUMBERS.get(L, '-')})")
            ax.set_xlabel("$x_1$ (measured) [rad]")
            ax.set_ylabel(XH_LABEL)
        axes[0].legend(fontsize=7, loc="best")
        fig.suptitle(f"Projection on $x_2 = 0$ over the last {st.tail:g} s, r = {st.base.compensation.r:g} for the "
                     "virtual measurements (thesis figures 6.3-6.5, right)")
        return [plots.save(fig, out / "fig-6.3-6.5-projection.png")]


NUMBERS = {10.0: "6.3", 35.0: "6.4", 100.0: "6.5"}


# ------------------------------------------------------------------ study 2: oscillation at L = 100

SHORT = {"rest": "rest", "oscillation": "**osc**", "settling": "settling", "dither": "dither", "failed": "failed"}


def _cell(runs: list[Run]) -> str:
    return " / ".join("failed" if run.steady is None else f"{SHORT[run.verdict]} {run.amp:.2g}" for run in runs)


def study_oscillation(out: Path, quick: bool = False, where: Path | None = None) -> Section:
    """Factorial of rate x quantization x delay at L = 100 for r = 1, 1.01, 1.05 (figures 6.4, 6.5)."""
    st = load_study("oscillation", quick, where)
    tail = st.tail
    ics = st.spec.ics(st.base)
    results_by: dict[tuple, list[Run]] = {}
    for ov in st.points:
        key = (float(ov["compensation.r"]), float(ov["sampling.rate"]), float(ov["sampling.quantization"]),
               int(ov["sampling.delay"]))
        results_by.setdefault(key, []).append(run_one(config.override(st.base, ov), tail))
    rs = sorted({k[0] for k in results_by})
    combos = sorted({k[1:] for k in results_by}, key=lambda c: (-c[0], c[1], c[2]))
    continuous = {r: [run_one(config.override(st.base, {"sampling": None, "compensation.r": r, "simulation.x0": x0,
                                                        "simulation.max_steps": CONTINUOUS_STEPS}), tail,
                              fallback={**SWITCH, "simulation.max_steps": 5_000_000})
                      for x0 in ics] for r in rs}
    # the switch model where it may differ: exact compensation
    switch = {}
    if 1.0 in rs:
        for c in combos:
            switch[c] = [run_one(config.override(st.base, {**SWITCH, "compensation.r": 1.0, "sampling.rate": c[0],
                                                           "sampling.quantization": c[1], "sampling.delay": c[2],
                                                           "simulation.x0": x0}), tail) for x0 in ics]
        switch[("continuous",)] = [run_one(config.override(st.base, {**SWITCH, "sampling": None,
                                                                     "compensation.r": 1.0, "simulation.x0": x0}),
                                           tail) for x0 in ics]

    def osc(runs):
        return any(r.verdict == "oscillation" for r in runs)

    lines = [f"Config `{st.path.as_posix()}`: L = {st.base.observer.L:g} (L_c+ = 94.4), exact stick/slip, initial "
             f"states {', '.join(str(x) for x in ics)}, t_end = {st.base.simulation.t_end:g} s, classified over "
             f"the last {tail:g} s. Cells: verdict per initial state and max |x1| over the tail (rad); **osc** = "
             f"persistent oscillation (engine: periodic, or unresolved without decay and over {OSC_COUNTS} counts "
             "peak to peak), settling = still decaying, dither = persistent motion under "
             f"{OSC_COUNTS} counts, rest = the engine's rest_origin/rest_set.", ""]
    header = ["rate [Hz]", "quantization", "delay"] + [f"r = {r:g}" for r in rs]
    table = [["continuous", "-", "-"] + [_cell(continuous[r]) for r in rs]]
    for c in combos:
        table.append([_g(c[0]), "q" if c[1] else "-", str(c[2])] + [_cell(results_by[(r, *c)]) for r in rs])
    lines += _table(header, table, "---:|---|---:|" + "---|" * len(rs))
    notes = sorted({run.note for runs in continuous.values() for run in runs if run.note})
    if notes:
        lines += ["", "Continuous reference: " + "; ".join(notes) + "."]
    # which effects are enough, per r
    base_combo = combos[0]
    alone = {"rate": [c for c in combos if c[0] != base_combo[0] and c[1:] == base_combo[1:]],
             "quantization": [c for c in combos if c[1] != base_combo[1] and (c[0], c[2]) == (base_combo[0],
                                                                                            base_combo[2])],
             "delay": [c for c in combos if c[2] != base_combo[2] and c[:2] == base_combo[:2]]}
    answers = []
    for r in rs:
        osc_combos = [c for c in combos if osc(results_by[(r, *c)])]
        cont = osc(continuous[r])
        enough = [f"{name} ({', '.join(_combo(c) for c in cs if osc(results_by[(r, *c)]))})"
                  for name, cs in alone.items() if any(osc(results_by[(r, *c)]) for c in cs)]
        if not osc_combos and not cont:
            answers.append(f"r = {r:g}: no oscillation in any of the {len(combos)} combinations nor the continuous "
                           "loop: none of rate, quantization and delay, alone or combined, makes it")
        elif len(osc_combos) == len(combos) and cont:
            answers.append(f"r = {r:g}: every combination oscillates, and so does the continuous loop: the "
                           "over-compensation alone is enough, no digital effect is needed")
        else:
            answers.append(f"r = {r:g}: oscillation in {len(osc_combos)} of {len(combos)} combinations "
                           f"({', '.join(_combo(c) for c in osc_combos) or 'none'}); continuous: "
                           f"{'yes' if cont else 'no'}; enough alone: {', '.join(enough) or 'none'}")
    lines += ["", "**Answer.** " + "; ".join(answers) + "."]
    if switch:
        diff = []
        srows = []
        for c, runs in switch.items():
            ev = continuous[1.0] if c == ("continuous",) else results_by[(1.0, *c)]
            label = ["continuous", "-", "-"] if c == ("continuous",) else [_g(c[0]), "q" if c[1] else "-", str(c[2])]
            same = [a.verdict for a in ev] == [b.verdict for b in runs]
            srows.append(label + [_cell(ev), _cell(runs), "same" if same else "**differs**"])
            if not same:
                diff.append(" ".join(label))
        lines += ["", "Check with the switch model (eta = 1e-9) at r = 1:", ""]
        lines += _table(["rate [Hz]", "quantization", "delay", "event (exact)", "switch", "verdict"], srows,
                        "---:|---|---:|---|---|---|")
        lines += ["", "The switch model " + (f"differs in: {'; '.join(diff)}." if diff else
                                             "gives the same verdicts as the exact model everywhere.")]
    r1 = 1.0 in rs and not any(osc(v) for k, v in results_by.items() if k[0] == 1.0)
    findings = []
    if 1.0 in rs:
        findings.append(("persistent oscillation at L = 100 > L_c with the nominal compensation (6.5)",
                         "r = 1: " + ("no combination of rate, quantization and delay oscillates (rest within a "
                                      "count, or settling)" if r1 else answers[rs.index(1.0)]),
                         "no" if r1 else "yes"))
    over = [r for r in rs if r > 1.0]
    if over:
        all_osc = all(osc(results_by[(r, *c)]) for r in over for c in combos)
        findings.append(("the oscillation at L = 35, 100 is matched by the model with r = 1.01 .. 1.05 (6.4, 6.5)",
                         ", ".join(f"r = {r:g}" for r in over) + (": every combination oscillates (as the "
                                                                   "continuous loop does)" if all_osc else
                                                                   ": see the table"),
                         "yes: over-compensation, not the digital loop, causes it" if all_osc else "partly"))
    return Section("Oscillation at the super-critical gain L = 100 (figures 6.4, 6.5)", lines, [], findings)


def _combo(c: tuple) -> str:
    return f"{c[0]:g} Hz" + (", q" if c[1] else "") + (", delay" if c[2] else "")


# ------------------------------------------------------------------ study 3: equilibrium sets


def study_equilibrium_sets(out: Path, quick: bool = False, where: Path | None = None) -> Section:
    """Rest states from many initial states at L = 95, r = 0.8 and r = 0 (figures 6.6, 6.7)."""
    st = load_study("equilibrium-sets", quick, where)
    by_r: dict[float, list[Run]] = {}
    for ov in st.points:
        by_r.setdefault(float(ov["compensation.r"]), []).append(run_one(config.override(st.base, ov), st.tail,
                                                                        keep="samples"))
    L = st.base.observer.L
    slope = (st.base.observer_b() + L * st.base.plant.J + st.base.controller.n2) / st.base.controller.n1
    lines = [f"Config `{st.path.as_posix()}`: L = {L:g}, 1 kHz, quantization {Q:g} rad, "
             f"{len(st.spec.ics(st.base))} seeded random initial states, each state between -1 and 1, t_end = "
             f"{st.base.simulation.t_end:g} s. Line (5.9): x1 = -{slope:.4g} xh (b = observer b = "
             f"{st.base.observer_b():.4g}). Predicted set: (5.8)-(5.10) of the continuous model; 'inside' allows "
             "one count. Distance from the line: |xh_N + y_N / slope| at the last sample.", ""]
    rows, figs, summary, summary_dist = [], [], {}, {}
    for r, runs in sorted(by_r.items(), reverse=True):
        eq = equilibrium_set(runs[0].cfg)
        at_rest = [x for x in runs if x.verdict == "rest"]
        finals = np.array([x.samples["x1"][-1] for x in at_rest]) if at_rest else np.zeros(0)
        inside = int(np.sum((finals >= eq.x1_min - Q) & (finals <= eq.x1_max + Q)))
        dist = [abs(x.samples["xh"][-1] + x.samples["y"][-1] / slope) for x in at_rest]
        worst = float(np.max(np.abs(finals))) if finals.size else math.nan
        summary[r] = (worst, eq.x1_max_abs, len(at_rest), len(runs), inside)
        summary_dist[r] = max(dist, default=0.0)
        rows.append([_g(r), f"{len(at_rest)} / {len(runs)}", _g(worst), f"[{eq.x1_min:.3g}, {eq.x1_max:.3g}]",
                     f"{inside} / {len(at_rest)}", _g(max(dist)) if dist else "-"])
        number = {0.8: "6.6", 0.0: "6.7"}.get(r, f"r{r:g}")
        figs.append(_equilibrium_figure(runs, eq, slope, r, L, out / f"fig-{number}.png"))
    lines += _table(["r", "at rest", "max abs x1 at rest [rad]", "predicted set x1 [rad]", "inside set",
                     "max distance from the line [rad/s]"], rows, "---:|---:|---:|---|---:|---:|")
    findings = []
    if 0.8 in summary and 0.0 in summary:
        w8, p8, n8, t8, i8 = summary[0.8]
        w0, p0, n0, t0, i0 = summary[0.0]
        on_line = max(summary_dist.values()) < 1e-9
        ok = n8 == t8 and n0 == t0 and i8 == n8 and i0 == n0 and w0 > w8 and on_line
        lines += ["", f"**Answer.** At rest: r = 0.8 {n8}/{t8}, r = 0 {n0}/{t0}; "
                  + ("all on the line (5.9) (at rest xh converges to -b1 y / b4, the zoh observer's fixed point); "
                     if on_line else "not all on the line (5.9); ")
                  + f"inside the predicted set: {i8}/{n8} and {i0}/{n0}. Largest error: {w8:.3g} rad for r = 0.8, "
                  f"{w0:.3g} rad for r = 0 "
                  f"({w0 / w8:.2g} x; predicted bounds {p8:.3g} and {p0:.3g} rad)."]
        findings.append(("measurements end close to the line (5.9); without compensation the largest steady-state "
                         "error is much larger than for r = 0.8 (6.6, 6.7)",
                         ("all rest on the line inside the set" if ok else "see the table")
                         + f"; max |x1| {w8:.2g} rad (r = 0.8) vs {w0:.2g} rad (r = 0)",
                         "yes" if ok else "partly"))
    return Section("Equilibrium sets at L = 95 (figures 6.6, 6.7)", lines, figs, findings)


def _equilibrium_figure(runs: list[Run], eq, slope: float, r: float, L: float, path: Path) -> Path:
    with mpl.rc_context(plots.STYLE):
        fig = _figure(11.5, 5.0)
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
            ax.plot(x, -x / slope, "k--", lw=1.0, label=r"$x_1 = -\frac{b + LJ + n_2}{n_1}\hat{x}_2$ (5.9)")
            ax.plot(end_y, end_xh, "k*", ms=7, label="rest states")
            ax.set_xlabel("$x_1$ (measured) [rad]")
            ax.set_ylabel(XH_LABEL)
        if not eq.empty:
            right.plot([eq.x1_min, eq.x1_max], [-eq.x1_min / slope, -eq.x1_max / slope], color="C3", lw=4,
                       alpha=0.4, label="equilibrium set (5.8)-(5.10)")
        right.set_xlim(-span, span)
        right.set_ylim(-1.6 * span / slope, 1.6 * span / slope)
        right.ticklabel_format(axis="both", style="sci", scilimits=(-3, 4), useMathText=True)
        left.set_title(f"{len(runs)} virtual measurements")
        right.set_title("zoom on the equilibrium set")
        right.legend(fontsize=7, loc="upper right")
        fig.suptitle(f"Projection on $x_2 = 0$: L = {L:g}, r = {r:g}, 1 kHz, encoder {Q:g} rad "
                     f"(thesis figure {'6.6' if r == 0.8 else '6.7' if r == 0 else ''})")
        return plots.save(fig, path)


# ------------------------------------------------------------------ study 4: bifurcation diagram in r


def study_bifurcation(out: Path, quick: bool = False, where: Path | None = None, workers: int = 1) -> Section:
    """Brute-force bifurcation diagram in r at L = 95 through :func:`fricobs.sweep.runner.run` (figure 6.8)."""
    st = load_study("bifurcation-r", quick, where)
    h5 = out / "bifurcation-r.h5"

    def consolidate(table):
        results.write_sweep(h5, st.base, table.columns, table.arrays(), table.wall_s,
                            table.file_attrs(st.spec, st.base), COMMAND)
        table.write_csv(h5.with_suffix(".csv"))
        table.write_markdown(h5.with_suffix(".md"), f"{COMMAND}: {h5.name} ({len(table)} points)")

    outcome = sweep_runner.run(st.base, st.spec, h5, workers=workers, fresh=True, consolidate=consolidate)
    data = outcome.table.data
    figs = [plots.plot(h5, "bifurcation", out / "bifurcation-r.png").output]
    r_col = np.asarray(data["compensation.r"], float)
    cls = np.asarray(data["classification"])
    amp = np.asarray(data["x1_max_abs"], float)
    x1f = np.asarray(data["x1_final"], float)
    rest = np.isin(cls, ("rest_origin", "rest_set"))
    moving = np.isin(cls, ("periodic", "unresolved"))
    oscill = moving & (amp > OSC_COUNTS * Q)
    rows, per_r = [], []
    for r in np.unique(r_col):
        sel = r_col == r
        eq = equilibrium_set(config.override(st.base, {"compensation.r": float(r)}))
        w = float(np.max(np.abs(x1f[sel & rest]))) if np.any(sel & rest) else math.nan
        a = float(np.max(amp[sel & oscill])) if np.any(sel & oscill) else math.nan
        per_r.append((float(r), w, a, int(np.sum(sel & rest)), int(np.sum(sel & oscill)), eq.x1_max_abs))
        rows.append([_g(float(r)), str(int(np.sum(sel & rest))), str(int(np.sum(sel & oscill))),
                     str(int(np.sum(sel & moving & ~oscill))), _g(w), _g(eq.x1_max_abs), _g(a)])
    figs.append(_bifurcation_figure(st, r_col, cls, amp, x1f, rest, oscill, out / "fig-6.8.png"))
    lines = [f"Config `{st.path.as_posix()}`, run through `fricobs.sweep` ({outcome.points} points, "
             f"{len(st.spec.ics(st.base))} initial states per r, tail {st.tail:g} s): table "
             f"`{_rel(h5.with_suffix('.csv'), out)}`, HDF5 `{_rel(h5, out)}`. Oscillating = engine class periodic "
             f"or unresolved with max |x1| over the tail above {OSC_COUNTS} counts.", ""]
    lines += _table(["r", "at rest", "oscillating", "other", "max abs x1 at rest [rad]",
                     "predicted set max abs x1 [rad]", "max abs x1 of the oscillation [rad]"], rows,
                    "---:|---:|---:|---:|---:|---:|---:|")
    r_osc = next((r for r, _, _, _, n, _ in per_r if n > 0), None)
    before = [w for r, w, _, n_rest, _, _ in per_r if (r_osc is None or r < r_osc) and n_rest > 0]
    after = [a for r, _, a, _, n, _ in per_r if r_osc is not None and r >= r_osc and n > 0]
    mono = len(before) > 1 and all(b <= a * (1 + 1e-9) for a, b in zip(before, before[1:], strict=False))
    dec = len(before) > 1 and before[-1] < 0.5 * before[0]  # falls overall
    inc = len(after) > 1 and all(b >= a * (1 - 0.02) for a, b in zip(after, after[1:], strict=False))
    r_rest = [r for r, _, _, n_rest, _, _ in per_r if (r_osc is None or r < r_osc) and n_rest > 0]
    lines += ["", "**Answer.** " + (
        f"The largest rest error {'falls' if dec else 'does not fall'} with r, "
        f"{'monotonically' if mono else 'not monotonically'} ({_g(before[0])} rad at r = {_g(r_rest[0])} -> "
        f"{_g(before[-1])} rad at r = {_g(r_rest[-1])}; it is the largest of {len(st.spec.ics(st.base))} starts, "
        "below the edge of the predicted set, which falls monotonically), up to "
        f"r = {_g(r_osc)}, where persistent oscillation appears in every start; beyond it the amplitude "
        f"{'grows' if inc else 'does not grow monotonically'} with r ({_g(after[0]) if after else '-'} -> "
        f"{_g(after[-1]) if after else '-'} rad)." if r_osc is not None and before else
        "No oscillation (or no rest state) in the swept range of r.")]
    findings = [("max steady-state error falls with r until persistent oscillation is born; its amplitude then "
                 "grows with r (6.8)",
                 f"rest error {'falls' if dec else 'does not fall'} ({'monotone' if mono else 'not monotone'}) up to "
                 f"the onset just above r = 1 (first oscillation at r = {_g(r_osc)}), amplitude "
                 f"{'grows' if inc else 'not monotone'} beyond",
                 "yes" if dec and inc else "partly")]
    return Section("Bifurcation diagram in r at L = 95 (figure 6.8)", lines, figs, findings)


def _bifurcation_figure(st, r_col, cls, amp, x1f, rest, oscill, path: Path) -> Path:
    rr = np.linspace(float(r_col.min()), float(r_col.max()), 61)
    lo, hi = [], []
    for r in rr:
        eq = equilibrium_set(config.override(st.base, {"compensation.r": float(r)}))
        lo.append(eq.x1_min)
        hi.append(eq.x1_max)
    with mpl.rc_context(plots.STYLE):
        fig = _figure(8.5, 5.0)
        ax = fig.subplots()
        ax.fill_between(rr, lo, hi, color="C0", alpha=0.2, label="equilibrium set (5.8)-(5.10), continuous model")
        ax.plot(r_col[rest], x1f[rest], "k*", ms=6, ls="none", label="rest state ('*')")
        ax.plot(np.r_[r_col[oscill], r_col[oscill]], np.r_[amp[oscill], -amp[oscill]], "o", mfc="none", color="C3",
                ms=7, ls="none", label="max |x1| of the oscillation ('o')")
        other = ~rest & ~oscill
        if np.any(other):
            ax.plot(r_col[other], x1f[other], "x", color="0.4", ls="none", label="other (settling / dither)")
        ax.axhline(0.0, color="0.3", lw=0.6)
        ax.set_xlabel("$r$ [-]")
        ax.set_ylabel("$x_1$ [rad]")
        ax.legend(fontsize=8, loc="best")
        ax.ticklabel_format(axis="y", style="sci", scilimits=(-3, 4), useMathText=True)
        fig.suptitle(f"Virtual bifurcation diagram in r: L = {st.base.observer.L:g}, 1 kHz, encoder {Q:g} rad "
                     "(thesis figure 6.8)")
        return plots.save(fig, path)


# ------------------------------------------------------------------ report

RUNNERS: dict[str, Callable[..., Section]] = {
    "jaggedness": study_jaggedness,
    "oscillation": study_oscillation,
    "equilibrium-sets": study_equilibrium_sets,
    "bifurcation-r": study_bifurcation,
}


def report(sections: list[Section], out: Path, seconds: float, quick: bool) -> str:
    """The Markdown of ``REPORT.md``: setup, one section per study, the thesis-against-virtual summary."""
    lines = ["# Virtual experiments of thesis chapter 6 on the sampled-data loop", "",
             f"fricobs {__version__}, `{COMMAND} --out {out.as_posix()}{' --quick' if quick else ''}`"
             f" (`make experiments`), {seconds:.0f} s." + (" **Quick run: reduced axes, short runs.**" if quick
                                                          else ""), "",
             "Setup shared by all studies (thesis chapter 6): one-link robot J = 0.026, the asymmetric friction of "
             "Table 2.1 (positive Fs 0.5735, Fc 0.3990, vs 0.0688, b 0.0828; negative Fs 0.5123, Fc 0.3887, "
             "vs 0.0817, b 0.0790; beta 1; L_c+ = 94.4, L_c- = 55.07) with the non-smooth model and exact "
             "stick/slip (`treatment: event`), n1 = 0.4, n2 = 0.02, observer b = mean of the two sides. The "
             "digital loop (DESIGN.md section 7): zero-order-hold observer, torque held between samples, "
             f"encoder {Q:g} rad per count at the link. The thesis gives no sample rate for its dSPACE board: "
             "1 kHz is taken as the nominal rate, 250 Hz and 4 kHz bracket it. Noise, where used, is white "
             f"with a standard deviation of one count ({Q:g} rad), seed 0.", "",
             "## Thesis against virtual experiment", ""]
    rows = [[a, b, c] for s in sections for a, b, c in s.findings]
    lines += _table(["thesis observation", "virtual experiment", "agree?"], rows)
    for s in sections:
        lines += ["", f"## {s.title}", "", *s.lines, ""]
        lines += [f"![{p.stem}]({_rel(p, out)})" for p in s.figures]
        lines += ["", f"({s.seconds:.1f} s)"]
    return "\n".join(lines) + "\n"


def run_all(out: Path, quick: bool = False, studies: tuple[str, ...] = STUDIES, where: Path | None = None,
            progress: Callable[[str], None] | None = None) -> Path:
    """Run ``studies`` into ``out`` and write ``out/REPORT.md``; returns its path."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    sections = []
    for name in studies:
        if progress:
            progress(f"{name} ...")
        t1 = time.perf_counter()
        section = RUNNERS[name](out, quick=quick, where=where)
        section.seconds = time.perf_counter() - t1
        sections.append(section)
        if progress:
            progress(f"{name}: {section.seconds:.1f} s")
    path = out / "REPORT.md"
    path.write_text(report(sections, out, time.perf_counter() - t0, quick))
    return path


def main(argv: list[str] | None = None) -> int:
    """``python -m fricobs.studies.sampled --out DIR [--quick] [--only NAME ...]``."""
    ap = argparse.ArgumentParser(prog=COMMAND, description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=Path("results/experiments"), help="output folder")
    ap.add_argument("--quick", action="store_true", help="reduced axes and short runs (a smoke test)")
    ap.add_argument("--only", action="append", choices=STUDIES, help="run only this study (repeatable)")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    path = run_all(args.out, quick=args.quick, studies=tuple(args.only or STUDIES),
                   progress=lambda msg: print(msg, file=sys.stderr, flush=True))
    print(f"{path} written; run time {time.perf_counter() - t0:.1f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
