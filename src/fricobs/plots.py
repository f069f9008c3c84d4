"""Figures from result files (DESIGN.md section 3: results -> tables/plots).

Every figure is drawn from the datasets of one HDF5 result file, read through
:func:`fricobs.results.read`; nothing is recomputed here (display-only array
operations such as a norm or masking non-finite values are the exception).

Kinds, by the result file's root attribute ``kind``:

* ``simulation``: ``states`` (x1, x2 / x̂2, e, log10|e| against t; figures 3.3,
  3.6, 4.7, 4.13), ``friction`` (f(x2), f(x̂2) and log10|e|; figures 3.4, 3.7),
  ``torque`` (u and ||x_b|| on a log axis; figure 4.14), ``phase`` (projection on
  the plane x2 = 0; figures 4.9, 5.7, 6.1), ``mode`` (stick / slip+ / slip-).
* ``gain_map``: contour of max |x1*| over two config keys (figure 5.6).
* ``lyapunov_regions``: ``lyapunov``, the regions where dV/dt > 0 per L (figures 3.2, 4.5).
* ``sweep``: ``bifurcation`` (steady-state x1 against the swept parameter; figures 5.9, 5.10,
  6.8) and ``coexistence`` (attractors per parameter value, grouped by
  :mod:`fricobs.sweep.attractors`, and the initial states reaching each; figures 4.7, 6.1).

Figures are built on :class:`matplotlib.figure.Figure` with the Agg canvas (no
pyplot, no display, no global backend switch) and saved byte-for-byte
reproducibly: fixed dpi, no date or software stamps, a fixed SVG hash salt.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import matplotlib as mpl
import numpy as np
import yaml
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from . import results
from ._files import atomic_path
from .errors import UserError
from .sweep import attractors

# kinds per result-file kind; the first one is the default
KINDS: dict[str, tuple[str, ...]] = {
    "simulation": ("states", "friction", "torque", "phase", "mode", "projection"),
    "gain_map": ("gain_map",),
    "lyapunov_regions": ("lyapunov",),
    "sweep": ("bifurcation", "coexistence"),
    "branch": ("branch",),
}
DESCRIPTIONS = {
    "states": "x1, x2 and x̂2, e, log10|e| against t (figures 3.3, 3.6, 4.7, 4.13)",
    "friction": "friction f(x2), compensation f(x̂2) and log10|e| against t (figures 3.4, 3.7)",
    "torque": "input torque u and ||x_b|| (log axis) against t (figure 4.14)",
    "phase": "projection on the plane x2 = 0: x̂2 against x1 (figures 4.9, 5.7, 6.1)",
    "mode": "stick/slip mode (stick, slip+, slip-) and x2 against t",
    "projection": "the measurable projection: x̂2 against x1 (sampled runs: y_k) of one or several runs over each "
                  "other (figures 6.3-6.5); give several result files",
    "gain_map": "contour of max |x1*| over two config keys (figure 5.6)",
    "lyapunov": "regions where dV/dt > 0 for each L, and e = 0 (figures 3.2, 4.5)",
    "bifurcation": "brute-force bifurcation diagram: steady-state x1 against the swept parameter (5.9, 5.10, 6.8)",
    "coexistence": "distinct attractors per parameter value and the initial states reaching each (4.7, 6.1)",
    "branch": "branch of limit cycles: max x1 and period against the parameter, stable solid, unstable dashed, "
              "with the equilibrium and the special points (figures 5.2, 5.3)",
}
ALL_KINDS = tuple(k for kinds in KINDS.values() for k in kinds)
FORMATS = ("png", "pdf", "svg")
DPI = 150

# file-format metadata that would otherwise stamp dates or versions into the bytes
_METADATA = {
    "png": {"Software": None},
    "pdf": {"Creator": None, "Producer": None, "CreationDate": None},
    "svg": {"Creator": None, "Date": None},
}
STYLE = {
    "font.size": 10.5,
    "axes.titlesize": 11,
    "axes.labelsize": 11,
    "legend.fontsize": 9.5,
    "figure.titlesize": 12,
    "axes.grid": True,
    "grid.alpha": 0.35,
    "grid.linewidth": 0.6,
    "lines.linewidth": 1.3,
    "legend.framealpha": 0.85,
    "svg.hashsalt": "fricobs",
    "path.simplify": True,
}

# thesis notation for axis labels
T = "$t$ [s]"
X1 = "$x_1$ [rad]"
X2 = "$x_2$ [rad/s]"
XH = r"$\hat{x}_2$ [rad/s]"
E = "$e$ [rad/s]"
LOGE = r"$\log_{10}|e|$"
U = "$u$ [Nm]"
KEY_LABELS = {
    "observer.L": "$L$ [1/s]",
    "observer.b": "observer $b$ [Nms/rad]",
    "controller.n1": "$n_1$ [Nm/rad]",
    "controller.n2": "$n_2$ [Nms/rad]",
    "compensation.r": "$r$ [-]",
    "friction.eps": r"$\varepsilon$ [s/rad]",
    "friction.eta": r"$\eta$ [rad/s]",
    "plant.J": "$J$ [kg m$^2$/rad]",
    "friction.Fs": "$F_s$ [Nm]",
    "friction.Fc": "$F_c$ [Nm]",
    "friction.vs": "$v_s$ [rad/s]",
    "friction.b": "$b$ [Nms/rad]",
    "friction.beta": r"$\beta$ [-]",
}


@dataclass
class Plot:
    """One rendered figure: the matplotlib figure, its kind and where it was written."""

    figure: Figure
    kind: str
    output: Path | None = None


# ------------------------------------------------------------------ reading


def load(path: str | Path) -> dict:
    """Read a result file (:func:`fricobs.results.read`), with user-facing errors."""
    path = Path(path)
    if not path.exists():
        raise UserError(f"{path}: no such result file")
    if path.is_dir():
        raise UserError(f"{path}: is a directory, expected an HDF5 result file")
    try:
        data = results.read(path)
    except OSError as exc:
        raise UserError(f"{path}: cannot read as an HDF5 result file ({exc})") from None
    data["path"] = path
    data["kind"] = file_kind(data)
    return data


def file_kind(data: dict) -> str:
    """The result file's kind (root attribute ``kind``), checked against the known ones."""
    kind = data["attrs"].get("kind")
    if not kind:  # files written before the attribute existed
        groups = data["groups"]
        kind = next((k for k, g in (("simulation", "trajectory"), ("gain_map", "map"),
                                    ("lyapunov_regions", "regions")) if g in groups), None)
    if kind not in KINDS:
        where = data.get("path", "result file")
        known = ", ".join(KINDS)
        raise UserError(f"{where}: no figures for a result of kind {kind!r} (figures exist for: {known})")
    return kind


