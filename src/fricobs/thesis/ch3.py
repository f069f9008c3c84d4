"""Chapter 3: the smooth case (Table 3.1, figures 3.2-3.11)."""

from __future__ import annotations

import itertools

import numpy as np

from .. import config
from ..analysis import equilibria, stability
from . import measures as M
from .checks import Chapter, Check, Run, Value

RUNS = (
    Run("table3.1", "table3.1.yaml", "analysis"),
    Run("fig3.2", "fig3.2.yaml", "lyapunov", options={"L": [5, 20, 35, 50, 65, 68.5, 68.6, 68.9, 73]},
        quick=(), figures=(("lyapunov", "Figure 3.2"),), caption="regions where dV/dt > 0, smooth, eps = 1e6"),
    Run("fig3.2-gain", "fig3.2.yaml", "analysis", options={"what": "critical_gain"}),
    Run("fig3.3", "fig3.3.yaml", "simulate", quick=("simulation.t_end=20",),
        figures=(("states", "Figure 3.3"), ("friction", "Figures 3.4 and 3.5")), caption="smooth, eps = 1e3, L = 5"),
    Run("fig3.6", "fig3.6.yaml", "simulate", quick=("simulation.t_end=15",),
        figures=(("states", "Figure 3.6"), ("friction", "Figure 3.7")),
        caption="smooth, eps = 1e6, L = 35, error coordinates (e exact)"),
    Run("fig3.8", "fig3.8.yaml", "simulate", quick=("simulation.t_end=15",),
        figures=(("states", "Figure 3.8"), ("friction", "Figure 3.9")),
        caption="smooth, eps = 1e6, L = 35, the thesis's [x1, x2, xh] with stop and restart at e = 0"),
    Run("fig3.10", "fig3.10.yaml", "simulate", quick=("simulation.t_end=10",),
        figures=(("states", "Figure 3.10"), ("friction", "Figure 3.11")), caption="smooth, eps = 1e6, L = 73.5"),
)


def _table31(o, same_sign: bool):
    X2, XH, D = M.friction_difference(o.cfg("table3.1"))
    E = X2 - XH
    same = (np.sign(X2) == np.sign(XH)) & (X2 != 0) & (XH != 0)
    if same_sign:
        return float(np.max(np.abs(D[same])))
    other = ~same & (E != 0)
    return int(np.count_nonzero(np.sign(D[other]) != -np.sign(E[other]))), int(np.count_nonzero(other))


def _violations(o):
    bad, n = _table31(o, False)
    return Value(bad == 0, detail=f"{bad} of {n} grid points violate it")


def _all_gains_stable(o):
    base = o.cfg("fig3.3")
    worst = -np.inf
    for n1, n2, L in itertools.product((0.01, 0.4, 10.0), (0.001, 0.02, 1.0), (0.5, 5.0, 73.5, 1000.0)):
        c = config.override(base, {"controller.n1": n1, "controller.n2": n2, "observer.L": L})
        worst = max(worst, max(re for re, _ in stability.stability(c).eigenvalues))
    return Value(bool(worst < 0), detail=f"36 gain combinations, n1 in [0.01, 10], n2 in [0.001, 1], L in [0.5, 1000]; "
                                         f"largest real part {worst:.3g}")


def _regions(o, name):
    g = o.group(name, "regions")
    import json

    frac = g["attrs"]["positive_fraction"]
    frac = json.loads(frac) if isinstance(frac, str) else list(frac)
    return list(map(float, g["data"]["L"])), frac, g["attrs"]


def _shrinking(o):
    L, frac, _ = _regions(o, "fig3.2")
    return Value(bool(np.all(np.diff(frac) <= 0)), detail="positive share of the grid " +
                 ", ".join(f"L={a:g}: {100 * f:.2g}%" for a, f in zip(L, frac, strict=True)))


def _rise(o, name):
    s = o.sim(name)
    return Value(bool(M.max_rise(s.log10_abs_e) > 1.0), detail=f"log10|e| rises by {M.max_rise(s.log10_abs_e):.3g} "
                                                               "decades after a minimum")


