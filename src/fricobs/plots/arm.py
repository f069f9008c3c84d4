"""Figures of an arm's simulation (result-file kind ``arm``): the states per joint, the phase portraits per
joint and, for a planar chain, the arm drawn in its plane at a few instants."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from .. import results
from ..errors import UserError
from ..model.layout import joints_of
from ._common import LOGE, T, _group, _new_figure, _title, config_of
from .registry import kind
from .simulation import _log10_abs_e


def _arm(data: dict, *names: str):
    """``(trajectory datasets, layout, joint names)`` of an arm's result."""
    g = _group(data, "trajectory", ("t", "x") + names)
    layout = results.layout_of(g)
    joints = joints_of(layout)
    if not joints:
        raise UserError(f"{data['path']}: the trajectory has no per-joint states (x1.<joint>, ...)")
    return g["data"], layout, joints


def _units(layout, joint: str) -> tuple[str, str]:
    s = layout.state(f"x1.{joint}")
    v = layout.state(f"x2.{joint}")
    return s.unit or "rad", v.unit or "rad/s"


def _q_ref(data: dict, joints) -> list[float]:
    """The set point per joint from the stored config (display only)."""
    ctl = config_of(data).get("controller") or {}
    q = ctl.get("q_ref", 0.0)
    q = list(q) if isinstance(q, list) else [q] * len(joints)
    per = ctl.get("joints") or {}
    return [float((per.get(j) or {}).get("q_ref", q[i])) for i, j in enumerate(joints)]


@kind("joints", "per joint: x1 with its set point, x2 and x̂2, log10|e|, the torque u, against t", files=("arm",))
def plot_joints(data: dict) -> Figure:
    """One column per joint: position and set point, velocity and estimate, log10|e| and the torque u."""
    tr, layout, joints = _arm(data, "e", "u")
    t = tr["t"]
    n = len(joints)
    q_ref = _q_ref(data, joints)
    w = _log10_abs_e(tr)
    fig = _new_figure(max(4.2 * n, 8.5), 9.5)
    axes = np.asarray(fig.subplots(4, n, sharex=True, squeeze=False))
    for i, j in enumerate(joints):
        pu, vu = _units(layout, j)
        ax = axes[:, i]
        ax[0].plot(t, layout.column(tr["x"], f"x1.{j}"), color="C0", label="$x_1$")
        ax[0].axhline(q_ref[i], color="0.4", ls=":", lw=1.0, label="set point")
        ax[0].set_ylabel(f"$x_1$ [{pu}]")
        ax[0].set_title(f"joint {j}")
        ax[0].legend(loc="upper right")
        ax[1].plot(t, layout.column(tr["x"], f"x2.{j}"), color="C0", label="$x_2$")
        ax[1].plot(t, layout.column(tr["x"], f"xh.{j}"), color="C1", ls="--", label=r"$\hat{x}_2$")
        ax[1].set_ylabel(rf"$x_2$, $\hat{{x}}_2$ [{vu}]")
        ax[1].legend(loc="upper right")
        wi = w[:, i]
        ax[2].plot(t, wi, color="C3")
        ax[2].set_ylabel(LOGE)
        if not np.isfinite(wi).any():
            ax[2].text(0.5, 0.5, "e = 0 exactly throughout", transform=ax[2].transAxes, ha="center")
        ax[3].plot(t, np.asarray(tr["u"])[:, i], color="C4")
        ax[3].set_ylabel("$u$ [N]" if pu == "m" else "$u$ [Nm]")
        ax[3].set_xlabel(T)
    _title(fig, data, "states per joint")
    return fig


@kind("joint-phase", "per joint: x̂2 against x1 - q_ref (the projection on x2 = 0 of figures 4.9, 5.7)",
      files=("arm",))
