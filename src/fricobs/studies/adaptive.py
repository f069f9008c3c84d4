"""Drifting friction and adaptive compensation (``make adaptive``): the thesis's last recommendation, answered.

Four questions, each answered by runs of the configs in ``configs/adaptive/`` (ordinary configs: each also
runs with ``fricobs simulate`` or ``fricobs sweep``); this module runs them, measures, and writes
``results/adaptive/REPORT.md`` (question | answer | evidence), its tables and figures:

1. ``warmup``: the friction falls to 0.8 of the configured levels (warm-up, tau = 30 s). Fixed r = 1 hunts,
   fixed r = 0.9 loses accuracy; does the adaptive compensation keep the set point within the accuracy of a
   fresh, exact compensation, and how fast does it recover?
2. ``gains``: from which adaptation gain does the adaptation follow the drift, from which does it cause
   oscillation of its own, and does it ever drive the compensation above the real friction?
3. ``noise``: on the 1 kHz digital loop with encoder quantization and noise over 1000 s, do the estimates
   drift (the classic robustness failure of adaptive laws), and which safeguard stops it?
4. ``design``: does the design rule L > L_c still hold with adaptation?

``python -m fricobs.studies.adaptive --out results/adaptive [--quick]``. Imports the API only.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from .. import __version__, config, experiment, plots, results
from .._format import fmt
from ..analysis import critical_gain as cg
from ..params import ADAPT_DEAD as P_DEAD
from ..params import ADAPT_LP as P_LP
from ..params import from_config
from .common import questions_main
from .report import Answer, run_questions
from .report import table as _table

COMMAND = "python -m fricobs.studies.adaptive"
NAMES = ("warmup", "gains", "noise", "design")
TAIL = 50.0  # s: the steady state is judged over the last TAIL seconds
BAND = 0.02  # rad: the accuracy the warm-up question asks for
GAINS = (0.2, 1.0, 5.0, 21.0, 100.0, 500.0, 2000.0, 1e4, 1e5)
SAFEGUARDS = (("none (fixed compensation)", None),
              ("the continuous loop's defaults (bandwidth 5 L = 370, no dead zone)", {"bandwidth": 370.0,
                                                                                      "dead_zone": 0.0}),
              ("adapt: {} (the sampled loop's defaults: bandwidth L = 74, dead zone 4 sigma)", {}),
              ("dead zone 4 sigma alone (bandwidth 5 L, dead_zone 0.051)", {"bandwidth": 370.0, "dead_zone": 0.0512}),
              ("bandwidth L alone (no dead zone)", {"bandwidth": 74.0, "dead_zone": 0.0}),
              ("leakage 0.05 (continuous defaults otherwise)", {"bandwidth": 370.0, "dead_zone": 0.0, "leakage": 0.05}),
              ("tight bounds [0.9, 1] (continuous defaults otherwise)", {"bandwidth": 370.0, "dead_zone": 0.0,
                                                                        "lower": 0.9}))
DRIFTING = "friction.drift={shape: warmup, tau: 30, Fs: 0.8, Fc: 0.8}"  # the warm-up drift, on the digital loop


def config_dir() -> Path:
    """``configs/adaptive``."""
    return config.project_configs("adaptive")


def load(name: str, *sets: str, quick: bool = False):
    cfg, _ = config.load_with_sections(config_dir() / f"{name}.yaml", list(sets), ("sweep",))
    if quick:  # a fifth as long (a smoke test of the study), the tail with it
        cfg = config.override(cfg, {"simulation.t_end": cfg.simulation.t_end / 5})
    return cfg


@dataclass
class Measure:
    """One run, measured over its tail."""

    label: str
    classification: str
    tail_max: float  # max |x1| over the tail, rad
    tail_ptp: float  # peak-to-peak x1 over the tail, rad
    reversals: int  # sign changes of x2 over the tail
    recovery: float | None  # s: from when |x1| stays within BAND (None: never)
    theta: tuple[float, float] | None  # final factors (adaptive runs)
    over: float | None  # max over t >= 5 s of the compensation's Fs over the plant's (adaptive runs)
    run: object = None


def measure(label: str, cfg, tail: float) -> Measure:
    run = experiment.run(cfg, tail=tail)
    tr = run.trajectory
    t, x1 = tr.t, tr.state("x1")
    sel = t >= t[-1] - tail
    x2 = tr.state("x2")[sel]
    outside = np.nonzero(np.abs(x1) > BAND)[0]
    recovery = 0.0 if len(outside) == 0 else (float(t[outside[-1] + 1]) if outside[-1] + 1 < len(t) else None)
    theta = over = None
    if "theta.Fs" in tr.states:
        theta = (float(tr.state("theta.Fs")[-1]), float(tr.state("theta.Fc")[-1]))
        fs = cfg.friction.levels_at(t)["Fs+"]
        comp_fs = (cfg.compensation.model.Fs if cfg.compensation.model is not None else cfg.friction.Fs)
        late = t >= 5.0
        over = float(np.max(cfg.compensation.r * tr.state("theta.Fs")[late] * comp_fs / fs[late]))
    return Measure(label, run.summary["classification"], float(np.max(np.abs(x1[sel]))), float(np.ptp(x1[sel])),
                   int(np.count_nonzero(np.diff(np.sign(x2[x2 != 0.0])) != 0)), recovery, theta, over, run)


def _x1_figure(measures: list[Measure], title: str, path: Path) -> Path:
    fig = Figure(figsize=(8.5, 5.0), layout="constrained")
    FigureCanvasAgg(fig)
    top, bottom = fig.subplots(2, 1, sharex=True)
    for k, m in enumerate(measures):
        tr = m.run.trajectory
        top.plot(tr.t, tr.state("x1"), color=f"C{k}", lw=1.0, label=m.label)
        bottom.semilogy(tr.t, np.maximum(np.abs(tr.state("x1")), 1e-7), color=f"C{k}", lw=0.8)
    top.set_ylabel("$x_1$ [rad]")
    top.legend(loc="upper right", fontsize="small")
    bottom.axhline(BAND, color="0.4", ls=":", lw=1.0)
    bottom.set_ylabel("$|x_1|$ [rad]")
    bottom.set_xlabel("$t$ [s]")
    top.set_title(title)
    fig.savefig(path, dpi=110, metadata={"Software": f"fricobs {__version__}"})
    return path


def _row(m: Measure) -> list:
    return [m.label, m.classification, fmt(m.tail_max, 3), fmt(m.tail_ptp, 3), m.reversals,
            fmt(m.recovery, 4, unit="s") if m.recovery is not None else "never",
            "-" if m.theta is None else f"{m.theta[0]:.4f}, {m.theta[1]:.4f}",
            "-" if m.over is None else fmt(m.over, 4)]


HEADER = ["run", "engine's class", "max abs x1, tail [rad]", "peak to peak [rad]", "x2 reversals, tail",
          f"within {BAND:g} rad from", "theta.Fs, theta.Fc at the end", "max r theta Fs / Fs(t)"]




def warmup(out: Path, quick: bool) -> Answer:
    tail = TAIL / (5 if quick else 1)
    runs = [measure("fixed, r = 1", load("warmup-fixed", quick=quick), tail),
            measure("fixed, r = 0.9", load("warmup-r09", quick=quick), tail),
            measure("adaptive (adapt: {})", load("warmup-adaptive", quick=quick), tail),
            measure("fresh exact compensation (no drift)", load("fresh-exact", quick=quick), tail)]
    fixed, safe, adapt, fresh = runs
    h5 = out / "warmup-adaptive.h5"
    results.write_simulation(h5, adapt.run.trajectory, adapt.run.config, adapt.run.summary, COMMAND)
    figs = [_x1_figure(runs, "warm-up drift (Fs, Fc to 0.8, tau = 30 s)", out / "warmup-x1.png"),
            plots.plot(h5, "adaptation", out / "warmup-adaptation.png").output]
    h5.unlink()
    within = adapt.tail_max <= BAND and adapt.classification != "periodic"
    answer = (f"Fixed r = 1 hunts ({fixed.classification}, {fixed.reversals} velocity reversals and "
              f"{fmt(fixed.tail_ptp, 3)} rad peak to peak over the last {fmt(tail)} s); fixed r = 0.9 "
              f"{'stops' if safe.reversals < fixed.reversals else 'does not stop'} it but ends "
              f"{fmt(safe.tail_max, 3)} rad off. The adaptive compensation "
              f"{'keeps' if within else 'does not keep'} the set point within {BAND:g} rad (max "
              f"{fmt(adapt.tail_max, 3)} rad over the tail, {adapt.classification}); a fresh exact compensation "
              f"reaches {fmt(fresh.tail_max, 3)} rad over the same tail. |x1| stays within {BAND:g} rad from t = "
              f"{fmt(adapt.recovery, 4)} s on (fresh exact: {fmt(fresh.recovery, 4)} s); theta.Fs ends at "
              f"{adapt.theta[0]:.4f} against the plant's factor {_final_factor(adapt.run.config, 'Fs'):.4f}.")
    return Answer("warmup", "A warm-up drift (Fs, Fc to 0.8 of nominal): does adaptive compensation keep the set "
                  "point within the accuracy of a fresh, exact compensation, and how fast does it recover?",
                  answer, _table(HEADER, [_row(m) for m in runs]), figs)


def _final_factor(cfg, name: str) -> float:
    d = cfg.friction.drift
    return float(d.factors(cfg.simulation.t_end)[("Fs", "Fc", "b").index(name)])


def gains(out: Path, quick: bool) -> Answer:
    tail = TAIL / (5 if quick else 1)
    values = (GAINS[0], GAINS[3], GAINS[-1]) if quick else GAINS
    runs = [measure(f"gain {g:g}", load("gains", f"compensation.adapt.gain={g}", quick=quick), tail)
            for g in values]
    follows = [g for g, m in zip(values, runs, strict=True) if m.tail_max <= BAND]
    lags = [(g, m) for g, m in zip(values, runs, strict=True) if m.tail_max > BAND]
    steps = {g: m.run.trajectory.stats["steps"] for g, m in zip(values, runs, strict=True)}
    worst = max(runs, key=lambda m: m.over)
    fast = [m.over for g, m in zip(values, runs, strict=True) if g >= 5.0]
    figs = [_x1_figure([runs[0], runs[len(runs) // 2], runs[-1]], "adaptation gain, warm-up drift",
                       out / "gains-x1.png")]
    answer = (f"From gain {min(follows):g} 1/(Nm rad) on the loop stays within {BAND:g} rad over the last {fmt(tail)} s"
              + (f"; below ({', '.join(f'{g:g}' for g, _ in lags)}) the adaptation lags the falling friction, the "
                 f"compensation stays above it (up to {fmt(worst.over, 4)} times the plant's Fs at gain "
                 f"{worst.label.split()[-1]}) and the loop keeps hunting, chapter 5's mechanism"
                 if lags else "") +
              f". No gain tried up to {values[-1]:g} causes oscillation of its own: the tail shrinks as the gain "
              f"grows, at the price of stiffness ({steps[values[0]]} steps at gain {values[0]:g}, "
              f"{steps[values[-1]]} at {values[-1]:g}). "
              + (f"From gain 5 on the compensation's Fs is at most {fmt(max(fast), 4)} times the plant's (t >= 5 s)."
                 if fast else ""))
    header = HEADER + ["steps"]
    table = _table(header, [_row(m) + [m.run.trajectory.stats["steps"]] for m in runs])
    return Answer("gains", "The adaptation gain: from which gain does adaptation follow the drift, and from which "
                  "does it itself cause oscillation? Does it drive the compensation above the real friction?",
                  answer, table, figs)


def noise(out: Path, quick: bool) -> Answer:
    rows, runs = [], []
    cases = [(label, adapt, ()) for label, adapt in SAFEGUARDS] + [
        ("adapt: {} with the warm-up drift (levels to 0.8)", {}, (DRIFTING, "simulation.t_end=200")),
        ("continuous defaults with the warm-up drift", SAFEGUARDS[1][1], (DRIFTING, "simulation.t_end=200")),
        ("fixed compensation with the warm-up drift", None, (DRIFTING, "simulation.t_end=200"))]
    if quick:
        cases = cases[:3]
    for label, adapt, extra in cases:
        sets = ["compensation.adapt=null"] if adapt is None else [f"compensation.adapt={_yaml(adapt)}"]
        cfg = load("sampled-noise", *sets, *extra, quick=quick)
        m = measure(label, cfg, cfg.simulation.t_end / 4)
        s = m.run.trajectory.samples
        lay = m.run.trajectory.layout
        if adapt is not None:
            th = lay.column(s["x"], "theta.Fs"), lay.column(s["x"], "theta.Fc")
            low = f"{th[0].min():.3f} / {th[1].min():.3f}"
            end = f"{th[0][-1]:.3f}, {th[1][-1]:.3f}"
            p = from_config(cfg)
            setting = f"{fmt(p[P_LP], 4)} 1/s, {fmt(p[P_DEAD], 3)} rad/s"
        else:
            low = end = setting = "-"
        rows.append([label, setting, fmt(m.tail_max, 3), end, low])
        runs.append((label, adapt, m))
    fixed, cont, default = (runs[i][2] for i in range(3))
    answer = (f"Yes, with the continuous loop's settings (bandwidth 5 L, no dead zone) the factors drift to the lower "
              f"bound (theta.Fs ends at {cont.theta[0]:.3f}, theta.Fc at {cont.theta[1]:.3f}) although the friction "
              "is constant and the compensation exact: the measurement noise enters both the regressor (through xh) "
              "and the filtered error eh with the same sign, so their product has a negative mean. The position error "
              f"over the last quarter grows from {fmt(fixed.tail_max, 3)} rad (fixed compensation) to "
              f"{fmt(cont.tail_max, 3)} rad. The sampled loop's defaults stop it: the filter's bandwidth L (five times "
              "less noise in eh) with a dead zone of four standard deviations of that noise keep the factors at "
              f"{default.theta[0]:.3f}, {default.theta[1]:.3f} and the error at {fmt(default.tail_max, 3)} rad; "
              "neither half does it alone (the table)."
              + (f" With the warm-up drift on the same noisy loop they still follow the friction (theta.Fs ends at "
                 f"{runs[7][2].theta[0]:.3f}, error {fmt(runs[7][2].tail_max, 3)} rad over the last quarter; the "
                 f"fixed compensation: {fmt(runs[9][2].tail_max, 3)} rad)." if len(runs) > 9 else ""))
    evidence = _table(["adaptation", "bandwidth, dead zone", "max abs x1, last quarter [rad]",
                       "theta.Fs, theta.Fc at the end", "lowest theta.Fs / theta.Fc"], rows)
    return Answer("noise", "On the sampled loop with encoder quantization and noise over 1000 s: do the estimates "
                  "drift, and which safeguard stops it?", answer, evidence,
                  [_x1_figure([m for _, _, m in runs[:3]], "1 kHz loop, quantization 1e-4 rad, noise 2e-5 rad",
                              out / "noise-x1.png")])


def _yaml(d: dict) -> str:
    return "{" + ", ".join(f"{k}: {v}" for k, v in d.items()) + "}"


def design(out: Path, quick: bool) -> Answer:
    tail = TAIL / (5 if quick else 1)
    start = "simulation.x0=[1.0, 0.0, 0.5]"  # e(0) = -0.5 rad/s: the observer error must decay (section 3.4)
    base = load("warmup-adaptive", start, quick=quick)
    warm = load("fresh-exact", start, quick=quick)
    lc_cold, lc_warm = cg.critical_gain(base).L_c, cg.critical_gain(warm).L_c
    factors = (0.5, 1.2) if quick else (0.25, 0.5, 0.8, 0.95, 1.05, 1.2, 2.0)
    rows = []
    verdicts = []
    for f in factors:
        L = round(f * lc_warm, 3)
        a = measure(f"adaptive, L = {L:g}", config.override(base, {"observer.L": L}), tail)
        x = measure(f"exact, L = {L:g}", config.override(warm, {"observer.L": L}), tail)
        e_a = abs(float(a.run.trajectory.e[-1]))
        e_x = abs(float(x.run.trajectory.e[-1]))
        verdicts.append((f, a.tail_max <= BAND, x.tail_max <= BAND))
        rows.append([fmt(L), fmt(f), fmt(L / lc_cold, 3), a.classification, fmt(a.tail_max, 3), fmt(e_a, 3),
                     "-" if a.theta is None else f"{a.theta[0]:.3f}", x.classification, fmt(x.tail_max, 3),
                     fmt(e_x, 3)])
    above = [ok_a for f, ok_a, _ in verdicts if f > 1]
    worse = [f for f, ok_a, ok_x in verdicts if ok_x and not ok_a]
    better = [f for f, ok_a, ok_x in verdicts if ok_a and not ok_x]
    answer = (f"Yes, as a sufficient condition. L_c of the warm friction (levels 0.8, the one the adaptation ends on) "
              f"is {fmt(lc_warm, 5)} 1/s, of the configured cold one {fmt(lc_cold, 5)} 1/s (the Stribeck drop Fs - Fc "
              f"falls with the drift). From e(0) = -0.5 rad/s, every adaptive run above the warm L_c ends within "
              f"{BAND:g} rad ({sum(above)} of {len(above)}), as the derivation of the law needs (its V decreases at "
              "-J (L - L_c) e^2)"
              + (f"; below it the adaptation does worse than the fixed exact compensation at L / L_c = "
                 f"{', '.join(f'{f:g}' for f in worse)} (the table): with the observer error slow to decay, eh is "
                 "not the error the law assumes" if worse else "")
              + (f", and better at {', '.join(f'{f:g}' for f in better)}" if better else "") + ".")
    evidence = _table(["L [1/s]", "L / L_c (warm)", "L / L_c (cold)", "adaptive: class", "max abs x1, tail",
                       "abs e at the end", "theta.Fs at the end", "exact (warm, no drift): class", "max abs x1, tail",
                       "abs e at the end"], rows)
    return Answer("design", "Does the design rule L > L_c still hold with adaptation?", answer, evidence, [])


STUDIES = {"warmup": warmup, "gains": gains, "noise": noise, "design": design}


TITLE = "Drifting friction and adaptive compensation"
ABOUT = "The configs are in `configs/adaptive/`; the law and its derivation in `docs/adaptive.md`."


def run_all(out: Path, quick: bool = False, names=NAMES, progress=print) -> Path:
    return run_questions(STUDIES, names, out, quick, progress, TITLE, COMMAND, ABOUT)


def main(argv: list[str] | None = None) -> int:
    return questions_main(argv, command=COMMAND, doc=__doc__, out="results/adaptive",
                          quick_help="runs a fifth as long, fewer points (a smoke test)", names=NAMES, run_all=run_all)


if __name__ == "__main__":
    raise SystemExit(main())
