"""Figures of one simulation run (result-file kind ``simulation``): states, friction, torque,
phase, mode, and the measurable projection (also of several runs over each other)."""

from __future__ import annotations

import math

import matplotlib as mpl
import numpy as np
from matplotlib.figure import Figure

from .. import results
from ..analysis.measured import measured
from ._common import LOGE, X1, X2, XH, E, T, U, _group, _new_figure, _num, _state, _title, config_name, config_of
from .registry import kind


def _trajectory(data: dict, *names: str) -> dict:
    """The ``trajectory`` datasets, refused when ``t`` or one of ``names`` is missing."""
    return _group(data, "trajectory", ("t",) + names)["data"]


def _log10_abs_e(tr: dict) -> np.ndarray:
    """The stored log10|e| (finite below the float range), non-finite values masked."""
    if "log10_abs_e" in tr:
        w = np.asarray(tr["log10_abs_e"], float)
    else:  # older files: display-only fallback
        with np.errstate(divide="ignore"):
            w = np.log10(np.abs(np.asarray(tr["e"], float)))
    return np.where(np.isfinite(w), w, np.nan)


def _log_error_axis(ax, t, w) -> None:
    """log10|e| ``w`` against ``t`` on ``ax``, with its minimum and the gaps where e = 0 exactly."""
    ax.plot(t, w, color="C3", label=LOGE)
    ax.set_ylabel(LOGE)
    finite = np.isfinite(w)
    if not finite.any():
        ax.text(0.5, 0.5, "e = 0 exactly throughout", transform=ax.transAxes, ha="center", va="center")
        ax.set_ylim(-1, 1)
    else:
        lo = float(np.nanmin(w))
        ax.annotate(f"min = {lo:.6g}", xy=(0.99, 0.94), xycoords="axes fraction", ha="right", va="top",
                    fontsize=9, bbox={"boxstyle": "round", "fc": "white", "ec": "0.7", "alpha": 0.85})
        if finite.sum() < len(w):
            ax.text(0.01, 0.05, "gaps: e = 0 exactly", transform=ax.transAxes, fontsize=9, va="bottom")


@kind("states", "x1, x2 and x̂2, e, log10|e| against t (figures 3.3, 3.6, 4.7, 4.13)", files=("simulation",))
def plot_states(data: dict) -> Figure:
    """x1, x2 (with x̂2), e and log10|e| against time (figures 3.3, 3.6, 4.7, 4.13)."""
    tr = _trajectory(data, "x", "e")
    t, e = tr["t"], tr["e"]
    fig = _new_figure(8.5, 9.5)
    axes = fig.subplots(4, 1, sharex=True)
    axes[0].plot(t, _state(data, "x1"), color="C0", label="$x_1$")
    axes[0].set_ylabel(X1)
    axes[1].plot(t, _state(data, "x2"), color="C0", label="$x_2$")
    axes[1].plot(t, _state(data, "xh"), color="C1", ls="--", label=r"$\hat{x}_2$")
    axes[1].set_ylabel(r"$x_2$, $\hat{x}_2$ [rad/s]")
    axes[1].legend(loc="upper right")
    axes[2].plot(t, e, color="C2", label=r"$e = x_2 - \hat{x}_2$")
    axes[2].set_ylabel(E)
    axes[2].legend(loc="upper right")
    _log_error_axis(axes[3], t, _log10_abs_e(tr))
    axes[-1].set_xlabel(T)
    axes[0].set_title("states against time")
    _title(fig, data, "numerical solution")
    return fig


@kind("friction", "friction f(x2), compensation f(x̂2) and log10|e| against t (figures 3.4, 3.7)",
      files=("simulation",))
