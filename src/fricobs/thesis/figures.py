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
                x1, xh = sim.state("x1")[sel], sim.state("xh")[sel]
                ax.plot(x1, xh, color=f"C{k % 10}", lw=1.0, label=label)
                ax.plot(x1[-1:], xh[-1:], "x", color=f"C{k % 10}", ms=7, mew=2)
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


def branch_overlay(branches, labels, path, title: str, zoom: tuple[float, float] = (0.9995, 1.012)):
    """Figure 5.2: max x1 of several branches against r (solid stable, dashed unstable), the origin (III) on the
    r axis, folds and Hopf points marked; panels: the whole branch, near r = 1 (the folds), log scale."""
    with mpl.rc_context(plots.STYLE):
        fig = _figure(13.0, 4.5)
        axes = fig.subplots(1, 3)
        for k, (br, label) in enumerate(zip(branches, labels, strict=True)):
            d = br["branch"]
            v, a, st = np.asarray(d["value"]), np.asarray(d["x1_max"]), np.asarray(d["stable"], bool)
            for ax in axes:
                for i, (xs, ys, stable) in enumerate(plots.stability_runs(v, a, st)):
                    ax.plot(xs, ys, color=f"C{k}", ls="-" if stable else "--", lw=1.3, label=label if i == 0 else None)
                for f in br["attrs"]["special"].get("folds", []):
                    ax.plot([f["r"]], [f["x1_max"]], "o", color=f"C{k}", ms=6)
                for h in br["attrs"]["special"].get("hopf", []):
                    ax.plot([h["r"]], [0.0], "s", color=f"C{k}", ms=6)
        origin = branches[0].get("origin")
        if origin is not None:
            ov, os_ = np.asarray(origin["values"]), np.asarray(origin["stable"], bool)
            for xs, ys, stable in plots.stability_runs(ov, np.zeros_like(ov), os_):
                axes[0].plot(xs, ys, color="k", ls="-" if stable else "--", lw=1.0)
        axes[0].set_title("branches (I, II) and the origin (III)")
        axes[1].set_xlim(*zoom)
        axes[1].set_ylim(0.0, 0.06)
        axes[1].set_title("near r = 1: the folds")
        axes[2].set_yscale("log")
        axes[2].set_title("log scale: cycles shrink to 0 at $r_b$")
        for ax in axes:
            ax.set_xlabel("r")
            ax.set_ylabel(r"$\max(x_1)$ [rad]")
        axes[0].legend(loc="best", fontsize=8)
        fig.suptitle(title)
        plots.save(fig, path)


def cycles_at(at: dict, layout, cfg, path, title: str):
    """Figure 5.4: the cycles of a branch at one r (group ``at``, states in ``layout``): x1, x2, e against t and
    f(x2) against x2."""
    from .. import params as P
    from ..model import friction as fr

    p = P.from_config(cfg)
    with mpl.rc_context(plots.STYLE):
        n = len(at["value"])
        fig = _figure(5.0 * n, 9.0)
        grid = fig.subplots(4, n, squeeze=False)
        for j in range(n):
            x, T = np.asarray(at["x"][j]), float(at["period"][j])
            t = np.asarray(at["tau"]) * T
            kind = "stable" if bool(at["stable"][j]) else "unstable"
            x1, x2, xh = layout.columns(x, "x1", "x2", "xh")
            ys = (x1, x2, x2 - xh)
            for ax, y, name in zip(grid[:3, j], ys, (plots.X1, "$x_2$ [rad/s]", "$e$ [rad/s]"), strict=True):
                ax.plot(t, y, color="C0" if kind == "stable" else "C3", lw=1.2)
                ax.set_ylabel(name)
                ax.ticklabel_format(axis="y", style="sci", scilimits=(-3, 4), useMathText=True)
            grid[0, j].set_title(f"{kind} cycle, r = {at['value'][j]:g}, T = {T:.4g} s")
            grid[2, j].set_xlabel("t [s]")
            v = np.linspace(x2.min(), x2.max(), 400)
            grid[3, j].plot(v, [fr.smooth(float(s), p) for s in v], color="k", lw=1.2)
            grid[3, j].set_xlabel("$x_2$ [rad/s]")
            grid[3, j].set_ylabel("$f(x_2)$ [Nm]")
            grid[3, j].ticklabel_format(axis="x", style="sci", scilimits=(-3, 4), useMathText=True)
        fig.suptitle(title)
        plots.save(fig, path)


