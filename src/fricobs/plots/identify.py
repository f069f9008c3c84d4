"""Figures of ``fricobs identify`` (result-file kind ``identification``: thesis figures 2.3 and 2.4) and
``fricobs design`` (kind ``design``: the design chart)."""

from __future__ import annotations

import json

import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Patch

from ._common import _axis_label, _group, _new_figure, _title
from .registry import kind


@kind("friction_fit", "friction measurements (dots) and the fitted Stribeck curve per side (figures 2.3, 2.4)",
      files=("identification",))
def plot_friction_fit(data: dict) -> Figure:
    """One panel per side: the mean torque at each constant velocity and the fitted ``g(v) + b v``."""
    sides = [s for s in ("negative", "positive") if s in data["groups"]]
    fig = _new_figure(6.0 * len(sides), 4.8)
    axes = np.atleast_1d(fig.subplots(1, len(sides)))
    for ax, side in zip(axes, sides, strict=True):
        g = _group(data, side, ("velocity", "torque", "curve_velocity", "curve_torque"))
        d, a = g["data"], g["attrs"]
        sign = 1.0 if side == "positive" else -1.0
        ax.plot(sign * np.asarray(d["curve_velocity"]), sign * np.asarray(d["curve_torque"]), "-", lw=1.5,
                label="fit")
        ax.plot(sign * np.asarray(d["velocity"]), sign * np.asarray(d["torque"]), "o", ms=4, label="measurements")
        text = "\n".join(f"{k} = {a[k]:.4g}" + (f" ± {a[k + '_error']:.2g}" if isinstance(a.get(k + "_error"), float)
                                                 and np.isfinite(a[k + "_error"]) else "")
                         for k in ("Fs", "Fc", "vs", "b", "beta") if k in a)
        # clear of the curve: above the viscous line on the positive side, below it on the negative side
        ax.text(0.3 if side == "positive" else 0.97, 0.97 if side == "positive" else 0.03, text,
                transform=ax.transAxes, va="top" if side == "positive" else "bottom",
                ha="left" if side == "positive" else "right", fontsize=8, bbox={"fc": "white", "alpha": 0.8})
        ax.set_xlabel(r"velocity $\dot q$ [rad/s]")
        ax.set_ylabel("torque [Nm]")
        ax.set_title(f"{side} velocity (figure {'2.4' if side == 'positive' else '2.3'})")
        ax.legend(loc="lower right" if side == "positive" else "lower left")
    _title(fig, data, "friction identification", extra="")
    return fig


@kind("design", "worst-case steady-state error bound over L and r, limit-cycle and unstable-observer regions "
      "shaded", files=("design",))
def plot_design(data: dict) -> Figure:
    """The worst-case error bound over (L, r) at the recommended n1, n2, with the excluded regions shaded."""
    g = _group(data, "grid", ("axis0", "axis1", "axis2", "axis3", "error", "limit_cycle_possible",
                              "observer_unstable_possible"))
    d, a = g["data"], g["attrs"]
    rec = a.get("recommended")
    rec = json.loads(rec) if isinstance(rec, str) and rec else None
    L, r = np.asarray(d["axis0"], float), np.asarray(d["axis3"], float)
    i1, i2 = (rec["index"][1], rec["index"][2]) if rec else (0, 0)
    err = np.asarray(d["error"], float)[:, i1, i2, :]
    cyc = np.asarray(d["limit_cycle_possible"], bool)[:, i1, i2, :]
    uns = np.asarray(d["observer_unstable_possible"], bool)[:, i1, i2, :]
    fig = _new_figure(7.5, 6.0)
    ax = fig.subplots()
    z = err.T
    if np.nanmax(z) > np.nanmin(z) and min(z.shape) > 1:
        filled = ax.contourf(L, r, z, levels=12, cmap="viridis")
        lines = ax.contour(L, r, z, levels=filled.levels, colors="k", linewidths=0.5)
        ax.clabel(lines, lines.levels[::2], fontsize=7, fmt="%.3g")
    else:
        filled = ax.pcolormesh(L, r, z, cmap="viridis", shading="nearest")
    fig.colorbar(filled, ax=ax, label=r"worst-case $\max|x_1^*|$ [rad]")
    # the excluded regions are half-planes (r > r_safe; L <= worst-case L_c): drawn at their exact edges,
    # not where a contour of the gridded masks would interpolate them
    r_safe, L_c = float(a.get("r_safe", np.nan)), float(a.get("L_c_worst", np.nan))
    if cyc.any() and np.isfinite(r_safe):
        ax.axhspan(r_safe, r.max(), fc="none", ec="red", hatch="//", lw=0)
        ax.axhline(r_safe, color="red", lw=1.5)
    if uns.any() and np.isfinite(L_c):
        ax.axvspan(L.min(), min(L_c, L.max()), fc="none", ec="orange", hatch="\\\\", lw=0)
        ax.axvline(L_c, color="orange", lw=1.5)
    handles = [Patch(fc="none", ec="red", hatch="//", label="limit cycle possible (over-compensation)"),
               Patch(fc="none", ec="orange", hatch="\\\\", label=r"unstable observer error possible ($L \leq L_c$)")]
    ax.set_xlim(L.min(), L.max())
    ax.set_ylim(r.min(), r.max())
    if rec:
        ax.plot([rec["L"]], [rec["r"]], "w*", ms=16, mec="k", label="recommended")
        handles.append(ax.lines[-1])
    ax.legend(handles=handles, loc="lower left", fontsize=8)
    ax.set_xlabel(_axis_label("observer.L"))
    ax.set_ylabel(_axis_label("compensation.r"))
    ax.grid(False)
    n1, n2 = np.asarray(d["axis1"], float)[i1], np.asarray(d["axis2"], float)[i2]
    ax.set_title(rf"robust design, drift $\pm${100 * float(a.get('drift', 0)):.3g} %: $n_1$ = {n1:.4g}, "
                 rf"$n_2$ = {n2:.4g}")
    _title(fig, data, "design chart", skip=("observer.L", "compensation.r", "controller.n1", "controller.n2"))
    return fig