def plot_friction(data: dict) -> Figure:
    """Friction f(x2) and compensation f(x̂2) against time, with log10|e| (figures 3.4, 3.7)."""
    tr = _trajectory(data, "friction", "compensation", "e")
    t = tr["t"]
    r = (config_of(data).get("compensation") or {}).get("r", 1.0)
    fig = _new_figure(8.5, 6.5)
    top, bottom = fig.subplots(2, 1, sharex=True, height_ratios=(3, 2))
    top.plot(t, tr["friction"], color="C0", label="friction $f(x_2)$")
    comp = r"compensation $f(\hat{x}_2)$"
    if r != 1.0:
        comp += f" (applied scaled by r = {_num(r)})"
    top.plot(t, tr["compensation"], color="C1", ls="--", label=comp)
    top.set_ylabel("friction torque [Nm]")
    top.legend(loc="upper right")
    top.set_title("friction and friction compensation")
    _log_error_axis(bottom, t, _log10_abs_e(tr))
    bottom.set_xlabel(T)
    _title(fig, data, "friction and compensation")
    return fig


@kind("torque", "input torque u and ||x_b|| (log axis) against t (figure 4.14)", files=("simulation",))
def plot_torque(data: dict) -> Figure:
    """Input torque u against time and ||x_b|| on a log axis (figure 4.14)."""
    tr = _trajectory(data, "u", "uc", "x")
    t = tr["t"]
    fig = _new_figure(8.5, 6.5)
    top, bottom = fig.subplots(2, 1, sharex=True)
    top.plot(t, tr["u"], color="C0", label=r"$u = u_c + r\,f(\hat{x}_2)$")
    top.plot(t, tr["uc"], color="C2", ls="--", lw=1.0, label=r"$u_c = -n_1 x_1 - n_2 \hat{x}_2$")
    top.set_ylabel(U)
    top.legend(loc="upper right")
    top.set_title("input torque")
    norm = np.linalg.norm(tr["x"], axis=1)  # display only
    positive = norm > 0
    bottom.semilogy(t, np.where(positive, norm, np.nan), color="C0", label=r"$\|x_b\|$")
    if positive.any():
        bottom.set_ylim(bottom=max(norm[positive].min() * 0.5, 1e-300))
    if not positive.all():
        bottom.text(0.01, 0.05, "gaps: x_b = 0 exactly", transform=bottom.transAxes, fontsize=9, va="bottom")
    bottom.set_ylabel(r"$\|x_b\|$, $x_b = [x_1, x_2, \hat{x}_2]$")
    bottom.set_xlabel(T)
    _title(fig, data, "input torque and state norm")
    return fig


@kind("phase", "projection on the plane x2 = 0: x̂2 against x1 (figures 4.9, 5.7, 6.1)", files=("simulation",))
def plot_phase(data: dict) -> Figure:
    """Projection on the plane x2 = 0: x̂2 against x1, whole run and its last quarter (4.9, 5.7, 6.1)."""
    t = _trajectory(data, "x")["t"]
    x1, xh = _state(data, "x1"), _state(data, "xh")
    fig = _new_figure(11.0, 5.5)
    left, right = fig.subplots(1, 2)
    tail = t >= t[0] + 0.75 * (t[-1] - t[0])
    for ax, sel, title in ((left, slice(None), "whole run"),
                           (right, tail, f"last quarter, t ≥ {t[tail][0]:.3g} s")):
        ax.plot(x1[sel], xh[sel], color="C0", label="trajectory")
        first = "start" if ax is left else "start of the last quarter"
        ax.plot(x1[sel][:1], xh[sel][:1], "o", color="C2", ms=6, label=first)
        ax.plot(x1[-1:], xh[-1:], "x", color="C3", ms=8, mew=2, label="end")
        ax.set_xlabel(X1)
        ax.set_ylabel(XH)
        ax.set_title(title)
        ax.ticklabel_format(axis="both", style="sci", scilimits=(-3, 4), useMathText=True)
        ax.legend(loc="best")
    _title(fig, data, "projection on the plane $x_2 = 0$")
    return fig