def nonsmooth_branches(branches, labels, path, title: str, smooth=(), smooth_labels=(), brute=None):
    """Figures 5.9/5.10 (right): max|x1| of the stable non-smooth cycles against r - 1 (log-log), with the
    smooth branches' stable parts and brute-force simulations ``brute`` ({r: amplitude})."""
    with mpl.rc_context(plots.STYLE):
        fig = _figure(7.5, 5.5)
        ax = fig.subplots(1, 1)
        for k, (br, label) in enumerate(zip(branches, labels, strict=True)):
            d = br["branch"]
            v, a = np.asarray(d["value"]) - 1.0, np.asarray(d["x1_max"])
            ax.plot(v, a, "o-", color=f"C{k}", ms=4, lw=1.2, label=label)
            probe = br.get("probe")
            if probe is not None:
                for off, amp, cls in zip(probe["offset"], probe["x1_max_abs"], probe["classification"], strict=True):
                    cls = cls.decode() if isinstance(cls, bytes) else str(cls)
                    ax.plot([off], [max(float(amp), 1e-6)], "x" if cls.startswith("rest") else "D", color=f"C{k}",
                            ms=8, mew=2, label=f"simulated from the last cycle: {cls}"
                            + (" (|x1| at rest)" if cls.startswith("rest") else ""))
        for k, (br, label) in enumerate(zip(smooth, smooth_labels, strict=True)):
            d = br["branch"]
            v, a, st = np.asarray(d["value"]) - 1.0, np.asarray(d["x1_max"]), np.asarray(d["stable"], bool)
            sel = (v > 0) & (a > 0) & (np.arange(len(v)) > 0)  # the first point is the Hopf point (marginal)
            ax.plot(v[sel & st], a[sel & st], "-.", color=f"C{k + 4}", lw=1.0, label=label + " (stable)")
            ax.plot(v[sel & ~st], a[sel & ~st], ":", color=f"C{k + 4}", lw=1.0, label=label + " (unstable)")
        if brute:
            rs = sorted(brute)
            ax.plot([r - 1.0 for r in rs], [brute[r] for r in rs], "k*", ms=9, label="brute-force sweep")
        ax.axvline(1e-5, color="grey", lw=0.8, ls="--")
        ax.text(1e-5, 0.02, " thesis: r = 1 + 1e-5", color="grey", fontsize=8, rotation=90, va="bottom",
                transform=ax.get_xaxis_transform())
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("r - 1")
        ax.set_ylabel(r"$\max|x_1|$ of the cycle [rad]")
        ax.legend(loc="best", fontsize=7)
        fig.suptitle(title)
        plots.save(fig, path)


def projection(curves, path, title: str):
    """Figures 6.3-6.5 (right): x̂2 against the measured position, as ``fricobs plot --kind projection`` draws it,
    with short labels: ``curves`` are ``(x1, xh, label, dashed)`` (sampled: y_k, xh_k; continuous: x1, xh)."""
    with mpl.rc_context(plots.STYLE):
        fig = _figure(11.0, 5.5)
        axes = fig.subplots(1, 2)
        for k, (x1, xh, label, dashed) in enumerate(curves):
            n = len(x1)
            for ax, sel in ((axes[0], slice(None)), (axes[1], slice(3 * n // 4, None))):
                ax.plot(np.asarray(x1)[sel], np.asarray(xh)[sel], color=f"C{k % 10}", lw=1.0 if not dashed else 1.4,
                        ls="--" if dashed else "-", label=label)
        for ax, sub in zip(axes, ("whole runs", "last quarter of each run"), strict=True):
            ax.set_xlabel(plots.X1 + " (measured)")
            ax.set_ylabel(plots.XH)
            ax.set_title(sub)
            ax.ticklabel_format(axis="both", style="sci", scilimits=(-3, 4), useMathText=True)
        axes[1].legend(loc="best", fontsize=8)
        fig.suptitle(title)
        plots.save(fig, path)