def kinds_for(path: str | Path | None = None) -> list[str]:
    """Figure kinds valid for the result file ``path`` (default first), or all kinds."""
    if path is None:
        return list(ALL_KINDS)
    return list(KINDS[load(path)["kind"]])


def default_kind(data: dict) -> str:
    return KINDS[data["kind"]][0]


def _group(data: dict, name: str, datasets: tuple[str, ...]) -> dict:
    group = data["groups"].get(name)
    if group is None:
        raise UserError(f"{data['path']}: result file has no group '{name}'")
    missing = [d for d in datasets if d not in group["data"]]
    if missing:
        raise UserError(f"{data['path']}: group '{name}' lacks dataset(s) {', '.join(missing)} "
                        "(written by an older fricobs?)")
    return group


def config_of(data: dict) -> dict:
    """The resolved config stored in the root attribute ``config_yaml`` (a plain dict)."""
    try:
        cfg = yaml.safe_load(data["attrs"].get("config_yaml") or "") or {}
    except yaml.YAMLError:
        cfg = {}
    return cfg if isinstance(cfg, dict) else {}


def config_name(data: dict) -> str:
    source = str(data["attrs"].get("config_source", ""))
    if source.endswith("(packaged default)"):
        return "default"
    if source and source != "<config>":
        return Path(source).stem
    return Path(data.get("path", "config")).stem


def _num(x) -> str:
    return f"{x:g}" if isinstance(x, (int, float)) else str(x)


def parameter_text(cfg: dict, skip: tuple[str, ...] = ()) -> str:
    """Key parameters in thesis notation: friction model, eps or eta, n1, n2, L, r."""
    fr = cfg.get("friction", {}) or {}
    parts = []
    model = fr.get("model")
    if model == "smooth":
        parts.append("smooth friction")
        if "friction.eps" not in skip and "eps" in fr:
            parts.append(rf"$\varepsilon$ = {_num(fr['eps'])}")
    elif model == "nonsmooth":
        parts.append(f"non-smooth friction ({fr.get('treatment', '?')})")
        if fr.get("treatment") == "switch" and "friction.eta" not in skip and "eta" in fr:
            parts.append(rf"$\eta$ = {_num(fr['eta'])}")
    if "positive" in fr:
        parts.append("asymmetric")
    values = [("$n_1$", "controller.n1", cfg.get("controller", {}).get("n1")),
              ("$n_2$", "controller.n2", cfg.get("controller", {}).get("n2")),
              ("$L$", "observer.L", cfg.get("observer", {}).get("L")),
              ("$r$", "compensation.r", cfg.get("compensation", {}).get("r"))]
    gains = [f"{name} = {_num(v)}" for name, key, v in values if v is not None and key not in skip]
    return ", ".join(parts) + ("; " + ", ".join(gains) if gains else "")


