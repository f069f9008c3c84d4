"""Chapter 5: scaled compensation (Tables 5.1, 5.2, figures 5.2-5.10)."""

from __future__ import annotations

import numpy as np

from .. import config
from ..analysis import equilibria
from . import figures
from . import measures as M
from .checks import Chapter, Check, Figure, Run, Value

CONTINUE = "needs `fricobs continue` (limit-cycle continuation)"
QUICK_BIF = ("sweep.initial_conditions.random.n=2", "simulation.t_end=60", "sweep.tail=20")

RUNS = (
    Run("table5.1", "table5.1.yaml", "analysis", options={"what": "stability"}),
    Run("table5.2", "table5.2.yaml", "analysis", options={"what": "stability"}),
    Run("fig5.4", "fig5.4.yaml", "simulate", options={"tail": 20.0}, quick=("simulation.t_end=30",),
        figures=(("states", "Figure 5.4 (top, stable cycle)"), ("phase", "Figure 5.4, projection")),
        caption="smooth, eps = 1e4, L = 73.5, r = 1.01"),
    Run("fig5.5", "fig5.5.yaml", "analysis", options={"what": "equilibrium_set"}),
    Run("fig5.6", "fig5.6.yaml", "gain_map", options={"axes": [["observer.L", [10, 200, 96]],
                                                             ["controller.n1", [0.05, 1.0, 96]]]},
        figures=(("gain_map", "Figure 5.6 (left)"),), caption="max |x1*| over L and n1, n2 = 0.02, r = 0.9"),
    Run("fig5.6-right", "fig5.6-right.yaml", "gain_map", options={"axes": [["observer.L", [10, 200, 96]],
                                                                         ["controller.n2", [0.005, 0.2, 96]]]},
        figures=(("gain_map", "Figure 5.6 (right)"),), caption="max |x1*| over L and n2, n1 = 0.1, r = 0.9"),
    Run("fig5.7", "fig5.7.yaml", "simulate", quick=("simulation.t_end=30", "sweep.tail=10"),
        caption="r = 0.9, L = 73.5, switch model"),
    Run("fig5.8", "fig5.8.yaml", "simulate", quick=("simulation.t_end=60", "sweep.tail=20"),
        caption="r > 1 from 2 eta [0, 1, 1], L = 73.5"),
    Run("fig5.9", "fig5.9.yaml", "sweep", quick=QUICK_BIF + ("sweep.axes={compensation.r: [0.9, 1.0, 1.05]}",),
        figures=(("bifurcation", "Figure 5.9"),)),
    Run("fig5.9-zoom", "fig5.9-zoom.yaml", "sweep", quick=QUICK_BIF + ("sweep.axes={compensation.r: [1.001]}",),
        figures=(("bifurcation", "Figure 5.9 (right), near r = 1"),)),
    Run("fig5.10", "fig5.10.yaml", "sweep", quick=QUICK_BIF + ("sweep.axes={compensation.r: [0.9, 1.0, 1.05]}",),
        figures=(("bifurcation", "Figure 5.10"),)),
)

# Table 5.1 as printed: (L, eps, b4/L, r_b, omega, lambda3)
TABLE_51 = (("7.3500", "1e4", "1.52780", "1.52803", "4.8483", "-1.3295e5"),
            ("7.3500", "1e6", "1.52780", "1.52800", "4.8486", "-1.3293e7"),
            ("73.500", "1e4", "1.05279", "1.05282", "4.0245", "-1.3301e5"),
            ("73.500", "1e6", "1.05279", "1.05279", "4.0245", "-1.3293e7"),
            ("735.00", "1e6", "1.00528", "1.00528", "3.9289", "-1.3293e7"),
            ("7350.0", "1e6", "1.00053", "1.00053", "3.9233", "-1.3301e7"))
TABLE_52 = (("0.02", "1e4", "1.05282", "1.000612"), ("0.02", "1e6", "1.05279", "1.000033"),
            ("0.20", "1e4", "1.14708", "1.001637"), ("0.20", "1e6", "1.14699", "1.000086"))
