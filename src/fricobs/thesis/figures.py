"""Figures that combine several runs (the thesis overlays solutions: figures 4.9, 4.10, 5.5, 5.7, 5.8, 6.1, 6.2).

Drawn like :mod:`fricobs.plots` (Agg canvas, its style, saved by :func:`fricobs.plots.save`) from
stored results only.
"""

from __future__ import annotations

import matplotlib as mpl
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from .. import plots


def _figure(width: float, height: float) -> Figure:
    fig = Figure(figsize=(width, height), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def _x0(sim) -> str:
    return "[" + ", ".join(f"{v:g}" for v in sim.cfg.simulation.x0) + "]"


def phase_overlay(sims, labels, path, title: str, after: float | None = None, eq_set=None, zoom: float | None = None):
    """x̂2 against x1 (the projection on x2 = 0) of several runs; ``after``: drop t < after; ``eq_set``: draw
    the equilibrium set (5.8)-(5.10) on the line (5.9); ``zoom``: a second panel of half width ``zoom`` rad."""
    with mpl.rc_context(plots.STYLE):
        fig = _figure(11.0 if zoom else 6.5, 5.5)
        axes = fig.subplots(1, 2) if zoom else [fig.subplots(1, 1)]
        for ax in axes:
            for k, (sim, label) in enumerate(zip(sims, labels, strict=True)):
                sel = np.ones(len(sim.t), bool) if after is None else np.asarray(sim.t) >= after
                x = np.asarray(sim.x)[sel]
                ax.plot(x[:, 0], x[:, 2], color=f"C{k % 10}", lw=1.0, label=label)
                ax.plot(x[-1:, 0], x[-1:, 2], "x", color=f"C{k % 10}", ms=7, mew=2)
            if eq_set is not None and not eq_set.empty:
                xh = np.array([eq_set.xh_min, eq_set.xh_max])
                ax.plot(-eq_set.x1_per_xh * xh, xh, color="k", lw=3, alpha=0.45, label="equilibrium set (5.8)-(5.10)")
            ax.set_xlabel(plots.X1)
            ax.set_ylabel(plots.XH)
            ax.ticklabel_format(axis="both", style="sci", scilimits=(-3, 4), useMathText=True)
        if zoom:
            axes[1].set_xlim(-zoom, zoom)
            axes[1].set_ylim(-zoom * 0.5, zoom * 0.5)
            axes[1].set_title("zoomed in")
        axes[0].legend(loc="best", fontsize=8)
        axes[0].set_title("projection on the plane $x_2 = 0$" + (f", t ≥ {after:g} s" if after else ""))
        fig.suptitle(title)
        plots.save(fig, path)


def equilibrium_curves(cfgs, sets, path, title: str):
    """Figure 5.5: |(b + L J) x̂2 + r g(x̂2)| against x̂2 > 0 per L, the level F_s, and the set where it lies below."""
    with mpl.rc_context(plots.STYLE):
        fig = _figure(8.0, 5.5)
        ax = fig.subplots(1, 1)
        for k, (cfg, res) in enumerate(zip(cfgs, sets, strict=True)):
            s = cfg.friction.sides()[0]
            k_gain = cfg.observer_b() + cfg.observer.L * cfg.plant.J
            v = np.linspace(1e-6, 0.3, 600)
            m = k_gain * v + cfg.compensation.r * (s.Fc + (s.Fs - s.Fc) * np.exp(-((v / s.vs) ** s.beta)))
            ax.plot(v, m, color=f"C{k % 10}", label=f"L = {cfg.observer.L:g}: max $\\hat{{x}}_2^*$ = {res.xh_max:.3g}")
            if res.xh_max > 0:
                ax.plot([0, res.xh_max], [s.Fs * 0.98] * 2, color=f"C{k % 10}", lw=4, alpha=0.6)
        s = cfgs[0].friction.sides()[0]
        ax.axhline(s.Fs, color="k", lw=1, ls="--", label="$F_s$")
        ax.set_xlabel(plots.XH)
        ax.set_ylabel(r"$(b + LJ)\hat{x}_2 + r\,g(\hat{x}_2)$ [Nm]")
        ax.set_ylim(0.3, 1.0)
        ax.legend(loc="upper left", fontsize=8)
        fig.suptitle(title)
        plots.save(fig, path)