def _title(fig: Figure, data: dict, what: str, skip: tuple[str, ...] = (), extra: str = "") -> None:
    cfg = config_of(data)
    line = f"{config_name(data)}: {what}"
    sub = parameter_text(cfg, skip)
    x0 = (cfg.get("simulation") or {}).get("x0")
    if data["kind"] == "simulation" and x0 is not None:
        sub += "; $x_b(0)$ = [" + ", ".join(_num(v) for v in x0) + "]"
    if extra:
        sub += "; " + extra
    fig.suptitle(f"{line}\n{sub}")


def _new_figure(width: float, height: float) -> Figure:
    fig = Figure(figsize=(width, height), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


# ------------------------------------------------------------ simulation


def _trajectory(data: dict, *names: str) -> dict:
    return _group(data, "trajectory", ("t",) + names)["data"]


def _state(data: dict, name: str, group: str = "trajectory") -> np.ndarray:
    """State ``name`` (``x1``, ``x2``, ``xh``, ...) of a group's ``x``, by the file's ``states``."""
    g = _group(data, group, ("x",))
    return results.layout_of(g).column(g["data"]["x"], name)


def _log10_abs_e(tr: dict) -> np.ndarray:
    """The stored log10|e| (finite below the float range), non-finite values masked."""
    if "log10_abs_e" in tr:
        w = np.asarray(tr["log10_abs_e"], float)
    else:  # older files: display-only fallback
        with np.errstate(divide="ignore"):
            w = np.log10(np.abs(np.asarray(tr["e"], float)))
    return np.where(np.isfinite(w), w, np.nan)


def _log_error_axis(ax, t, w) -> None:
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


def _measured(data: dict) -> tuple[np.ndarray, np.ndarray, str]:
    """``(position, estimate, label)``: the samples ``y_k, xh_k`` of a sampled run, else ``x1, xh``."""
    from .analysis.measured import measured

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


def plot_many(paths: list[str | Path], kind: str = "projection", output: str | Path | None = None) -> Plot:
    """Render a figure of several simulation results over each other (kind ``projection``)."""
    if kind != "projection":
        raise UserError(f"--kind {kind}: several result files are drawn together only by --kind projection")
    if output is not None:
        output_format(output)
    datas = [load(p) for p in paths]
    for data in datas:
        check_kind(data, kind)
    with mpl.rc_context(STYLE):
        fig = plot_projection(datas)
    first = Path(paths[0])
    out = output or first.with_name(first.stem + "-projection.png")
    return Plot(fig, kind, save(fig, out))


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


# ---------------------------------------------------------------- analysis


def _axis_label(key: str) -> str:
    return KEY_LABELS.get(key, key)


def _log_spaced(values: np.ndarray) -> bool:
    return bool(len(values) > 2 and np.all(values > 0) and values.max() / values.min() > 1e3)


def plot_gain_map(data: dict) -> Figure:
    """Contour of the maximum steady-state position error max |x1*| over two keys (figure 5.6)."""
    g = _group(data, "map", ("x1_max", "axis0", "axis1"))
    z = np.asarray(g["data"]["x1_max"], float)
    a0, a1 = np.asarray(g["data"]["axis0"], float), np.asarray(g["data"]["axis1"], float)
    k0, k1 = data["axis_keys"]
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



# ---------------------------------------------------------------- sweeps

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
        raise UserError(f"{data_name(rest)}: {len(combos)} combinations of the other swept keys; a bifurcation "
                        "figure draws at most 6 (one panel each): sweep fewer values")
    return [(", ".join(f"{a} = {_num(v)}" for a, v in zip(rest, c, strict=True)), c) for c in combos], rest


def data_name(keys: list[str]) -> str:
    return ", ".join(keys) or "sweep"


def _x_scale(ax, values: np.ndarray) -> None:
    if _log_spaced(np.unique(values.astype(float))):
        ax.set_xscale("log")


def plot_bifurcation(data: dict) -> Figure:
    """Steady-state x1 against the swept parameter: rest states at x1_final, cycles at +-max|x1| (5.9, 5.10, 6.8)."""
    table, axes = _sweep_table(data)
    key = _swept_parameter(data, table, axes)
    panels, rest = _others(table, axes, key)
    fig = _new_figure(8.5, 2.0 + 3.2 * len(panels))
    subplots = np.atleast_1d(fig.subplots(len(panels), 1, sharex=True, squeeze=False).ravel())
    x = table[key].astype(float)
    kinds = table["classification"]
    for ax, (label, combo) in zip(subplots, panels, strict=True):
        sel = np.ones(len(x), bool)
        for a, v in zip(rest, combo, strict=True):
            sel &= table[a] == v
        for kind, (colour, marker, text) in CLASS_STYLE.items():
            m = sel & (kinds == kind)
            if not m.any():
                continue
            if kind in ("rest_origin", "rest_set"):
                ax.plot(x[m], table["x1_final"][m], marker, color=colour, ms=3.5, ls="none", label=text)
            elif kind == "failed":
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


def stability_runs(x: np.ndarray, y: np.ndarray, stable: np.ndarray):
    """Pieces of a branch of one stability each, joined at the change points."""
    start = 0
    for i in range(1, len(x) + 1):
        if i == len(x) or stable[i] != stable[start]:
            stop = min(i + 1, len(x))
            yield x[start:stop], y[start:stop], bool(stable[start])
            start = i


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
    from matplotlib.lines import Line2D

    handles = [Line2D([], [], color="C0", ls="-", label="stable cycles"),
               Line2D([], [], color="C0", ls="--", label="unstable cycles"),
               Line2D([], [], color="k", ls="-", label="equilibrium (stable / unstable dashed)"),
               Line2D([], [], color="C3", marker="o", ls="none", label="fold (LPC)"),
               Line2D([], [], color="C3", marker="s", ls="none", label="Hopf")]
    axes[0].legend(handles=handles, fontsize=7, loc="upper right")
    _title(fig, data, "branch of limit cycles", skip=(par,))
    return fig


BUILDERS = {
    "states": plot_states,
    "friction": plot_friction,
    "torque": plot_torque,
    "phase": plot_phase,
    "mode": plot_mode,
    "projection": lambda data: plot_projection([data]),
    "gain_map": plot_gain_map,
    "lyapunov": plot_lyapunov,
    "bifurcation": plot_bifurcation,
    "coexistence": plot_coexistence,
    "branch": plot_branch,
}


# ----------------------------------------------------------------- public


def check_kind(data: dict, kind: str | None) -> str:
    """``kind`` (or the file's default), refused with the valid list when it does not fit."""
    valid = KINDS[data["kind"]]
    if kind is None:
        return valid[0]
    if kind not in ALL_KINDS:
        raise UserError(f"--kind {kind}: unknown figure kind; expected one of {', '.join(ALL_KINDS)}")
    if kind not in valid:
        raise UserError(f"{data['path']}: --kind {kind} does not apply to a {data['kind']} result; "
                        f"valid kinds for this file: {', '.join(valid)}")
    return kind


def figure(source: str | Path | dict, kind: str | None = None) -> Plot:
    """Build (not save) the figure ``kind`` of a result file (or of data from :func:`load`)."""
    data = source if isinstance(source, dict) else load(source)
    kind = check_kind(data, kind)
    if kind == "gain_map":
        data = {**data, "axis_keys": _gain_map_keys(data["path"])}
    with mpl.rc_context(STYLE):
        fig = BUILDERS[kind](data)
    return Plot(fig, kind)


def _gain_map_keys(path: Path) -> tuple[str, str]:
    """Dotted config keys of the map's axes (attribute ``key`` of ``axis0``, ``axis1``)."""
    attrs = results.read_dataset_attrs(path, "map")
    return tuple(str(attrs.get(f"axis{i}", {}).get("key", f"axis{i}")) for i in range(2))


def default_output(path: str | Path, kind: str, default: str) -> Path:
    """Beside the input with the same stem: ``X.png`` for the default kind, ``X-<kind>.png`` else."""
    path = Path(path)
    return path.with_name(path.stem + ("" if kind == default else f"-{kind}") + ".png")


def output_format(output: str | Path) -> str:
    fmt = Path(output).suffix.lower().lstrip(".")
    if fmt not in FORMATS:
        raise UserError(f"-o {output}: expected a .png, .pdf or .svg file name")
    return fmt


def save(fig: Figure, output: str | Path) -> Path:
    """Write ``fig`` reproducibly (same figure, same bytes), via a temporary file and a rename."""
    output = Path(output)
    fmt = output_format(output)
    with atomic_path(output) as tmp, mpl.rc_context(STYLE):
        fig.savefig(tmp, format=fmt, dpi=DPI, metadata=_METADATA[fmt])
    return output


def plot(path: str | Path, kind: str | None = None, output: str | Path | None = None) -> Plot:
    """Render figure ``kind`` (default: the file's default) of result ``path`` to ``output``.

    ``output`` defaults to :func:`default_output`; its suffix picks the format (png, pdf, svg).
    """
    if output is not None:
        output_format(output)  # refuse a bad name before any work
    data = load(path)
    kind = check_kind(data, kind)
    result = figure(data, kind)
    result.output = save(result.figure, output or default_output(path, kind, default_kind(data)))
    return result


def describe(kinds: list[str]) -> list[tuple[str, str]]:
    return [(k, DESCRIPTIONS[k]) for k in kinds]


__all__ = ["KINDS", "ALL_KINDS", "DESCRIPTIONS", "Plot", "load", "kinds_for", "figure", "plot", "save",
           "default_output", "describe"]