LAST = "printed to 5 decimals, rounded or truncated: one unit of the last digit"


def _why_b4(o, i):
    s = o.analysis("table5.1")[i]
    return (f"b4/L = 1 + (b + n2)/(L J) = {s.b4_over_L:.6f} exactly at L = 7.35; the thesis's own r_b at eps = 1e6 "
            "(1.52800, which agrees) tends to b4/L as eps -> infinity, so the printed 1.52780 is a slip")


def _why_omega(o, i):
    s = o.analysis("table5.1")[i]
    om = [x.omega_hopf for x in o.analysis("table5.1")]
    return (f"at the Hopf point omega = sqrt(c/a) of (5.3)-(5.5) = {s.omega_hopf:.5f} (the eigenvalue pair of (5.2) "
            "at r_b gives the same to 1e-9); along the eps = 1e6 rows omega falls monotonically with L to "
            f"sqrt(n1/J) = 3.92232 ({om[1]:.5f}, {om[3]:.5f}, {om[4]:.5f}, {om[5]:.5f}), and the neighbouring printed "
            "values agree with it: the printed value is off that curve")


def _t51(i, col):
    L, eps, b4L, rb, om, l3 = TABLE_51[i]
    where = f"L = {L}, eps = {eps}"
    get = {"b4/L": lambda o: o.analysis("table5.1")[i].b4_over_L, "r_b": lambda o: o.analysis("table5.1")[i].r_hopf,
           "omega": lambda o: o.analysis("table5.1")[i].omega_hopf,
           "lambda3": lambda o: o.analysis("table5.1")[i].lambda3_hopf}[col]
    printed = {"b4/L": b4L, "r_b": rb, "omega": om, "lambda3": l3}[col]
    why = ""
    if col == "b4/L" and i < 2:
        why = lambda o: _why_b4(o, i)  # noqa: E731
    if col == "omega" and i in (1, 4):
        why = lambda o: _why_omega(o, i)  # noqa: E731
    tol, rel, basis = {"b4/L": (1.01e-5, False, LAST), "r_b": (1.01e-5, False, LAST),
                       "omega": (1.01e-4, False, "printed to 4 decimals: one unit of the last digit"),
                       "lambda3": (1e-4, True, "printed to 5 significant digits")}[col]
    return Check("Table 5.1", f"{col} ({where})", printed, get, expect=float(printed), tol=tol, rel=rel, basis=basis,
                 why=why)


def _t52(i, fold: bool):
    n2, eps, rb, rf = TABLE_52[i]
    where = f"L = 73.5, n1 = 0.4, n2 = {n2}, eps = {eps}"
    if fold:
        return Check("Table 5.2", f"r_Fold ({where})", rf, pending=CONTINUE)
    return Check("Table 5.2", f"r_b ({where})", rb, lambda o: o.analysis("table5.2")[i].r_hopf, expect=float(rb),
                 tol=1.01e-5, basis=LAST)


def _decreasing(seq) -> bool:
    return bool(np.all(np.diff(np.asarray(seq, float)) < 0))


def _eq_widths(o):
    sets = o.analysis("fig5.5")
    L = [c.observer.L for c in o.configs("fig5.5")]
    return L, [s.xh_max for s in sets]


def _compare_r(o):
    base = o.loaded("fig5.5").base
    w = {r: equilibria.equilibrium_set(config.override(base, {"compensation.r": r})).xh_max for r in (0.0, 0.9, 1.0)}
    return Value(bool(w[0.0] > w[0.9] > w[1.0]), detail=f"L = {base.observer.L:g}: max(xh*) = " +
                 ", ".join(f"{v:.3g} (r = {r:g})" for r, v in w.items()))


def _map(o, name):
    g = o.group(name, "map")["data"]
    return g["x1_max"], g["axis0"], g["axis1"]


