"""The figure of a drifting friction and an adaptive compensation (result-file kind ``simulation``): the
compensation's estimated levels against the plant's true levels over time, beside the position and the
adaptation's filtered observer error."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from ..errors import UserError
from ._common import X1, T, _new_figure, _title, config_of
from .registry import kind
from .simulation import _state, _trajectory


def _nominal(cfg: dict) -> tuple[float, float]:
    """The compensation's configured ``(Fs, Fc)`` (its own model, else the plant's; the positive set of an
    asymmetric one), Nm (display only)."""
    for section in ((cfg.get("compensation") or {}).get("model"), cfg.get("friction")):
        if section:
            side = section.get("positive") or section
            if "Fs" in side:
                return float(side["Fs"]), float(side["Fc"])
    raise UserError("the stored config has no friction levels")


@kind("adaptation", "estimated compensation levels against the true (drifting) friction levels, x1 and the "
      "filtered observer error against t", files=("simulation",))
def plot_adaptation(data: dict) -> Figure:
    """Top: x1. Middle: the compensation's levels ``theta Fs``, ``theta Fc`` (estimated, or fixed) and the
    plant's ``Fs(t)``, ``Fc(t)`` (its ``friction_levels``, or the configured constants). Bottom: ``eh``."""
    tr = _trajectory(data, "x")
    t = tr["t"]
    cfg = config_of(data)
    fs0, fc0 = _nominal(cfg)
    layout = data["groups"]["trajectory"]["layout"]
    adaptive = "theta.Fs" in layout
    if not adaptive and "friction_levels" not in data["groups"]:
        raise UserError(f"{data['path']}: neither an adaptive compensation (theta.* states) nor a drifting "
                        "friction (friction_levels) in this file")
    fig = _new_figure(8.5, 8.0)
    axes = fig.subplots(3 if adaptive else 2, 1, sharex=True, height_ratios=(2, 3, 2) if adaptive else (2, 3))
    axes[0].plot(t, _state(data, "x1"), color="C0")
    axes[0].set_ylabel(X1)
    ax = axes[1]
    levels = (data["groups"].get("friction_levels") or {}).get("data")
    true = (levels["Fs+"], levels["Fc+"]) if levels else (np.full_like(t, np.nan), np.full_like(t, np.nan))
    for k, (name, nominal) in enumerate((("Fs", fs0), ("Fc", fc0))):
        if levels:
            ax.plot(t, true[k], color=f"C{k}", lw=1.6, label=f"plant's ${name[0]}_{name[1]}$")
        else:
            ax.axhline(nominal, color=f"C{k}", lw=1.6, label=f"plant's ${name[0]}_{name[1]}$ (no drift)")
        est = _state(data, f"theta.{name}") * nominal if adaptive else np.full_like(t, nominal)
        ax.plot(t, est, color=f"C{k}", ls="--", label=f"compensation's ${name[0]}_{name[1]}$"
                + (" (estimated)" if adaptive else " (fixed)"))
    ax.set_ylabel("friction level [Nm]")
    ax.legend(loc="upper right", fontsize="small")
    axes[0].set_title("adaptive compensation" if adaptive else "drifting friction, fixed compensation")
    if adaptive:
        axes[2].plot(t, _state(data, "eh"), color="C3")
        axes[2].set_ylabel(r"$\hat{e}$ [rad/s]")
    axes[-1].set_xlabel(T)
    _title(fig, data, "friction levels over time")
    return fig
