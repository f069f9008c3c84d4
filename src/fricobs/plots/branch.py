"""Figure of a continuation result (result-file kind ``branch``): the branch of limit cycles."""

from __future__ import annotations

import json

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
    g = _group(data, "branch", ("value", "period", "stable"))
    d = g["data"]
    v, T, st = (np.asarray(d[k]) for k in ("value", "period", "stable"))
    # the one-link loop's max x1; an arm's amplitude per joint (its positions about the set point)
    states = g["attrs"].get("states") or "[]"
    states = json.loads(states) if isinstance(states, str) else list(states)
    joints = [k.split(".", 1)[1] for k in states if k.startswith("x1.") and f"amplitude.{k[3:]}" in d]
    if joints:
        curves = [(np.asarray(d[f"amplitude.{j}"]), f"C{k}", j) for k, j in enumerate(joints)]
        label = "amplitude of $x_1$ about $q_{ref}$"
    else:
        curves = [(np.asarray(_group(data, "branch", ("x1_max",))["data"]["x1_max"]), "C0", None)]
        label = r"$\max(x_1)$"
    par = str(g["attrs"].get("parameter", "compensation.r"))
    sp = data["groups"].get("special", {"data": {}})["data"]
    origin = data["groups"].get("origin", {"data": {}})["data"]
    kinds = [k.decode() if isinstance(k, bytes) else str(k) for k in sp.get("kind", [])]
    fig = _new_figure(12.0, 4.2)
    axes = fig.subplots(1, 3)
    for ax, quantity, log in ((axes[0], "size", False), (axes[1], "size", True), (axes[2], "period", False)):
        for a, colour, _ in (curves if quantity == "size" else [(T, "C0", None)]):
            for xs, ys, stable in stability_runs(v, a, st):
                ax.plot(xs, ys, color=colour, ls="-" if stable else "--", lw=1.4)
            for k, sv, sx, sT, si in zip(kinds, sp.get("value", []), sp.get("x1_max", []), sp.get("period", []),
                                         sp.get("index", []), strict=False):
                if quantity == "period":
                    sy = sT
                elif joints:  # an arm: the joint's amplitude at the branch point at (or just before) it
                    sy = a[min(max(int(si), 0), len(a) - 1)] if k != "hopf" else 0.0
                else:
                    sy = sx
                if log and sy <= 0:
                    continue
                marker = {"fold": "o", "hopf": "s"}.get(k, "^")
                ax.plot([sv], [sy], marker=marker, color="C3", ms=6, ls="none")
        if "values" in origin and quantity == "size" and not log:
            ov, os_ = np.asarray(origin["values"]), np.asarray(origin["stable"])
            for xs, ys, stable in stability_runs(ov, np.zeros_like(ov), os_):
                ax.plot(xs, ys, color="k", ls="-" if stable else "--", lw=1.0)
        ax.set_xlabel(_axis_label(par))
        if log:
            ax.set_yscale("log")
    axes[0].set_ylabel(f"{label} [rad]")
    axes[1].set_ylabel(f"{label} [rad] (log)")
    axes[2].set_ylabel("period [s]")
    axes[0].set_title("limit cycles (solid stable, dashed unstable)")
    axes[1].set_title("near the Hopf point")
    axes[2].set_title("period")
    handles = [Line2D([], [], color="C0", ls="-", label="stable cycles"),
               Line2D([], [], color="C0", ls="--", label="unstable cycles"),
               Line2D([], [], color="k", ls="-", label="equilibrium (stable / unstable dashed)"),
               Line2D([], [], color="C3", marker="o", ls="none", label="fold (LPC)"),
               Line2D([], [], color="C3", marker="s", ls="none", label="Hopf")]
    handles += [Line2D([], [], color=colour, ls="-", label=f"joint {name}") for _, colour, name in curves if name]
    axes[0].legend(handles=handles, fontsize=7, loc="upper right")
    _title(fig, data, "branch of limit cycles", skip=(par,))
    return fig
