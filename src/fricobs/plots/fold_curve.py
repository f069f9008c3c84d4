"""Figure of a two-parameter result (result-file kind ``fold_curve``): r_Fold and r_b against a gain."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from ._common import _axis_label, _group, _new_figure, _title
from .registry import kind


@kind("fold_curve", "fold of cycles r_Fold and Hopf value r_b against the second parameter: where the stable "
                    "cycles of section 5.1 exist (r_Fold < r), coexisting with the stable origin up to r_b",
      files=("fold_curve",))
def plot_fold_curve(data: dict) -> Figure:
    """r_Fold(p) and r_b(p) over one axis (the regions between them named), and the fold cycle's size."""
    fold = _group(data, "fold", ("second", "r", "x1_max", "period"))
    hopf = data["groups"].get("hopf", {"data": {}})["data"]
    key = str(fold["attrs"].get("second", "parameter"))
    d = fold["data"]
    p, r, a = (np.asarray(d[k], float) for k in ("second", "r", "x1_max"))
    hp = np.asarray(hopf.get("second", []), float)
    hr = np.asarray(hopf.get("r", []), float)
    # r - 1 on a log axis when every value exceeds 1: r_Fold - 1 (1e-4) and r_b - 1 (1e-2) side by side
    log = bool(np.all(r > 1.0) and np.all(hr > 1.0))
    shift = 1.0 if log else 0.0
    fig = _new_figure(11.0, 4.2)
    ax, ax2 = fig.subplots(1, 2)
    ax.plot(p, r - shift, "o-", color="C3", ms=3, lw=1.4, label=r"$r_{Fold}$: fold of cycles (below: no cycle)")
    if hr.size:
        ax.plot(hp, hr - shift, "s-", color="C0", ms=3, lw=1.4,
                label=r"$r_b$: Hopf point (5.6) (above: origin unstable)")
        ax.fill_between(hp, np.interp(hp, p, r) - shift, hr - shift, color="C1", alpha=0.15,
                        label="stable cycle beside the stable origin")
    if log:
        ax.set_yscale("log")
    else:
        ax.axhline(1.0, color="k", lw=0.8, ls=":")
    start = fold["attrs"].get("start")
    if start is not None:
        ax.axvline(float(start), color="0.5", lw=0.8, ls="--", label="the config's value")
    ax.set_xlabel(_axis_label(key))
    ax.set_ylabel(r"$r - 1$ (log)" if log else r"compensation $r$")
    ax.set_title("tolerated over-compensation")
    ax.legend(fontsize=7, loc="best")
    ax2.plot(p, a, "o-", color="C3", ms=3, lw=1.4)
    ax2.set_xlabel(_axis_label(key))
    ax2.set_ylabel(r"$\max(x_1)$ at the fold [rad]")
    ax2.set_title("the cycle at the fold")
    _title(fig, data, f"fold curve in {key}", skip=(key, "compensation.r"))
    return fig