def _map_trend(o, name, axis, sign):
    x, a0, a1 = _map(o, name)
    d = np.diff(x, axis=axis)
    ok = bool(np.all(d <= 0)) if sign < 0 else bool(np.all(d >= 0))
    return Value(ok, detail=f"max |x1*| from {x.min():.3g} to {x.max():.3g} rad over the map")


def _at_rest_in_set(o):
    worst_line, outside, n = 0.0, 0, 0
    for s in o.sims("fig5.7"):
        eq = equilibria.equilibrium_set(s.cfg)
        x1, xh = float(s.x[-1, 0]), float(s.x[-1, 2])
        n += 1
        worst_line = max(worst_line, abs(x1 + eq.x1_per_xh * xh))
        outside += not (eq.x1_min - 1e-9 <= x1 <= eq.x1_max + 1e-9)
    return worst_line, outside, n


def _rest_all(o):
    sims = o.sims("fig5.7")
    kinds = [s.steady.classification for s in sims]
    ok = all(k in ("rest_set", "rest_origin") for k in kinds)
    line, outside, n = _at_rest_in_set(o)
    return Value(ok and outside == 0, detail=f"{sum(k != 'periodic' for k in kinds)} of {n} at rest; final x1 "
                 f"{', '.join(f'{s.x[-1, 0]:.3g}' for s in sims)} rad; {outside} outside the set; distance from the "
                 f"line (5.9) at most {line:.2g} rad")


def _grow(o):
    sims = o.sims("fig5.8")
    ok = all(s.steady.classification in M.OSCILLATING and s.steady.x1_max_abs > 1e-3 for s in sims)
    return Value(ok, detail="; ".join(f"r = {s.cfg.compensation.r:g}: {s.steady.classification}, max|x1| = "
                                      f"{s.steady.x1_max_abs:.3g}" + (f", T = {s.steady.period:.4g} s"
                                                                       if s.steady.period else "") for s in sims))


def _bif(o, name):
    return M.per_value(o.sweep(name), "compensation.r")


def _under_rest(o, name):
    d = _bif(o, name)
    bad = [r for r, v in d.items() if r < 1 and any(c not in ("rest_set", "rest_origin") for c in v["classes"])]
    return Value(not bad, detail=f"{sum(1 for r in d if r < 1)} values r < 1" + (f"; not at rest at r = {bad}"
                                                                                  if bad else ", all at rest"))


def _over_cycles(o, name):
    d = _bif(o, name)
    over = {r: v for r, v in d.items() if r > 1}
    bad = [r for r, v in over.items() if v["amp"] == 0.0]
    return Value(not bad, detail=f"{len(over)} values r > 1" + (f"; no cycle at r = {bad}" if bad else
                                                                ", a cycle at each"))


