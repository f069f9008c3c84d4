"""Figure of a continuation result (result-file kind ``branch``): the branch of limit cycles."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from ._common import _axis_label, _group, _new_figure, _title
from .registry import kind


def stability_runs(x: np.ndarray, y: np.ndarray, stable: np.ndarray):
    """Pieces of a branch of one stability each, joined at the change points."""
    start = 0
    for i in range(1, len(x) + 1):
        if i == len(x) or stable[i] != stable[start]:
            stop = min(i + 1, len(x))
            yield x[start:stop], y[start:stop], bool(stable[start])
            start = i


@kind("branch", "branch of limit cycles: max x1 and period against the parameter, stable solid, unstable dashed, "
                "with the equilibrium and the special points (figures 5.2, 5.3)", files=("branch",))
def plot_branch(data: dict) -> Figure:
    """Branch of limit cycles (figures 5.2, 5.3): max x1 (linear and log) and period against the parameter."""
    g = _group(data, "branch", ("value", "period", "x1_max", "stable"))
    d = g["data"]
    v, T, a, st = (np.asarray(d[k]) for k in ("value", "period", "x1_max", "stable"))
    par = str(g["attrs"].get("parameter", "compensation.r"))
    sp = data["groups"].get("special", {"data": {}})["data"]
    origin = data["groups"].get("origin", {"data": {}})["data"]
    fig = _new_figure(12.0, 4.2)
    axes = fig.subplots(1, 3)
    for ax, y, log in ((axes[0], a, False), (axes[1], a, True), (axes[2], T, False)):
        for xs, ys, stable in stability_runs(v, y, st):
            ax.plot(xs, ys, color="C0", ls="-" if stable else "--", lw=1.4)
        if "values" in origin and y is a and not log:
            ov, os_ = np.asarray(origin["values"]), np.asarray(origin["stable"])
            for xs, ys, stable in stability_runs(ov, np.zeros_like(ov), os_):
                ax.plot(xs, ys, color="k", ls="-" if stable else "--", lw=1.0)
        kinds = [k.decode() if isinstance(k, bytes) else str(k) for k in sp.get("kind", [])]
        for k, sv, sx, sT in zip(kinds, sp.get("value", []), sp.get("x1_max", []), sp.get("period", []),
                                 strict=False):
            sy = sT if y is T else sx
            if log and sy <= 0:
                continue
            marker = {"fold": "o", "hopf": "s"}.get(k, "^")
            ax.plot([sv], [sy], marker=marker, color="C3", ms=6, ls="none")
        ax.set_xlabel(_axis_label(par))
        if log:
            ax.set_yscale("log")
    axes[0].set_ylabel(r"$\max(x_1)$ [rad]")
    axes[1].set_ylabel(r"$\max(x_1)$ [rad] (log)")
    axes[2].set_ylabel("period [s]")
    axes[0].set_title("limit cycles (solid stable, dashed unstable)")
    axes[1].set_title("near the Hopf point")
    axes[2].set_title("period")
    handles = [Line2D([], [], color="C0", ls="-", label="stable cycles"),
               Line2D([], [], color="C0", ls="--", label="unstable cycles"),
               Line2D([], [], color="k", ls="-", label="equilibrium (stable / unstable dashed)"),
               Line2D([], [], color="C3", marker="o", ls="none", label="fold (LPC)"),
               Line2D([], [], color="C3", marker="s", ls="none", label="Hopf")]
    axes[0].legend(handles=handles, fontsize=7, loc="upper right")
    _title(fig, data, "branch of limit cycles", skip=(par,))
    return fig
