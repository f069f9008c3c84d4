"""Figures of a sweep (result-file kind ``sweep``): the brute-force bifurcation diagram and the
coexisting attractors, grouped by :mod:`fricobs.sweep.attractors`."""

from __future__ import annotations

import json

import matplotlib as mpl
import numpy as np
from matplotlib.figure import Figure

from ..errors import UserError
from ..sweep import attractors
from ._common import X1, _axis_label, _group, _log_spaced, _new_figure, _num, _title
from .registry import kind

CLASS_STYLE = {  # classification: (colour, marker, label)
    "rest_origin": ("C2", "o", "rest at the origin"),
    "rest_set": ("C0", "o", "rest in the equilibrium set ($x_1$ final)"),
    "periodic": ("C3", "_", r"limit cycle ($\pm\max|x_1|$ over the tail)"),
    "unresolved": ("0.55", "x", r"unresolved ($\pm\max|x_1|$ over the tail)"),
    "failed": ("k", "x", "failed (at 0)"),
}


def _sweep_table(data: dict) -> tuple[dict, list[str]]:
    """The sweep table's columns (text decoded) and the swept keys."""
    g = _group(data, "sweep", ("index", "classification", "x1_final", "x1_max_abs", "period", "ic"))
    table = {}
    for name, values in g["data"].items():
        values = np.asarray(values)
        if values.dtype.kind in "OS":
            values = np.asarray([v.decode() if isinstance(v, bytes) else str(v) for v in values], dtype=object)
        table[name] = values
    axes = json.loads(g["attrs"].get("axes") or "[]")
    return table, axes


def _initial_state(table: dict, data: dict, name: str) -> np.ndarray:
    """The column ``x0_k`` of a sweep table holding the initial value of state ``name`` (the sweep's ``states``;
    files written before the attribute: the thesis loop's ``[x1, x2, xh]``)."""
    states = json.loads(data["groups"]["sweep"]["attrs"].get("states") or '["x1", "x2", "xh"]')
    return table[f"x0_{states.index(name) + 1}"]


def _swept_parameter(data: dict, table: dict, axes: list[str]) -> str:
    """The first numeric swept key: the horizontal axis."""
    numeric = [a for a in axes if table[a].dtype.kind in "fiu"]
    if not numeric:
        raise UserError(f"{data['path']}: the sweep has no numeric swept parameter to draw on the horizontal axis")
    return numeric[0]


def _others(table: dict, axes: list[str], key: str) -> tuple[list[tuple[str, tuple]], list[str]]:
    """Combinations of the other swept keys: one panel each."""
    rest = [a for a in axes if a != key]
    n = len(table["index"])
    combos = list(dict.fromkeys(tuple(table[a][i] for a in rest) for i in range(n)))
    if len(combos) > 6:
        raise UserError(f"{_keys_name(rest)}: {len(combos)} combinations of the other swept keys; a bifurcation "
                        "figure draws at most 6 (one panel each): sweep fewer values")
    return [(", ".join(f"{a} = {_num(v)}" for a, v in zip(rest, c, strict=True)), c) for c in combos], rest


def _keys_name(keys: list[str]) -> str:
    """Swept keys for a message (``sweep`` when there are none)."""
    return ", ".join(keys) or "sweep"


def _x_scale(ax, values: np.ndarray) -> None:
    """A log horizontal axis when the swept ``values`` span more than three decades."""
    if _log_spaced(np.unique(values.astype(float))):
        ax.set_xscale("log")


@kind("bifurcation", "brute-force bifurcation diagram: steady-state x1 against the swept parameter (5.9, 5.10, 6.8)",
      files=("sweep",))