@kind("mode", "stick/slip mode (stick, slip+, slip-) and x2 against t", files=("simulation",))
def plot_mode(data: dict) -> Figure:
    """Stick/slip mode (0 stick, 1 slip+, 2 slip-) along the time axis, under x2."""
    tr = _trajectory(data, "x", "mode")
    t, mode = tr["t"], np.asarray(tr["mode"], int)
    fig = _new_figure(8.5, 5.5)
    top, bottom = fig.subplots(2, 1, sharex=True, height_ratios=(3, 2))
    x2 = _state(data, "x2")
    top.plot(t, x2, color="C0", label="$x_2$")
    fr = config_of(data).get("friction") or {}
    eta = fr.get("eta") if fr.get("treatment") == "switch" else None
    if eta:
        for sign in (1, -1):
            top.axhline(sign * eta, color="0.4", ls=":", lw=1.0, label=r"$\pm\eta$ (stick band)" if sign > 0 else None)
    _symlog(top, x2, _linthresh(x2, eta))
    top.set_ylabel(X2 + " (symlog)")
    top.set_title("velocity")
    top.legend(loc="upper right")
    level = np.array([0, 1, -1])[np.clip(mode, 0, 2)]  # stick in the middle, slip+ above, slip- below
    bottom.step(t, level, where="post", color="C4", label="mode")
    bottom.set_yticks([-1, 0, 1], ["slip−", "stick", "slip+"])
    bottom.set_ylim(-1.5, 1.5)
    bottom.set_ylabel("mode")
    bottom.set_xlabel(T)
    changes = int(np.count_nonzero(np.diff(mode)))
    bottom.set_title(f"stick/slip mode ({changes} transitions)")
    _title(fig, data, "stick/slip mode")
    return fig


def _linthresh(x: np.ndarray, eta: float | None) -> float:
    """Linear range of a symlog velocity axis: the stick band, else the data's small values (<= 12 decades)."""
    if eta:
        return float(eta)
    a = np.abs(x[np.isfinite(x)])
    top = float(a.max()) if a.size and a.max() > 0 else 1.0
    small = float(a[a > 0].min()) if (a > 0).any() else top
    return max(small, top * 1e-12)


def _symlog(ax, x: np.ndarray, linthresh: float) -> None:
    """Symmetric log axis with at most about five labelled decades a side."""
    ax.set_yscale("symlog", linthresh=linthresh)
    a = np.abs(x[np.isfinite(x)])
    lo = math.floor(math.log10(linthresh))
    hi = math.ceil(math.log10(max(float(a.max()) if a.size else linthresh, linthresh)))
    step = max(1, math.ceil((hi - lo) / 5))
    decades = [10.0 ** d for d in range(hi, lo - 1, -step)]
    ax.set_yticks([-v for v in decades] + [0.0] + decades[::-1])
    ax.yaxis.set_minor_locator(mpl.ticker.NullLocator())


def _measured(data: dict) -> tuple[np.ndarray, np.ndarray, str]:
    """``(position, estimate, label)``: the samples ``y_k, xh_k`` of a sampled run, else ``x1, xh``."""
    group = data["groups"].get("samples")
    samples = group["data"] if group is not None and {"t", "y", "x"} <= set(group["data"]) else None
    tr = _trajectory(data, "x")
    m = measured(tr["t"], tr["x"], results.layout_of(data["groups"]["trajectory"]), samples)
    return m.y, m.xh, m.how


