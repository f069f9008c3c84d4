"""Tight references: fricobs at the tightest tolerance that runs, cross-checked by an independent scipy run."""

from __future__ import annotations

import numpy as np
from cases import Case
from fricobs_side import fricobs_cfg
from records import WITH_JAC, Reference
from scipy_side import scipy_once

from fricobs import engine


def reference(case: Case, t: float, cross_check: bool, budget: float) -> Reference:
    """Tight reference at ``t``: fricobs (error coordinates) at the tightest tolerance that runs,
    cross-checked by scipy (Radau + jac for the smooth model, DOP853 for the switch model)."""
    if case.model == "smooth":
        f_tols = [(1e-14, 1e-14), (1e-13, 1e-13)]
        s_method, s_tols = "Radau", [(1e-14, 1e-14), (1e-13, 1e-13)]
    else:
        f_tols = [(1e-13, 1e-15), (1e-12, 1e-14), (1e-12, 1e-13), (1e-11, 1e-13)]
        s_method, s_tols = "DOP853", [(1e-13, 1e-15), (1e-12, 1e-14), (1e-11, 1e-13), (1e-10, 1e-12)]
    ref = None
    for rtol, atol in f_tols:
        try:
            tr = engine.simulate(fricobs_cfg(case, "error", rtol=rtol, atol=atol, t_end=t))
        except Exception:
            continue
        internal = tr.extra.get("internal_coordinates", "error")
        ref = Reference(t, tr.x[-1].copy(), f"fricobs {tr.method} ({internal} coords) rtol={rtol:g}, atol={atol:g}")
        break
    if ref is None:
        raise SystemExit(f"{case.key}: no fricobs reference run succeeded at t = {t:g}")
    if cross_check:
        for rtol, atol in s_tols:
            _, sol = scipy_once(case, s_method, t, rtol, atol, budget)
            if sol is not None and sol.status == 0:
                jac = " + jac" if s_method in WITH_JAC else ""
                eff = max(rtol, 100 * np.finfo(float).eps)
                ref.check_label = f"scipy {s_method}{jac} rtol={eff:.2g}, atol={atol:g}"
                ref.spread = float(np.max(np.abs(sol.y[:, -1] - ref.y)))
                break
        else:
            ref.check_label = f"scipy {s_method}: no tolerance of {s_tols} reached t = {t:g}"
    return ref


def max_err(y, ref: Reference | None):
    """Max abs difference of the state ``y`` to the reference; None when either is missing."""
    if y is None or ref is None:
        return None
    return float(np.max(np.abs(np.asarray(y) - ref.y)))
