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

Figures are built on :class:`matplotlib.figure.Figure` with the Agg canvas (no
pyplot, no display, no global backend switch) and saved byte-for-byte
reproducibly: fixed dpi, no date or software stamps, a fixed SVG hash salt.
"""

from __future__ import annotations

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

# kinds per result-file kind; the first one is the default
KINDS: dict[str, tuple[str, ...]] = {
    "simulation": ("states", "friction", "torque", "phase", "mode"),
    "gain_map": ("gain_map",),
    "lyapunov_regions": ("lyapunov",),
}
DESCRIPTIONS = {
    "states": "x1, x2 and x̂2, e, log10|e| against t (figures 3.3, 3.6, 4.7, 4.13)",
    "friction": "friction f(x2), compensation f(x̂2) and log10|e| against t (figures 3.4, 3.7)",
    "torque": "input torque u and ||x_b|| (log axis) against t (figure 4.14)",
    "phase": "projection on the plane x2 = 0: x̂2 against x1 (figures 4.9, 5.7, 6.1)",
    "mode": "stick/slip mode (stick, slip+, slip-) and x2 against t",
    "gain_map": "contour of max |x1*| over two config keys (figure 5.6)",
    "lyapunov": "regions where dV/dt > 0 for each L, and e = 0 (figures 3.2, 4.5)",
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
    t, x, e = tr["t"], tr["x"], tr["e"]
    fig = _new_figure(8.5, 9.5)
    axes = fig.subplots(4, 1, sharex=True)
    axes[0].plot(t, x[:, 0], color="C0", label="$x_1$")
    axes[0].set_ylabel(X1)
    axes[1].plot(t, x[:, 1], color="C0", label="$x_2$")
    axes[1].plot(t, x[:, 2], color="C1", ls="--", label=r"$\hat{x}_2$")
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
    tr = _trajectory(data, "x")
    t, x = tr["t"], tr["x"]
    fig = _new_figure(11.0, 5.5)
    left, right = fig.subplots(1, 2)
    tail = t >= t[0] + 0.75 * (t[-1] - t[0])
    for ax, sel, title in ((left, slice(None), "whole run"),
                           (right, tail, f"last quarter, t ≥ {t[tail][0]:.3g} s")):
        ax.plot(x[sel, 0], x[sel, 2], color="C0", label="trajectory")
        first = "start" if ax is left else "start of the last quarter"
        ax.plot(x[sel, 0][:1], x[sel, 2][:1], "o", color="C2", ms=6, label=first)
        ax.plot(x[-1:, 0], x[-1:, 2], "x", color="C3", ms=8, mew=2, label="end")
        ax.set_xlabel(X1)
        ax.set_ylabel(XH)
        ax.set_title(title)
        ax.ticklabel_format(axis="both", style="sci", scilimits=(-3, 4), useMathText=True)
        ax.legend(loc="best")
    _title(fig, data, "projection on the plane $x_2 = 0$")
    return fig


def plot_mode(data: dict) -> Figure:
    """Stick/slip mode (0 stick, 1 slip+, 2 slip-) along the time axis, under x2."""
    tr = _trajectory(data, "x", "mode")
    t, mode = tr["t"], np.asarray(tr["mode"], int)
    fig = _new_figure(8.5, 5.5)
    top, bottom = fig.subplots(2, 1, sharex=True, height_ratios=(3, 2))
    x2 = tr["x"][:, 1]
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


BUILDERS = {
    "states": plot_states,
    "friction": plot_friction,
    "torque": plot_torque,
    "phase": plot_phase,
    "mode": plot_mode,
    "gain_map": plot_gain_map,
    "lyapunov": plot_lyapunov,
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
