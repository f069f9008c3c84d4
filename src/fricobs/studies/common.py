"""What the studies share: the setup's constants, loading a study's config, running one point, figures.

A study's config is an ordinary config with a ``sweep:`` section (``configs/experiments/NAME.yaml``);
:func:`load_study` expands it (with the study's reduced ``--quick`` overrides and axes) and
:func:`run_one` runs one of its points, refining the engine's steady-state class into a
:func:`verdict`. States are read by name (:func:`fricobs.analysis.measured.measured`).
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from .. import config, experiment, results
from .._format import fmt
from ..analysis.measured import measured as measured_signals
from ..errors import RunError
from ..sweep import spec as sweep_spec

Q = 3.835e-5  # rad per encoder count at the link (thesis chapter 6)
OSC_COUNTS = 10  # motion over the tail smaller than this many counts (peak to peak) is "dither"
DECAY = 0.5  # an unresolved tail whose second half moves less than DECAY x the first half is "settling"
COMMAND = "python -m fricobs.studies.sampled"
SWITCH = {"friction.treatment": "switch", "friction.eta": 1e-9}  # the thesis's band model, for the checks
# continuous references with the exact model: approaching the origin, its stick/slip phases accumulate
# (ever shorter phases); a small step budget turns that into a quick failure and the switch model reruns it
CONTINUOUS_STEPS = 200_000
# the fallback of a failed continuous reference: the switch model with a large step budget
CONTINUOUS_FALLBACK = {**SWITCH, "simulation.max_steps": 5_000_000}


# ------------------------------------------------------------------ steady state


def tail_mask(t, tail: float | None) -> np.ndarray:
    """Boolean mask of the samples in the last ``tail`` seconds of ``t`` (all samples for ``None``)."""
    t = np.asarray(t, dtype=float)
    if tail is None:
        return np.ones(t.shape, dtype=bool)
    return t >= t[-1] - tail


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


# ------------------------------------------------------------------ configs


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

    @property
    def ics(self) -> list[list[float]]:
        """The initial states of the sweep."""
        return self.spec.ics(self.base)

    def config(self, overrides: dict) -> config.Config:
        """The base config with ``overrides`` (a point, or a variant such as the continuous loop)."""
        return config.override(self.base, overrides)


def load_study(name: str, quick: tuple[list[str], list[str]] | None = None, where: Path | None = None) -> Study:
    """Load ``configs/experiments/NAME.yaml``.

    ``quick``: the ``(--set overrides, --axis replacements)`` of a reduced run (each study's ``QUICK``),
    or ``None`` for the config as it is.
    """
    path = Path(where or config_dir()) / f"{name}.yaml"
    sets, axes = quick or ([], [])
    base, sections = config.load_with_sections(path, sets, ("sweep",))
    spec = sweep_spec.parse(sections["sweep"], base, extra_axes=[sweep_spec.parse_axis_option(a) for a in axes])
    sweep_spec.validate(base, spec)
    return Study(name, base, spec, path)


# ------------------------------------------------------------------ runs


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

    @property
    def failed(self) -> bool:
        """The solver failed (and there was no fallback): no steady state."""
        return self.steady is None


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
        note = f"{exc} -> rerun with {', '.join(f'{k}={fmt(v)}' for k, v in fallback.items())}"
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


def continuous(st: Study, overrides: dict, keep: str = "none") -> Run:
    """The continuous loop (no ``sampling``) of ``st`` with ``overrides``, the exact model first: a run that
    fails within :data:`CONTINUOUS_STEPS` is rerun with :data:`CONTINUOUS_FALLBACK`."""
    cfg = st.config({"sampling": None, **overrides, "simulation.max_steps": CONTINUOUS_STEPS})
    return run_one(cfg, st.tail, fallback=CONTINUOUS_FALLBACK, keep=keep)


def write_run(path: Path, run: Run) -> Path:
    """Write a run kept with ``keep="all"`` as a simulation file (``fricobs plot`` reads it)."""
    results.write_simulation(path, run.exp.trajectory, run.cfg, run.exp.summary, COMMAND)
    return path


# ------------------------------------------------------------------ figures


def figure(width: float, height: float) -> Figure:
    """A constrained-layout figure of ``width`` x ``height`` inches on its own Agg canvas (no pyplot)."""
    fig = Figure(figsize=(width, height), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


# ------------------------------------------------------------------ the studies' command line


def questions_main(argv, *, command: str, doc: str, out: str, quick_help: str, names: tuple, run_all) -> int:
    """``python -m <study> --out DIR [--quick] [--only NAME ...]`` of a study of questions: ``run_all(out,
    quick=, names=, progress=)`` writes its REPORT.md; progress goes to stderr."""
    ap = argparse.ArgumentParser(prog=command, description=doc.split("\n\n")[0])
    ap.add_argument("--out", type=Path, default=Path(out), help="output folder")
    ap.add_argument("--quick", action="store_true", help=quick_help)
    ap.add_argument("--only", action="append", choices=names, help="run only this question (repeatable)")
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    path = run_all(args.out, quick=args.quick, names=tuple(args.only or names),
                   progress=lambda msg: print(msg, file=sys.stderr, flush=True))
    print(f"{path} written; run time {fmt(time.perf_counter() - t0, decimals=1, unit='s')}")
    return 0