def plot_joint_phase(data: dict) -> Figure:
    """Per joint, the estimate against the position error: whole run, with its start and end."""
    tr, layout, joints = _arm(data)
    n = len(joints)
    q_ref = _q_ref(data, joints)
    fig = _new_figure(max(4.0 * n, 6.0), 4.6)
    axes = np.asarray(fig.subplots(1, n, squeeze=False))[0]
    for i, j in enumerate(joints):
        pu, vu = _units(layout, j)
        x1 = layout.column(tr["x"], f"x1.{j}") - q_ref[i]
        xh = layout.column(tr["x"], f"xh.{j}")
        ax = axes[i]
        ax.plot(x1, xh, color="C0", label="trajectory")
        ax.plot(x1[:1], xh[:1], "o", color="C2", label="start")
        ax.plot(x1[-1:], xh[-1:], "x", color="C3", ms=8, mew=2, label="end")
        ax.set_xlabel(f"$x_1 - q_{{ref}}$ [{pu}]")
        ax.set_ylabel(rf"$\hat{{x}}_2$ [{vu}]")
        ax.set_title(f"joint {j}")
        ax.ticklabel_format(axis="both", style="sci", scilimits=(-3, 4), useMathText=True)
        ax.legend(loc="best")
    _title(fig, data, "phase portraits per joint")
    return fig


def planar_points(links: list[dict], q: np.ndarray) -> np.ndarray:
    """Joint positions of a planar chain in its plane (``n + 1`` points, the base first) at the angles ``q``
    (display only: the angles add up along the chain, link i reaches ``l_i`` along its direction)."""
    angle = np.cumsum(q)
    steps = np.column_stack([[lk["l"] for lk in links] * np.cos(angle), [lk["l"] for lk in links] * np.sin(angle)])
    return np.vstack([[0.0, 0.0], np.cumsum(steps, axis=0)])


@kind("arm", "the planar chain drawn in its plane at eight instants of its motion (plant.kind: chain)",
      files=("arm",))
def plot_arm_plane(data: dict) -> Figure:
    """The chain's links at eight instants from the start (light) to the end (dark), spaced by the path travelled
    in joint space, with the set point."""
    tr, layout, joints = _arm(data)
    plant = config_of(data).get("plant") or {}
    if plant.get("kind") != "chain":
        raise UserError(f"{data['path']}: --kind arm draws a planar chain (plant.kind: chain); this arm is "
                        f"{plant.get('kind')!r}: use --kind joints or joint-phase")
    links = plant["links"]
    t = tr["t"]
    q = np.column_stack([layout.column(tr["x"], f"x1.{j}") for j in joints])
    fig = _new_figure(7.0, 6.5)
    ax = fig.subplots()
    # eight instants at equal steps of the path travelled in joint space (display only): the motion, not the rest
    travel = np.concatenate([[0.0], np.cumsum(np.sqrt(np.sum(np.diff(q, axis=0) ** 2, axis=1)))])
    marks = np.linspace(0.0, travel[-1], 8) if travel[-1] > 0 else np.zeros(1)
    instants = np.unique(np.concatenate([np.searchsorted(travel, marks).clip(0, len(t) - 1), [len(t) - 1]]))
    for k, row in enumerate(instants):
        pts = planar_points(links, q[row])
        shade = 0.8 - 0.7 * k / max(len(instants) - 1, 1)
        ax.plot(*pts.T, "-o", color=str(shade), ms=4, lw=2.0,
                label=f"t = {t[row]:.3g} s" if k in (0, len(instants) - 1) else None)
    ref = planar_points(links, np.array(_q_ref(data, joints)))
    ax.plot(*ref.T, "--", color="C3", lw=1.5, label="set point")
    reach = sum(lk["l"] for lk in links) * 1.1 or 1.0
    ax.set_xlim(-reach, reach)
    ax.set_ylim(-reach, reach)
    ax.set_aspect("equal")
    ax.set_xlabel("horizontal [m]")
    ax.set_ylabel("vertical [m]" if (plant.get("gravity") or 0) > 0 else "[m]")
    ax.legend(loc="upper right")
    _title(fig, data, "the arm in its plane")
    return fig