def plot_projection(datas: list[dict]) -> Figure:
    """x̂2 against the measured position of several runs over each other (figures 6.3-6.5):
    the projection the thesis compares with measurements, since only x1 and x̂2 are measured."""
    fig = _new_figure(11.0, 5.5)
    left, right = fig.subplots(1, 2)
    cfgs = [config_of(d) for d in datas]
    flats = [_flat(c) for c in cfgs]
    # parameters set in every run that differ between them; the sampling settings go in the tag
    common = set.intersection(*(set(f) for f in flats))
    varying = sorted(k for k in common if not k.startswith("sampling.") and len({f[k] for f in flats}) > 1)
    for i, data in enumerate(datas):
        y, xh, how = _measured(data)
        label = ", ".join(f"{k.rpartition('.')[2]} = {_num(flats[i][k])}" for k in varying) or config_name(data)
        smp = cfgs[i].get("sampling") or {}
        if smp:
            how = f"{_num(smp.get('rate'))} Hz" + "".join(
                f", {name} {_num(smp[key])}" for key, name in (("quantization", "q"), ("noise", "noise"),
                                                              ("delay", "delay")) if smp.get(key))
        label += f" ({how})"
        n = len(y)
        for ax, sel in ((left, slice(None)), (right, slice(3 * n // 4, None))):
            ax.plot(y[sel], xh[sel], color=f"C{i % 10}", lw=1.0, label=label)
    for ax, title in ((left, "whole runs"), (right, "last quarter of each run")):
        ax.set_xlabel(X1 + " (measured)")
        ax.set_ylabel(XH)
        ax.set_title(title)
        ax.ticklabel_format(axis="both", style="sci", scilimits=(-3, 4), useMathText=True)
        ax.legend(loc="best", fontsize="small")
    _title(fig, datas[0], "projection on the plane $x_2 = 0$, " + (f"{len(datas)} runs" if len(datas) > 1
                                                                      else "one run"),
           skip=tuple(varying))
    return fig


def _flat(cfg: dict) -> dict:
    """The scalar parameters of a config by dotted key (gains, friction, sampling), to label runs."""
    out = {}
    for section in ("controller", "observer", "compensation", "friction", "sampling"):
        for k, v in (cfg.get(section) or {}).items():
            if not isinstance(v, (dict, list)):
                out[f"{section}.{k}"] = v
    return out


@kind("projection", "the measurable projection: x̂2 against x1 (sampled runs: y_k) of one or several runs over each "
                    "other (figures 6.3-6.5); give several result files",
      files=("simulation",), several=plot_projection)
def _projection(data: dict) -> Figure:
    """The projection of one run: :func:`plot_projection` of ``[data]``."""
    return plot_projection([data])


BLOCK_STATES = ("z", "xh1", "q", "ua")
"""States of the blocks beyond the thesis (LuGre, full-order observer, integral action, actuator)."""


@kind("blocks", "the further blocks' states against t: LuGre bristle z, full-order observer's x̂1 (with x1), "
      "integral state q, actuator torque ua", files=("simulation",))
def plot_blocks(data: dict) -> Figure:
    """One panel per state of a block beyond the thesis's loop (refused for a run of the thesis's loop)."""
    from ..errors import UserError

    tr = _trajectory(data, "x")
    layout = results.layout_of(_group(data, "trajectory", ("x",)))
    names = [n for n in BLOCK_STATES if n in layout]
    if not names:
        raise UserError(f"{data.get('path', 'result')}: the run has the thesis's states "
                        f"[{', '.join(layout.names)}] only; the blocks figure shows z, xh1, q or ua")
    t = tr["t"]
    fig = _new_figure(8.5, 2.4 * len(names) + 1.2)
    axes = np.atleast_1d(fig.subplots(len(names), 1, sharex=True))
    for ax, name in zip(axes, names, strict=True):
        st = layout.state(name)
        if name == "xh1":
            ax.plot(t, _state(data, "x1"), color="C0", label="$x_1$")
        ax.plot(t, _state(data, name), color="C1" if name == "xh1" else "C0", ls="--" if name == "xh1" else "-",
                label=st.label)
        ax.set_ylabel(f"{st.label} [{st.unit}]")
        ax.legend(loc="upper right")
    axes[-1].set_xlabel(T)
    axes[0].set_title("states of the further blocks against time")
    _title(fig, data, "numerical solution")
    return fig
