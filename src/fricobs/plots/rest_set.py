"""Figure of an arm's rest set (result-file kind ``rest_set``, ``fricobs equilibrium-set ARM -o OUT.h5``).

For two joints the set's map in the plane of the position errors (group ``map``: the grid positions at rest
filled, the set point and the rest points marked, each joint's extremes as lines through the rest states where
they are reached); for any number of joints the interval of each joint's position error at rest
(``error_min`` .. ``error_max`` of group ``extremes``), with the set point (error 0) and the rest points. Every
number drawn is read from the file (:func:`rest_set_intervals`); nothing is recomputed.
"""

from __future__ import annotations

import numpy as np
from matplotlib.colors import ListedColormap
from matplotlib.figure import Figure
from matplotlib.patches import Patch

from ..errors import UserError
from ._common import _group, _new_figure, _num, _title, config_of
from .registry import kind

EXTREMES = ("joint", "q_ref", "error_min", "error_max", "x1_at_min", "x1_at_max")
# per-joint config values shown in the title when a joint has its own (``<section>.joints.<joint>.<key>``)
JOINT_KEYS = (("compensation", "r", "$r$"), ("observer", "L", "$L$"), ("controller", "n1", "$n_1$"),
              ("controller", "n2", "$n_2$"))
SET_COLOUR = "#9ecae1"


def _text(values) -> list[str]:
    return [v.decode() if isinstance(v, bytes) else str(v) for v in values]


def rest_set_intervals(data: dict) -> dict:
    """What the figure draws, from the file's datasets (display-only arithmetic: errors ``x1 - q_ref``).

    Returns
    -------
    dict
        ``joints`` (names), ``error_min``, ``error_max`` (per joint: the interval drawn), ``q_ref``,
        ``rest_errors`` (rest points x joints: the rest points' position errors), ``at_min``, ``at_max``
        (joints x joints: row i the position errors of the rest state at joint i's extreme), ``attrs`` (the
        group ``extremes``'s attributes).
    """
    ext = _group(data, "extremes", EXTREMES)
    d = ext["data"]
    joints = _text(d["joint"])
    q_ref = np.asarray(d["q_ref"], float)
    rest = data["groups"].get("rest_points", {"data": {}})["data"].get("x1")
    rest = np.empty((0, len(joints))) if rest is None else np.asarray(rest, float).reshape(-1, len(joints))
    return {"joints": joints, "q_ref": q_ref,
            "error_min": np.asarray(d["error_min"], float), "error_max": np.asarray(d["error_max"], float),
            "rest_errors": rest - q_ref,
            "at_min": np.asarray(d["x1_at_min"], float) - q_ref, "at_max": np.asarray(d["x1_at_max"], float) - q_ref,
            "attrs": ext["attrs"]}


def _unit(data: dict) -> str:
    """The position errors' unit: a chain's joints are revolute; a URDF's may be prismatic (m)."""
    plant = config_of(data).get("plant") or {}
    return "rad" if plant.get("kind") == "chain" else "rad or m"


def _joint_values(data: dict, joints: list[str]) -> tuple[tuple[str, ...], str]:
    """``(skip, extra)``: the config keys some joint sets for itself, and their values per joint as title text."""
    cfg = config_of(data)
    skip, parts = [], []
    for section, key, label in JOINT_KEYS:
        sec = cfg.get(section) or {}
        per = sec.get("joints") or {}
        if not any(key in (per.get(j) or {}) for j in joints):
            continue
        values = [(per.get(j) or {}).get(key, sec.get(key)) for j in joints]
        skip.append(f"{section}.{key}")
        parts.append(f"{label} = " + " / ".join(_num(v) for v in values))
    if parts:
        parts[-1] += " (" + " / ".join(joints) + ")"
    return tuple(skip), ", ".join(parts)


