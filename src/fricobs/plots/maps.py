"""Figures over a grid: the equilibrium-set gain map (result-file kind ``gain_map``) and the
observer-error Lyapunov regions (``lyapunov_regions``)."""

from __future__ import annotations

from pathlib import Path

import matplotlib as mpl
import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from .. import results
from ._common import X2, XH, _axis_label, _group, _log_spaced, _new_figure, _title
from .registry import kind


def _gain_map_keys(path: Path) -> tuple[str, str]:
    """Dotted config keys of the map's axes (attribute ``key`` of ``axis0``, ``axis1``)."""
    attrs = results.read_dataset_attrs(path, "map")
    return tuple(str(attrs.get(f"axis{i}", {}).get("key", f"axis{i}")) for i in range(2))


@kind("gain_map", "contour of max |x1*| over two config keys (figure 5.6)", files=("gain_map",))
def plot_gain_map(data: dict) -> Figure:
    """Contour of the maximum steady-state position error max |x1*| over two keys (figure 5.6)."""
    g = _group(data, "map", ("x1_max", "axis0", "axis1"))
    z = np.asarray(g["data"]["x1_max"], float)
    a0, a1 = np.asarray(g["data"]["axis0"], float), np.asarray(g["data"]["axis1"], float)
    k0, k1 = _gain_map_keys(data["path"])
    fig = _new_figure(7.5, 6.0)
    ax = fig.subplots()
    zz = z.T  # rows: axis1 (vertical), columns: axis0 (horizontal)
    finite = np.isfinite(zz)
    if finite.any() and np.nanmax(zz) > np.nanmin(zz) and min(zz.shape) > 1:
        filled = ax.contourf(a0, a1, zz, levels=12, cmap="viridis")
        lines = ax.contour(a0, a1, zz, levels=filled.levels, colors="k", linewidths=0.6)
        ax.clabel(lines, lines.levels[::2], fontsize=8, fmt="%.3g")
    else:  # constant or one-row maps: no contours to draw
        filled = ax.pcolormesh(a0, a1, zz, cmap="viridis", shading="nearest")
        ax.text(0.5, 0.5, "constant over the grid", transform=ax.transAxes, ha="center", va="center",
                bbox={"fc": "white", "alpha": 0.8})
    fig.colorbar(filled, ax=ax, label=r"$\max|x_1^*|$ [rad]")
    ax.set_xlabel(_axis_label(k0))
    ax.set_ylabel(_axis_label(k1))
    ax.grid(False)
    if _log_spaced(a0):
        ax.set_xscale("log")
    if _log_spaced(a1):
        ax.set_yscale("log")
    ax.set_title("maximum steady-state position error")
    _title(fig, data, "equilibrium-set gain map", skip=(k0, k1))
    return fig


@kind("lyapunov", "regions where dV/dt > 0 for each L, and e = 0 (figures 3.2, 4.5)", files=("lyapunov_regions",))
def plot_lyapunov(data: dict) -> Figure:
    """Regions where dV/dt > 0 (solid) for each L, and the zero observer-error set (figures 3.2, 4.5)."""
    g = _group(data, "regions", ("x2", "xh", "L", "vdot"))
    d = g["data"]
    x2, xh, Ls, vdot = (np.asarray(d[k], float) for k in ("x2", "xh", "L", "vdot"))
    positive = np.asarray(d["positive"], bool) if "positive" in d else vdot > 0
    fig = _new_figure(7.5, 6.5)
    ax = fig.subplots()
    cmap = mpl.colormaps["viridis"]
    handles = []
    for i, L in enumerate(Ls):
        colour = cmap(i / max(len(Ls) - 1, 1) * 0.9)
        has = bool(positive[i].any())
        if has and np.nanmax(vdot[i]) > 0 > np.nanmin(vdot[i]):
            ax.contour(x2, xh, vdot[i], levels=[0.0], colors=[colour], linewidths=1.4)
        label = f"L = {L:g}" + ("" if has else " (no region)") + (" (whole grid)" if positive[i].all() else "")
        handles.append(Line2D([], [], color=colour, lw=1.4, ls="-" if has else ":", label=label))
    lo, hi = max(x2.min(), xh.min()), min(x2.max(), xh.max())
    ax.plot([lo, hi], [lo, hi], "k--", lw=1.0)
    handles.append(Line2D([], [], color="k", ls="--", lw=1.0, label=r"$e = 0$ ($x_2 = \hat{x}_2$)"))
    ax.set_xlim(x2.min(), x2.max())
    ax.set_ylim(xh.min(), xh.max())
    ax.set_xlabel(X2)
    ax.set_ylabel(XH)
    ax.ticklabel_format(axis="both", style="sci", scilimits=(-3, 4), useMathText=True)
    ax.legend(handles=handles, loc="best", title=r"$\dot V > 0$ inside")
    ax.set_title(r"regions where $\dot V > 0$, $V = e^2/2$")
    bound = g["attrs"].get("bound")
    extra = f"bound $L$ = {bound:.2f} 1/s" if isinstance(bound, (int, float)) else ""
    _title(fig, data, "observer-error Lyapunov regions", skip=("observer.L",), extra=extra)
    return fig
