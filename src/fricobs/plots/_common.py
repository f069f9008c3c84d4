"""What every figure shares: style, thesis labels, figure creation, reproducible saving,
reading result files, and the config / title helpers.

Figures are built on :class:`matplotlib.figure.Figure` with the Agg canvas (no pyplot, no
display, no global backend switch) and saved byte-for-byte reproducibly: fixed dpi, no date
or software stamps, a fixed SVG hash salt.
"""

from __future__ import annotations

import io
import re
from pathlib import Path

import matplotlib as mpl
import numpy as np
import yaml
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from .. import results
from .._files import write_files
from ..errors import UserError

# result-file kinds (root attribute ``kind``) that have figures, in listing order
FILES = ("simulation", "arm", "gain_map", "rest_set", "lyapunov_regions", "sweep", "branch", "fold_curve",
         "identification", "design")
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


def _axis_label(key: str) -> str:
    """The thesis label of a dotted config key (the key itself when it has none)."""
    return KEY_LABELS.get(key, key)


def _log_spaced(values: np.ndarray) -> bool:
    """Whether positive ``values`` span more than three decades (drawn on a log axis)."""
    return bool(len(values) > 2 and np.all(values > 0) and values.max() / values.min() > 1e3)


# ------------------------------------------------------------------ reading


def load(path: str | Path) -> dict:
    """Read a result file (:func:`fricobs.results.read`), with user-facing errors.

    Parameters
    ----------
    path : str or Path
        An HDF5 result file written by fricobs.

    Returns
    -------
    dict
        What :func:`fricobs.results.read` gives, with ``path`` and ``kind`` (:func:`file_kind`) added.

    Raises
    ------
    UserError
        When the file is missing, unreadable, or of a kind without figures.
    """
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
    if kind not in FILES:
        where = data.get("path", "result file")
        known = ", ".join(FILES)
        raise UserError(f"{where}: no figures for a result of kind {kind!r} (figures exist for: {known})")
    return kind


def _group(data: dict, name: str, datasets: tuple[str, ...]) -> dict:
    """Group ``name`` of a result, refused when it or one of ``datasets`` is missing."""
    group = data["groups"].get(name)
    if group is None:
        raise UserError(f"{data['path']}: result file has no group '{name}'")
    missing = [d for d in datasets if d not in group["data"]]
    if missing:
        raise UserError(f"{data['path']}: group '{name}' lacks dataset(s) {', '.join(missing)} "
                        "(written by an older fricobs?)")
    return group


def _state(data: dict, name: str, group: str = "trajectory") -> np.ndarray:
    """State ``name`` (``x1``, ``x2``, ``xh``, ...) of a group's ``x``, by the file's ``states``."""
    g = _group(data, group, ("x",))
    return results.layout_of(g).column(g["data"]["x"], name)


# ------------------------------------------------------------ config, titles


def config_of(data: dict) -> dict:
    """The resolved config stored in the root attribute ``config_yaml`` (a plain dict)."""
    try:
        cfg = yaml.safe_load(data["attrs"].get("config_yaml") or "") or {}
    except yaml.YAMLError:
        cfg = {}
    return cfg if isinstance(cfg, dict) else {}


def config_name(data: dict) -> str:
    """The config's name for titles: its file's stem, or ``default`` for the packaged one."""
    source = str(data["attrs"].get("config_source", ""))
    if source.endswith("(packaged default)"):
        return "default"
    if source and source != "<config>":
        return Path(source).stem
    return Path(data.get("path", "config")).stem


def _num(x) -> str:
    """A number as ``%g`` (anything else as ``str``)."""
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
    elif model == "lugre":
        parts.append("LuGre friction")
        for name, key in ((r"$\sigma_0$", "sigma0"), (r"$\sigma_1$", "sigma1")):
            if f"friction.{key}" not in skip and key in fr:
                parts.append(f"{name} = {_num(fr[key])}")
        law = (cfg.get("compensation") or {}).get("law", "nonsmooth")
        parts.append(f"{law} compensation")
    if "positive" in fr:
        parts.append("asymmetric")
    ctl, obs = cfg.get("controller", {}) or {}, cfg.get("observer", {}) or {}
    values = [("$n_1$", "controller.n1", ctl.get("n1")),
              ("$n_2$", "controller.n2", ctl.get("n2")),
              ("$n_i$", "controller.ni", ctl.get("ni")),
              ("$L$", "observer.L", obs.get("L")),
              ("$l_1$", "observer.l1", obs.get("l1")),
              ("$l_2$", "observer.l2", obs.get("l2")),
              ("$r$", "compensation.r", cfg.get("compensation", {}).get("r"))]
    gains = [f"{name} = {_num(v)}" for name, key, v in values if v is not None and key not in skip]
    return "; ".join(p for p in (", ".join(parts), ", ".join(gains)) if p)


def _title(fig: Figure, data: dict, what: str, skip: tuple[str, ...] = (), extra: str = "") -> None:
    """Suptitle: config name and ``what``, then the parameters (less ``skip``), x_b(0) of a run, ``extra``."""
    cfg = config_of(data)
    line = f"{config_name(data)}: {what}"
    sub = parameter_text(cfg, skip)
    x0 = (cfg.get("simulation") or {}).get("x0")
    if data["kind"] in ("simulation", "arm") and x0 is not None:
        sub += "; $x_b(0)$ = [" + ", ".join(_num(v) for v in x0) + "]"
    if extra:
        sub += "; " + extra
    fig.suptitle(f"{line}\n{wrap_title(sub, fig.get_figwidth())}")


def _visible(text: str) -> int:
    """Characters a title line shows (mathtext markup such as ``$n_1$`` or ``\\varepsilon`` counted as drawn)."""
    return len(re.sub(r"\\[a-zA-Z]+", "x", text).replace("$", "").replace("_", "").replace("{", "").replace("}", ""))


def wrap_title(text: str, width_in: float) -> str:
    """Break a title's parameter line at ``; `` (within a part too long for a line, at ``, ``) so that no
    line runs past the figure's edges (about 11 characters an inch at the title's font size)."""
    limit = max(int(width_in * 11), 30)
    pieces = []
    for part in re.split(r"(?<=;) ", text):
        pieces += re.split(r"(?<=,) ", part) if _visible(part) > limit else [part]
    lines, line = [], ""
    for piece in pieces:
        if line and _visible(line + " " + piece) > limit:
            lines.append(line)
            line = piece
        else:
            line = f"{line} {piece}" if line else piece
    lines.append(line)
    return "\n".join(lines)


# ------------------------------------------------------------ figures, files


def _new_figure(width: float, height: float) -> Figure:
    """A constrained-layout figure of ``width`` x ``height`` inches on its own Agg canvas."""
    fig = Figure(figsize=(width, height), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def output_format(output: str | Path) -> str:
    """The format of an output file name by its suffix (png, pdf, svg), refused otherwise."""
    fmt = Path(output).suffix.lower().lstrip(".")
    if fmt not in FORMATS:
        raise UserError(f"-o {output}: expected a .png, .pdf or .svg file name")
    return fmt


def save(fig: Figure, output: str | Path) -> Path:
    """Write ``fig`` reproducibly (same figure, same bytes), via a temporary file and a rename."""
    output = Path(output)
    fmt = output_format(output)
    # drawn in memory first: the file's room is checked before any of it is written, and a failed write
    # (a full disk) names the figure file (a matplotlib write error names none)
    buf = io.BytesIO()
    with mpl.rc_context(STYLE):
        fig.savefig(buf, format=fmt, dpi=DPI, metadata=_METADATA[fmt])
    write_files({output: buf.getvalue()})
    return output