def plot_bifurcation(data: dict) -> Figure:
    """Steady-state x1 against the swept parameter: rest states at x1_final, cycles at +-max|x1| (5.9, 5.10, 6.8)."""
    table, axes = _sweep_table(data)
    key = _swept_parameter(data, table, axes)
    panels, rest = _others(table, axes, key)
    fig = _new_figure(8.5, 2.0 + 3.2 * len(panels))
    subplots = np.atleast_1d(fig.subplots(len(panels), 1, sharex=True, squeeze=False).ravel())
    x = table[key].astype(float)
    classes = table["classification"]
    for ax, (label, combo) in zip(subplots, panels, strict=True):
        sel = np.ones(len(x), bool)
        for a, v in zip(rest, combo, strict=True):
            sel &= table[a] == v
        for cls, (colour, marker, text) in CLASS_STYLE.items():
            m = sel & (classes == cls)
            if not m.any():
                continue
            if cls in ("rest_origin", "rest_set"):
                ax.plot(x[m], table["x1_final"][m], marker, color=colour, ms=3.5, ls="none", label=text)
            elif cls == "failed":
                ax.plot(x[m], np.zeros(m.sum()), marker, color=colour, ms=5, ls="none", label=text)
            else:
                amp = table["x1_max_abs"][m]
                ax.plot(np.r_[x[m], x[m]], np.r_[amp, -amp], marker, color=colour, ms=7, mew=1.6, ls="none",
                        label=text)
        ax.axhline(0.0, color="0.3", lw=0.6)
        ax.set_ylabel(X1)
        ax.set_title(label or "steady state against the swept parameter")
        ax.legend(loc="best")
        ax.ticklabel_format(axis="y", style="sci", scilimits=(-3, 4), useMathText=True)
    subplots[-1].set_xlabel(_axis_label(key))
    _x_scale(subplots[-1], x)
    n_ic = len(np.unique(table["ic"]))
    _title(fig, data, f"bifurcation diagram by brute force ({n_ic} initial state(s) per value)", skip=tuple(axes))
    return fig


@kind("coexistence", "distinct attractors per parameter value and the initial states reaching each (4.7, 6.1)",
      files=("sweep",))
def plot_coexistence(data: dict) -> Figure:
    """Distinct attractors per parameter value, their extents and which initial states reach them (4.7, 6.1)."""
    table, axes = _sweep_table(data)
    key = _swept_parameter(data, table, axes)
    groups = attractors.group(data=table, axes=axes)
    fig = _new_figure(8.5, 10.0)
    count_ax, extent_ax, basin_ax = fig.subplots(3, 1, height_ratios=(1, 2, 2))
    xs = [float(g.values[axes.index(key)]) for g in groups]
    count_ax.plot(xs, [len(g.attractors) for g in groups], "o-", color="C4", ms=4)
    count_ax.set_ylabel("attractors")
    count_ax.set_xlabel(_axis_label(key))
    count_ax.yaxis.set_major_locator(mpl.ticker.MaxNLocator(integer=True))
    count_ax.set_ylim(0, max(len(g.attractors) for g in groups) + 1)
    count_ax.set_title(f"distinct attractors per parameter value (relative tolerance {attractors.RTOL:g})")
    n_ic = max(len(g.rows) for g in groups)
    shown = set()
    for xv, g in zip(xs, groups, strict=True):
        for att in g.attractors:
            colour, marker, text = CLASS_STYLE[att.classification]
            size = 3 + 9 * len(att.rows) / n_ic
            label = text if att.classification not in shown else None
            shown.add(att.classification)
            if att.classification == "rest_set":
                extent_ax.plot([xv, xv], [att.x1_low, att.x1_high], "-", color=colour, lw=2, label=label)
                extent_ax.plot([xv], [att.x1_high], marker, color=colour, ms=size)
            elif att.classification in ("rest_origin", "failed"):
                extent_ax.plot([xv], [0.0], marker, color=colour, ms=size, ls="none", label=label)
            else:
                extent_ax.plot([xv, xv], [att.x1_max_abs, -att.x1_max_abs], marker, color=colour, ms=size,
                               mew=1.6, ls="none", label=label)
    extent_ax.axhline(0.0, color="0.3", lw=0.6)
    extent_ax.set_ylabel(X1)
    extent_ax.set_xlabel(_axis_label(key))
    extent_ax.set_title("attractors (marker size: share of initial states)")
    extent_ax.legend(loc="best")
    for ax in (count_ax, extent_ax):
        _x_scale(ax, np.asarray(xs))
    best = max(groups, key=lambda g: len(g.attractors))
    for k, att in enumerate(best.attractors):
        rows = np.asarray(att.rows)
        desc = CLASS_STYLE[att.classification][2].split(" (")[0]
        if att.period is not None:
            desc += f", T = {att.period:.4g} s"
        if att.classification != "rest_origin":
            desc += f", max|x1| = {att.x1_max_abs:.3g}"
        basin_ax.plot(_initial_state(table, data, "x1")[rows], _initial_state(table, data, "xh")[rows], "o",
                      color=f"C{k % 10}", ms=5, ls="none",
                      label=f"{desc} ({len(rows)})")
    where = ", ".join(f"{a} = {_num(v)}" for a, v in zip(axes, best.values, strict=True))
    basin_ax.set_title(f"initial states by the attractor they reach, at {where}")
    basin_ax.set_xlabel("$x_1(0)$ [rad]")
    basin_ax.set_ylabel(r"$\hat{x}_2(0)$ [rad/s]")
    basin_ax.legend(loc="best")
    _title(fig, data, "coexisting attractors", skip=tuple(axes))
    return fig