def _rest(o, name):
    st = o.sim(name).steady
    return Value(st.classification == "rest_origin", detail=f"{st.classification}, max|x1| over the last "
                                                            f"{st.tail:g} s = {st.x1_max_abs:.3g} rad")


def _why_crossing(o):
    s6, s8 = o.sim("fig3.6"), o.sim("fig3.8")
    return (f"fricobs integrates e itself (log|e|, simulation.coordinates: error), in which e = 0 is exactly "
            f"invariant, so the sign of e cannot change: e falls to 10^{M.min_log10(s6.log10_abs_e):.4g} instead. "
            f"The thesis's crossings are rounding and discretisation errors of ode15s in [x1, x2, xh], as the "
            f"thesis itself says; evidence: the same case in the thesis's coordinates with stop and restart "
            f"(configs/thesis/fig3.8.yaml) changes the sign of e {M.sign_changes(s8.e)} times")


def _t2(o):
    s = o.sim("fig3.3")
    t2 = M.first_sign_change_of_xh_alone(s.t, s.x, s.layout)
    return Value(t2 is not None, detail=f"first at t = {t2:.4g} s" if t2 is not None else "never")


def _stays(o, name):
    s = o.sim(name)
    top = M.rises_after_min(s.log10_abs_e, s.t)
    return Value(bool(top < -15.0), detail=f"after log10|e| < -15 first, its largest value is {top:.3g}")


def _why_restart(o):
    s6, s8 = o.sim("fig3.6"), o.sim("fig3.8")
    return (f"in [x1, x2, xh] e = x2 - xh is known only to the rounding of x2 (about 1e-17 here); the Stribeck "
            "region amplifies that noise (L = 35 < L_c) and e grows back to "
            f"10^{M.rises_after_min(s8.log10_abs_e, s8.t):.2g} and changes sign {M.sign_changes(s8.e)} times: "
            "whether it stays near 0 depends on the rounding of the "
            "implementation, which the thesis itself calls doubtful. The exact e (error coordinates, "
            f"configs/thesis/fig3.6.yaml) stays below 10^{M.rises_after_min(s6.log10_abs_e, s6.t):.3g} after its "
            f"first approach and the solution comes to rest ({s6.steady.classification})")