def _draw_map(ax, data: dict, iv: dict, unit: str) -> None:
    """The two-joint map: grid positions at rest filled, set point and rest points marked, extremes as lines."""
    g = _group(data, "map", ("error0", "error1", "inside"))
    e0, e1 = np.asarray(g["data"]["error0"], float), np.asarray(g["data"]["error1"], float)
    inside = np.asarray(g["data"]["inside"], bool)  # [i, j] at error0[i], error1[j]
    joints = iv["joints"]
    ax.pcolormesh(e0, e1, np.ma.masked_where(~inside.T, np.ones(inside.T.shape)), shading="nearest",
                  cmap=ListedColormap([SET_COLOUR]))
    for k, line in enumerate((ax.axvline, ax.axhline)):
        for side, values in (("min", iv["error_min"]), ("max", iv["error_max"])):
            line(values[k], color="C3", ls="--", lw=1.0, gid=f"extreme-{joints[k]}-{side}",
                 label="each joint's extremes" if (k, side) == (0, "min") else None)
    at = np.vstack([iv["at_min"], iv["at_max"]])
    ax.plot(*at.T, "o", color="C3", ms=4, label="rest states at the extremes")
    rest = iv["rest_errors"]
    if len(rest) and np.any(rest != 0.0):
        ax.plot(*rest.T, "D", color="k", mfc="none", ms=7, label=r"rest point(s) ($\hat{x}_2 = 0$)")
    at_rest = bool(iv["attrs"].get("contains_set_point", True))
    ax.plot([0.0], [0.0], "+", color="k", ms=12, mew=2.0, label="set point" + ("" if at_rest else " (not at rest)"))
    handles, _ = ax.get_legend_handles_labels()
    fill = Patch(color=SET_COLOUR, label=f"at rest ({len(e0)} x {len(e1)} positions tested)")
    ax.legend(handles=[fill, *handles], loc="best", fontsize=8)
    ax.set_xlim(e0[0], e0[-1])
    ax.set_ylim(e1[0], e1[-1])
    ax.set_xlabel(f"$x_1 - q_{{ref}}$, {joints[0]} [{unit}]")
    ax.set_ylabel(f"$x_1 - q_{{ref}}$, {joints[1]} [{unit}]")
    ax.ticklabel_format(axis="both", style="sci", scilimits=(-3, 4), useMathText=True)
    ax.grid(False)
    ax.set_title("the rest set in the plane of the position errors")


def _draw_intervals(ax, iv: dict, unit: str) -> None:
    """Per joint the interval of its position error at rest, the set point and the rest points."""
    joints, lo, hi = iv["joints"], iv["error_min"], iv["error_max"]
    y = np.arange(len(joints))
    ax.barh(y, hi - lo, left=lo, height=0.5, color="C0", alpha=0.45, edgecolor="C0", gid="intervals",
            label="error at rest: min .. max")
    ax.plot(lo, y, "|", color="C0", ms=14, mew=2.0)
    ax.plot(hi, y, "|", color="C0", ms=14, mew=2.0)
    at_rest = bool(iv["attrs"].get("contains_set_point", True))
    ax.axvline(0.0, color="k", lw=1.0, ls=":", label="set point" + ("" if at_rest else " (not at rest)"))
    rest = iv["rest_errors"]
    if len(rest) and np.any(rest != 0.0):
        for p, row in enumerate(rest):
            ax.plot(row, y, "D", color="k", mfc="none", ms=6, label="rest point(s)" if p == 0 else None)
    for yi, a, b in zip(y, lo, hi, strict=True):
        ax.annotate(f"{a:.4g}", (a, yi), xytext=(-4, 9), textcoords="offset points", ha="right", fontsize=8)
        ax.annotate(f"{b:.4g}", (b, yi), xytext=(4, 9), textcoords="offset points", ha="left", fontsize=8)
    left, right = min(float(np.min(lo)), 0.0), max(float(np.max(hi)), 0.0)
    pad = 0.12 * (right - left) if right > left else 1e-3  # room for the numbers at the ends
    ax.set_xlim(left - pad, right + pad)
    ax.ticklabel_format(axis="x", style="sci", scilimits=(-3, 4), useMathText=True)
    ax.set_yticks(y, joints)
    ax.set_ylim(len(joints) - 0.4, -0.6)  # the first joint on top
    ax.set_xlabel(f"position error $x_1 - q_{{ref}}$ [{unit}]")
    ax.legend(loc="best", fontsize=8)
    ax.grid(True, axis="x")
    ax.grid(False, axis="y")
    ax.set_title("each joint's position error at rest")


@kind("rest_set", "an arm's rest set: per joint the interval of its position error at rest, and for two joints "
                  "its map in the plane of the position errors", files=("rest_set",))
def plot_rest_set(data: dict) -> Figure:
    """The rest set of an arm: its map for two joints (the ``map`` group) and every joint's extremes."""
    iv = rest_set_intervals(data)
    n = len(iv["joints"])
    if n == 0:
        raise UserError(f"{data['path']}: group 'extremes' has no joints")
    unit = _unit(data)
    has_map = n == 2 and "map" in data["groups"]
    if has_map:
        fig = _new_figure(12.5, 5.6)
        ax_map, ax = fig.subplots(1, 2, width_ratios=(1.1, 1.0))
        _draw_map(ax_map, data, iv, unit)
    else:
        fig = _new_figure(8.0, max(3.6, 1.5 + 0.75 * n))
        ax = fig.subplots()
    _draw_intervals(ax, iv, unit)
    skip, extra = _joint_values(data, iv["joints"])
    attrs = iv["attrs"]
    notes = [extra] if extra else []
    if attrs.get("gravity") not in (None, "", "none"):
        notes.append(f"gravity {attrs['gravity']}")
    if attrs.get("note"):
        notes.append(str(attrs["note"]))
    _title(fig, data, "rest set of the arm", skip=skip, extra="; ".join(notes))
    return fig