def _amp_grows(o, name):
    d = _bif(o, name)
    amps = [v["amp"] for r, v in d.items() if r > 1]
    return Value(bool(np.all(np.diff(amps) > 0)), detail=", ".join(f"{a:.3g}" for a in amps[:: max(1, len(amps) // 5)]))


def _set_shrinks(o, name):
    base = o.sweep(name)["base"]
    rs = [r for r in _bif(o, name) if r < 1]
    x1 = [equilibria.equilibrium_set(config.override(base, {"compensation.r": r})).x1_max_abs for r in rs]
    return Value(_decreasing(x1), detail=f"max |x1*| from {x1[0]:.3g} (r = {rs[0]:g}) to {x1[-1]:.3g} rad "
                                         f"(r = {rs[-1]:g})" if rs else "no r < 1")


def _inside(o, name):
    base, d = o.sweep(name)["base"], _bif(o, name)
    out = 0
    for r, v in d.items():
        eq = equilibria.equilibrium_set(config.override(base, {"compensation.r": r}))
        out += sum(not (eq.x1_min - 1e-7 <= x <= eq.x1_max + 1e-7) for x in v["x1_rest"])
    return Value(out == 0, detail=f"{sum(len(v['x1_rest']) for v in d.values())} rest states, {out} outside")


def _at_one(o, name):
    v = _bif(o, name).get(1.0)
    if v is None:
        return Value(None, shown="r = 1 not swept")
    return Value(all(c == "rest_origin" for c in v["classes"]), detail=", ".join(sorted(set(v["classes"]))))


def _zoom(o):
    d = _bif(o, "fig5.9-zoom")
    r0 = min(d)
    return Value(d[r0]["amp"] > 0, detail="; ".join(f"r - 1 = {r - 1:.0e}: max|x1| = {v['amp']:.3g}"
                                                     for r, v in d.items()))


def _asym_set(o):
    eq = equilibria.equilibrium_set(config.override(o.sweep("fig5.10")["base"], {"compensation.r": 0.9}))
    return Value(abs(eq.x1_max + eq.x1_min) > 1e-3, detail=f"r = 0.9: x1* in [{eq.x1_min:.4g}, {eq.x1_max:.4g}] rad")


CHECKS = (
    *(_t51(i, col) for i in range(6) for col in ("b4/L", "r_b", "omega", "lambda3")),
    Check("Table 5.1", "r_b > 1: the origin loses stability only when over-compensated", "yes (b4 > L)",
          lambda o: Value(all(s.r_hopf > 1 for s in o.analysis("table5.1")), detail="every row"), expect=True),
    *(_t52(i, fold) for i in range(4) for fold in (False, True)),
    Check("Figure 5.2", "Hopf bifurcation at r_b is subcritical (eps = 1e4): unstable cycles born", "yes",
          pending=CONTINUE),
    Check("Figure 5.2", "the unstable branch folds into stable cycles close to r = 1; fold -> (1, 0) as eps grows",
          "yes", pending=CONTINUE),
    Check("Figure 5.3", "no further bifurcations on the stable branch", "yes", pending=CONTINUE),
    Check("Figure 5.4", "r = 1.01, eps = 1e4: a stable limit cycle", "yes",
          lambda o: Value(o.sim("fig5.4").steady.classification == "periodic",
                          detail=f"T = {o.sim('fig5.4').steady.period or float('nan'):.4g} s, max|x1| = "
                                 f"{o.sim('fig5.4').steady.x1_max_abs:.3g} rad"), expect=True,
          basis="simulated from [0.05, 0, 0]"),
    Check("Figure 5.4", "r = 1.01: the coexisting unstable cycle, friction only in the smoothing region", "yes",
          pending=CONTINUE),
    Check("Figure 5.5", "r = 0.9: max(xh*) of (5.10) decreases with increasing L", "yes",
          lambda o: Value(_decreasing(_eq_widths(o)[1]), detail=", ".join(
              f"L={L:g}: {w:.3g}" for L, w in zip(*_eq_widths(o), strict=True))), expect=True),
    Check("Figure 5.5", "zero width is not possible (r = 0.9)", "yes",
          lambda o: Value(all(w > 0 for w in _eq_widths(o)[1])), expect=True),
    Check("Figure 5.5", "the set for r = 0.9 is smaller than for r = 0, larger than for r = 1", "yes",
          _compare_r, expect=True),
    Check("Figure 5.6", "max(x1*) decreases for L increasing (left: every n1)", "yes",
          lambda o: _map_trend(o, "fig5.6", 0, -1), expect=True),
    Check("Figure 5.6", "n1 up => max(x1*) down", "yes", lambda o: _map_trend(o, "fig5.6", 1, -1), expect=True),
    Check("Figure 5.6", "max(x1*) decreases for L increasing (right: every n2)", "yes",
          lambda o: _map_trend(o, "fig5.6-right", 0, -1), expect=True),
    Check("Figure 5.6", "n2 up => max(x1*) up", "yes", lambda o: _map_trend(o, "fig5.6-right", 1, 1), expect=True),
    Check("Figure 5.7", "r = 0.9: all solutions tend to the equilibrium set, no limit cycles", "yes", _rest_all,
          expect=True, basis="final states in [x1_min, x1_max] of (5.8)-(5.10) and on the line (5.9)"),
    Check("Figure 5.8", "r > 1 from x_b(0) = 2 eta [0, 1, 1]: the origin is not stable (oscillation)", "yes", _grow,
          expect=True),
    Check("Figure 5.9", "r < 1: only rest states (no limit cycles found)", "yes", lambda o: _under_rest(o, "fig5.9"),
          expect=True),
    Check("Figure 5.9", "r > 1: a stable limit cycle", "yes", lambda o: _over_cycles(o, "fig5.9"), expect=True),
    Check("Figure 5.9", "the cycle's max|x1| grows with r", "yes", lambda o: _amp_grows(o, "fig5.9"), expect=True),
    Check("Figure 5.9", "the equilibrium set (max steady-state error) shrinks as r rises to 1", "yes",
          lambda o: _set_shrinks(o, "fig5.9"), expect=True),
    Check("Figure 5.9", "rest states lie in the equilibrium set (5.8)-(5.10) of their r", "yes",
          lambda o: _inside(o, "fig5.9"), expect=True),
    Check("Figure 5.9", "r = 1 (exact, L > L_c): every state comes to rest at the origin", "yes",
          lambda o: _at_one(o, "fig5.9"), expect=True),
    Check("Figure 5.9", "stable cycles exist down to r = 1 + 1e-5", "followed until r = 1 + 1e-5", _zoom, expect=True,
          basis="brute force at r - 1 = 1e-5 ... 1e-2"),
    Check("Figure 5.10", "asymmetric: r < 1 only rest states", "yes", lambda o: _under_rest(o, "fig5.10"), expect=True),
    Check("Figure 5.10", "asymmetric: r > 1 a stable limit cycle", "yes", lambda o: _over_cycles(o, "fig5.10"),
          expect=True),
    Check("Figure 5.10", "asymmetric: the equilibrium set is asymmetric", "yes", _asym_set, expect=True),
    Check("Figure 5.10", "asymmetric, r = 1 (L = 73.5 < L_c = 94.4): steady state", "not discussed",
          lambda o: Value(sorted(set(_bif(o, "fig5.10").get(1.0, {"classes": ["not swept"]})["classes"])) or None),
          basis="L < L_c: the set (4.38) is not empty, so states may stick off the origin"),
)


def _fig57(o, path):
    sims = o.sims("fig5.7")
    eq = equilibria.equilibrium_set(sims[0].cfg)
    figures.phase_overlay(sims, [f"x0 = [{', '.join(f'{v:g}' for v in s.cfg.simulation.x0)}]" for s in sims], path,
                          "Figure 5.7: r = 0.9, L = 73.5: solutions end in the equilibrium set", eq_set=eq, zoom=0.4)


def _fig58(o, path):
    sims = o.sims("fig5.8")
    figures.phase_overlay(sims, [f"r = {s.cfg.compensation.r:g}" for s in sims], path,
                          "Figure 5.8: r > 1 from 2 eta [0, 1, 1]: the origin is unstable")


def _fig55(o, path):
    figures.equilibrium_curves(o.configs("fig5.5"), o.analysis("fig5.5"), path,
                               "Figure 5.5: where (5.10) holds for xh > 0, r = 0.9, per L")


FIGURES = (
    Figure("fig5.5-curves", "Figure 5.5", "(b + L J) xh + r g(xh) against xh > 0 and F_s; bars: the set (5.10)",
           _fig55),
    Figure("fig5.7-overlay", "Figure 5.7", "solutions for r = 0.9 projected on x2 = 0 with the equilibrium set",
           _fig57),
    Figure("fig5.8-overlay", "Figure 5.8", "three r > 1 from 2 eta [0, 1, 1], projected on x2 = 0", _fig58),
)

CHAPTER = Chapter(5, "Closed-loop system analysis: a non-exact case", RUNS, CHECKS, FIGURES,
                  intro="Scaled compensation r: the smooth origin's Hopf value r_b (Tables 5.1, 5.2), the "
                        "continuation of its limit cycles (pending: fricobs continue), the non-smooth equilibrium "
                        "sets (figures 5.5, 5.6) and the brute-force bifurcation diagrams (figures 5.9, 5.10).")