CHECKS = (
    Check("Table 3.1", "rows 1-7 (signs of x2, xh differ or one is 0): sgn(f(xh) - f(x2)) = -sgn(e)",
          "always of opposite sign as e", _violations, expect=True,
          basis="every point of a 241 x 241 grid of (x2, xh) in [-0.3, 0.3]^2 rad/s, eps = 1e6"),
    Check("Table 3.1", "rows 8-9 (same sign): |f(xh) - f(x2)| <= (1 - alpha) Fs < Fs",
          "(1 - alpha)[-Fs, Fs], alpha -> 0 for eps -> inf",
          lambda o: Value(bool(_table31(o, True) < o.cfg("table3.1").friction.Fs),
                          detail=f"max |f(xh) - f(x2)| = {_table31(o, True):.6g} Nm, Fs = 0.5429 Nm"),
          expect=True, basis="on the same grid"),
    Check("Figure 3.2", "critical observer gain L_c (3.13) [1/s]", "73",
          lambda o: o.analysis("fig3.2-gain")[0].L_c, expect=73.0, tol=0.5, basis="printed as an integer"),
    Check("Figure 3.2", "L above which e = 0 is asymptotically stable (no region dV/dt > 0) [1/s]",
          "approximately 68.9 (graphical)",
          lambda o: Value(o.analysis("fig3.2-gain")[0].L_c_exact,
                          detail="exact, from inf f' of (3.11) at eps = 1e6; on the 301-point grid the regions are "
                                 f"gone from L = {_regions(o, 'fig3.2')[2].get('L_empty_grid')}"),
          expect=68.9, tol=0.5, basis="the thesis reads it off contour plots ('approximately'): +-0.5"),
    Check("Figure 3.2", "the regions where dV/dt > 0 shrink as L increases", "yes", _shrinking, expect=True),
    Check("Figure 3.2", "L_c (3.13) is sufficient, not necessary: exact bound < L_c", "yes (68.9 < 73)",
          lambda o: bool(o.analysis("fig3.2-gain")[0].L_c_exact < o.analysis("fig3.2-gain")[0].L_c), expect=True),
    Check("Section 3.3", "the origin is the unique equilibrium of (3.2)", "yes",
          lambda o: equilibria.equilibrium_set(o.cfg("fig3.3")).empty, expect=True,
          basis="fricobs equilibrium-set (smooth: (3.18) has only xh = 0)"),
    Check("Section 3.4", "origin locally asymptotically stable for every n1, n2, L > 0", "yes", _all_gains_stable,
          expect=True, basis="eigenvalues of (3.19) on a grid of gains"),
    Check("Figure 3.3", "L = 5: e is unstable in the Stribeck region (log|e| grows, t1 < t < t2)", "yes",
          lambda o: _rise(o, "fig3.3"), expect=True, basis="log10|e| rises by more than 1 decade"),
    Check("Figure 3.4", "e decays below machine accuracy (2.2e-16) in the smoothing region (t = t3)",
          "yes, 'could even decay to a much smaller level'",
          lambda o: Value(bool(M.min_log10(o.sim("fig3.3").log10_abs_e) < -15.65),
                          detail=f"fricobs follows it to 10^{M.min_log10(o.sim('fig3.3').log10_abs_e):.5g}"),
          expect=True),
    Check("Figure 3.5", "xh changes sign while x2 keeps its sign (t = t2), then e decays fast", "yes",
          _t2, expect=True),
    Check("Figure 3.3", "the solution ends at the set-point", "yes", lambda o: _rest(o, "fig3.3"), expect=True),
    Check("Figure 3.6", "L = 35, eps = 1e6: e = 0 is not globally asymptotically stable (e grows)", "yes",
          lambda o: _rise(o, "fig3.6"), expect=True),
    Check("Figure 3.7", "the solution crosses the invariant set e = 0 (sign of e changes)",
          "yes (rounding and discretisation errors; 'theoretically impossible')",
          lambda o: Value(M.sign_changes(o.sim("fig3.6").e) > 0,
                          detail=f"{M.sign_changes(o.sim('fig3.6').e)} sign changes"),
          expect=True, why=_why_crossing),
    Check("Figure 3.6", "L = 35: do limit cycles exist? (the thesis: cannot be concluded from simulations)",
          "undetermined", lambda o: _rest(o, "fig3.6"),
          basis="with the exact e this initial state comes to rest at the origin (no limit cycle)"),
    Check("Figure 3.8", "with stop and restart at e = 0 (the thesis's method), e stays at about 0 afterwards",
          "yes, 'does not show any instabilities any more'", lambda o: _stays(o, "fig3.8"), expect=True,
          why=_why_restart),
    Check("Figure 3.8", "the exact solution (error coordinates): e stays at about 0 after its first approach", "yes",
          lambda o: _stays(o, "fig3.6"), expect=True, basis="configs/thesis/fig3.6.yaml, e integrated as log|e|"),
    Check("Figure 3.10", "L = 73.5 > L_c: the solution tends to the set-point", "yes", lambda o: _rest(o, "fig3.10"),
          expect=True, quick_why="the reduced run ends at t = 10 s (the full run at 20 s) while x1 is still converging "
                                 "(max|x1| over its tail about 1e-5 rad): the tail is unresolved, not yet at rest"),
    Check("Figure 3.11", "L = 73.5: e decays without being repelled (no growth of |e|)", "yes",
          lambda o: Value(bool(M.max_rise(o.sim("fig3.10").log10_abs_e) < 0.1),
                          detail=f"largest rise of log10|e|: {M.max_rise(o.sim('fig3.10').log10_abs_e):.3g} decades"),
          expect=True, basis="log10|e| never rises by 0.1 decade"),
)

CHAPTER = Chapter(3, "Closed-loop system analysis: smooth case", RUNS, CHECKS,
                  intro="The smooth friction model (3.1): observer-error stability and L_c (3.13), the unique and "
                        "locally stable origin, and the simulations of figures 3.3-3.11. fricobs integrates the "
                        "observer error itself (log|e|), which the thesis could not: the questions its simulations "
                        "left open are answered here.")
