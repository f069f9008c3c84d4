"""Chapter 5: scaled compensation (Tables 5.1, 5.2, figures 5.2-5.10)."""

from __future__ import annotations

import numpy as np

from .. import config
from ..analysis import equilibria
from . import figures
from . import measures as M
from .checks import Chapter, Check, Figure, Run, Value

QUICK_BIF = ("sweep.initial_conditions.random.n=2", "simulation.t_end=60", "sweep.tail=20")

UNROUNDED = ("friction.Fc=0.39385", "friction.vs=0.07525")  # Table 2.1's averages before rounding

RUNS = (
    Run("table5.1", "table5.1.yaml", "analysis", options={"what": "stability"}),
    Run("table5.2", "table5.2.yaml", "analysis", options={"what": "stability"}),
    # fricobs continue from the Hopf point through the fold (+2 points); folds confirmed by shooting
    Run("table5.2-branch", "table5.2.yaml", "branch", options={"after_fold": 2, "stride": 10,
                                                               "quick": {"confirm": False}},
        caption="fricobs continue (Table 5.2)"),
    Run("table5.2-unrounded", "table5.2.yaml", "branch", sets=UNROUNDED,
        options={"after_fold": 1, "stride": 50, "confirm": False, "quick": None},
        caption="as Table 5.2 with Table 2.1's unrounded averages Fc = 0.39385, vs = 0.07525"),
    # branch I is followed past the fold until it passes r = 1.01 (figure 5.4's cycles), at least 25 points; branch
    # II's stable side creeps up from its fold at 1.000034 in steps of about 5e-6: 25 points, no such rule
    Run("fig5.2", "fig5.2.yaml", "branch", options={"after_fold": 25, "until": [1.01, None], "stride": 1,
                                                    "at": [1.01], "confirm": False,
                                                    "quick": {"after_fold": 3, "stride": 5, "until": None}},
        figures=(("branch", "Figure 5.2 (fricobs plot --kind branch)"),),
        caption="branches I (eps = 1e4) and II (eps = 1e6) from the Hopf point past the fold"),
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
    # fricobs continue on the switch model: the stable cycles from r = 1.05 towards 1 by shooting
    Run("fig5.9-branch", "fig5.9.yaml", "nonsmooth_branch", options={"r_start": 1.05},
        figures=(("branch", "Figure 5.9, stable non-smooth branch (fricobs plot --kind branch)"),),
        caption="shooting on x2 = 0, symmetric friction"),
    Run("fig5.10-branch", "fig5.10.yaml", "nonsmooth_branch",
        options={"r_start": 1.05, "probe": [2e-5, 1e-6], "quick": {"probe": []}},
        figures=(("branch", "Figure 5.10, stable non-smooth branch (fricobs plot --kind branch)"),),
        caption="shooting on x2 = 0, asymmetric friction"),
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


def _folds(br) -> list:
    return br["attrs"]["special"].get("folds", [])


def _fold(o, i):
    br = o.branch("table5.2-branch", i)
    f = _folds(br)[0]
    detail = f"max x1 = {f['x1_max']:.3g} rad, T = {f['period']:.4g} s"
    if "shooting_r" in f:
        detail += f"; shooting {f['shooting_r']:.7f} (differs {f['methods_differ']:.0e})"
    if not o.skipped("table5.2-unrounded"):
        u = _folds(o.branch("table5.2-unrounded", i))[0]["r"]
        detail += f"; unrounded Fc, vs: {u:.7f} ({(u - f['r']) * 1e6:+.1f}e-6)"
    return Value(f["r"], shown=f"{f['r']:.7f}", detail=detail)


FOLD_BASIS = ("within 1e-5 (the thesis prints 7 digits, but its Table 2.1 averages are rounded: Fc = 0.3939, "
              "vs = 0.0753 for 0.39385, 0.07525, which alone moves r_Fold by a few 1e-6, see the unrounded value)")


def _t52(i, fold: bool):
    n2, eps, rb, rf = TABLE_52[i]
    where = f"L = 73.5, n1 = 0.4, n2 = {n2}, eps = {eps}"
    if fold:
        return Check("Table 5.2", f"r_Fold ({where})", rf, lambda o: _fold(o, i), expect=float(rf), tol=1e-5,
                     basis=FOLD_BASIS)
    return Check("Table 5.2", f"r_b ({where})", rb, lambda o: o.analysis("table5.2")[i].r_hopf, expect=float(rb),
                 tol=1.01e-5, basis=LAST)


def _stable_part(br):
    d = br["branch"]
    return np.asarray(d["value"]), np.asarray(d["x1_max"]), np.asarray(d["stable"], bool)


def _subcritical(o):
    br = o.branch("fig5.2", 0)
    h = br["attrs"]["special"]["hopf"][0]
    v, a, st = _stable_part(br)
    f = int(_folds(br)[0]["index"])
    # the first point sits at the Hopf point itself (multipliers 1 to 1e-8: marginal), the rest up to the fold
    ok = bool(h.get("subcritical")) and f > 1 and not st[1:f].any() and bool(a[0] < 1e-6 * a.max())
    return Value(ok, detail=f"r_b = {h['r']:.6f}; the first cycle max x1 = {a[0]:.1e} rad at r - r_b = "
                            f"{v[0] - h['r']:.1e}; {int((~st[1:f + 1]).sum())} unstable cycles from r_b down to the "
                            f"fold at r = {v[f]:.5f} (max x1 {a[f]:.3g} rad), a multiplier outside the unit circle")


def _fold_to_origin(o):
    f4, f6 = (_folds(o.branch("fig5.2", i))[0] for i in (0, 1))
    ok = 1.0 < f6["r"] < f4["r"] < 1.001 and f6["x1_max"] < f4["x1_max"]
    return Value(ok, detail=f"(r_Fold - 1, max x1) = ({f4['r'] - 1:.2e}, {f4['x1_max']:.2e}) for eps = 1e4, "
                            f"({f6['r'] - 1:.2e}, {f6['x1_max']:.2e}) for eps = 1e6")


def _eps6_from_hopf(o):
    br = o.branch("fig5.2", 1)
    h = br["attrs"]["special"]["hopf"][0]
    v, a, st = _stable_part(br)
    return Value(bool(a[0] < 1e-6 * a.max() and not st[0]),
                 shown="yes" if a[0] < 1e-6 * a.max() else "no",
                 detail=f"from r_b = {h['r']:.6f} (max x1 = {a[0]:.1e} rad) through the fold at "
                        f"{_folds(br)[0]['r']:.7f}, {len(v)} points; worst trivial-multiplier error "
                        f"{np.max(br['branch']['trivial_error']):.1e}")


def _no_more(o):
    parts, ok = [], True
    for i, eps in ((0, "1e4"), (1, "1e6")):
        br = o.branch("fig5.2", i)
        v, a, st = _stable_part(br)
        kinds = [k.decode() if isinstance(k, bytes) else str(k) for k in br["special"]["kind"]]
        others = [k for k in kinds if k not in ("hopf", "fold")]
        f = _folds(br)[0]
        after = v[int(f["index"]) + 1:]
        ok &= not others and bool(st[int(f["index"]) + 1:].all())
        parts.append(f"eps = {eps}: {len(after)} stable points from r_Fold to r = {after.max():.5f} "
                     f"(max x1 {a.max():.3g} rad), special points {', '.join(sorted(set(kinds)))}")
    return Value(bool(ok), detail="; ".join(parts))


def _at101(o):
    return o.branch("fig5.2", 0).get("at")


def _smoothing(o):
    at = _at101(o)
    layout = o.branch("fig5.2", 0)["layouts"]["at"]
    eps = o.cfg("fig5.2", 0).friction.eps
    out = []
    for j in range(len(at["value"])):
        x1, x2, xh = layout.columns(np.asarray(at["x"][j]), "x1", "x2", "xh")
        fx2 = float(eps * np.max(np.abs(x2)))
        fxh = float(eps * np.max(np.abs(xh)))
        out.append((bool(at["stable"][j]), fx2, fxh, float(np.max(np.abs(x1))), float(at["period"][j]),
                    float(at["leading"][j])))
    return out


def _unstable_101(o):
    cyc = [c for c in _smoothing(o) if not c[0]]
    if not cyc:
        return Value(False, shown="no unstable cycle at r = 1.01 on the branch")
    _, fx2, fxh, amp, T, lead = cyc[0]
    stable = [c for c in _smoothing(o) if c[0]]
    ref = f"; the stable cycle: eps max|x2| = {stable[0][1]:.3g}" if stable else ""
    atan = 2 / np.pi * np.arctan(max(fx2, fxh))
    return Value(fx2 < 10 and fxh < 10, detail=f"unstable (|mu| = {lead:.3g}), max|x1| = {amp:.2e} rad, "
                 f"T = {T:.4g} s; eps max|x2| = {fx2:.3g}, eps max|xh| = {fxh:.3g} (|2/pi atan| up to {atan:.2f})"
                 f"{ref}")


def _stable_101(o):
    cyc = [c for c in _smoothing(o) if c[0]]
    if not cyc:
        br = o.branch("fig5.2", 0)
        f = int(_folds(br)[0]["index"]) if _folds(br) else len(br["branch"]["value"]) - 1
        top = float(np.max(np.asarray(br["branch"]["value"])[f:]))
        return Value(None, shown=f"the branch did not reach r = 1.01 on its stable side (after the fold up to "
                                 f"r = {top:.6f}; stopped: {br['attrs']['branch'].get('stop')})")
    _, _, _, amp, T, lead = cyc[0]
    sim = o.sim("fig5.4").steady
    ok = sim.period is not None and abs(T - sim.period) < 1e-3 * T and abs(amp - sim.x1_max_abs) < 1e-3 * amp
    return Value(bool(ok), detail=f"branch: max|x1| = {amp:.5g} rad, T = {T:.5g} s, |mu| = {lead:.2g}; simulation: "
                                  f"{sim.x1_max_abs:.5g} rad, T = {sim.period or float('nan'):.5g} s")


def _ns(o, name):
    d = o.branch(name)["branch"]
    return (np.asarray(d["value"]), np.asarray(d["x1_max"]), np.asarray(d["stable"], bool),
            np.asarray(d["multipliers"]), o.branch(name)["attrs"]["branch"]["stop"])


def _ns_closest(o, name):
    v, a, st, mu, stop = _ns(o, name)
    gap = float(v.min() - 1.0)
    return Value(gap <= 1.0001e-5, shown=f"r - 1 = {gap:.2g}", detail=f"{len(v)} cycles from r = {v.max():g}, "
                 f"max|x1| = {a[np.argmin(v)]:.2g} rad there; stopped: {stop}")


def _ns_stable(o, name):
    v, a, st, mu, stop = _ns(o, name)
    mod = np.abs(mu @ np.array([1.0, 1j]))  # multipliers stored as [re, im]
    return Value(bool(st.all() and np.all(mod < 1.0)), detail=f"{int(st.sum())} of {len(st)} stable; largest "
                 f"non-trivial |mu| = {mod.max():.2g}")


def _ns_shrinks(o):
    v, a, st, mu, stop = _ns(o, "fig5.9-branch")
    order = np.argsort(v)
    small = order[: max(2, len(order) // 2)]
    slope = float(np.polyfit(np.log(v[small] - 1.0), np.log(a[small]), 1)[0])
    return Value(bool(np.all(np.diff(a[order]) > 0)), detail=f"max|x1| from {a[order[-1]]:.3g} rad (r - 1 = "
                 f"{v[order[-1]] - 1:.2g}) to {a[order[0]]:.2g} rad (r - 1 = {v[order[0]] - 1:.2g}); near r = 1 "
                 f"max|x1| ~ (r - 1)^{slope:.2f}")


def _ns_asym(o):
    br = o.branch("fig5.10-branch")
    v, a, st, mu, stop = _ns(o, "fig5.10-branch")
    k = int(np.argmin(v))
    text = f"followed to r - 1 = {v[k] - 1:.2g} with max|x1| = {a[k]:.3g} rad (at r - 1 = 0.05: {a[np.argmax(v)]:.3g})"
    probe = br.get("probe")
    shrinks = a[k] < 0.1 * a[np.argmax(v)]
    if probe is not None and len(probe["offset"]):
        cls = [c.decode() if isinstance(c, bytes) else str(c) for c in probe["classification"]]
        text += "; simulated from that cycle: " + ", ".join(
            f"r - 1 = {d:.0e}: {c}" + (f" max|x1| = {m:.4g}" if c in M.OSCILLATING else "")
            for d, c, m in zip(probe["offset"], cls, probe["x1_max_abs"], strict=True))
        osc = [m for d, c, m in zip(probe["offset"], cls, probe["x1_max_abs"], strict=True) if c in M.OSCILLATING]
        shrinks = shrinks and all(m < 0.1 * a[np.argmax(v)] for m in osc)
    return Value(bool(shrinks), detail=text)


WHY_ASYM = ("with the asymmetric friction of Table 2.1 at L = 73.5 (< L_c = 94.4) the stable cycle does not shrink: it "
            "keeps max|x1| of about 0.16 rad while r - 1 falls by three decades and then vanishes at finite size "
            "(the loop rests at r - 1 = 1e-6), a jump in the diagram rather than the symmetric case's branch into "
            "(1, 0); the thesis's diagram (steps in r far above 1e-4) cannot show where its cycles end")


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
        x1, xh = s.final("x1"), s.final("xh")
        n += 1
        worst_line = max(worst_line, abs(x1 + eq.x1_per_xh * xh))
        outside += not (eq.x1_min - 1e-9 <= x1 <= eq.x1_max + 1e-9)
    return worst_line, outside, n


def _rest_all(o):
    sims = o.sims("fig5.7")
    kinds = [s.steady.classification for s in sims]
    ok = all(k in ("rest_set", "rest_origin") for k in kinds)
    line, outside, n = _at_rest_in_set(o)
    finals = ", ".join(f"{s.final('x1'):.3g}" for s in sims)
    return Value(ok and outside == 0, detail=f"{sum(k != 'periodic' for k in kinds)} of {n} at rest; final x1 "
                 f"{finals} rad; {outside} outside the set; distance from the "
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
          _subcritical, expect=True, basis="fricobs continue from r_b: cycles shrink to zero at r_b, Floquet "
          "multipliers along the branch"),
    Check("Figure 5.2", "the unstable branch folds into stable cycles close to r = 1; fold -> (1, 0) as eps grows",
          "yes", _fold_to_origin, expect=True),
    Check("Figure 5.2", "eps = 1e6 (branch II) followed from the Hopf point",
          "no ('could not be followed until the Hopf bifurcation point')", _eps6_from_hopf,
          basis="the thesis expects 'a similar scenario as for branch I': the relative arclength metric follows "
                "cycles of any size, and branch II is subcritical like I"),
    Check("Figure 5.3", "no further bifurcations on the stable branch", "yes", _no_more, expect=True,
          basis="no period-doubling or torus point, every point past the fold stable"),
    Check("Figure 5.4", "r = 1.01, eps = 1e4: a stable limit cycle", "yes",
          lambda o: Value(o.sim("fig5.4").steady.classification == "periodic",
                          detail=f"T = {o.sim('fig5.4').steady.period or float('nan'):.4g} s, max|x1| = "
                                 f"{o.sim('fig5.4').steady.x1_max_abs:.3g} rad"), expect=True,
          basis="simulated from [0.05, 0, 0]"),
    Check("Figure 5.4", "r = 1.01: the coexisting unstable cycle, friction only in the smoothing region", "yes",
          _unstable_101, expect=True, basis="the branch's cycle at r = 1.01 (Newton-corrected there); smoothing "
          "region: |v| < 10/eps for v = x2 and xh, where friction and compensation are Fs (2/pi) atan(eps v) with the "
          "Stribeck curve flat (|v| << vs); the thesis's '|2/pi atan(eps v)| << 1' is loose: the atan reaches 0.86"),
    Check("Figure 5.4", "r = 1.01: the branch's stable cycle is the simulated one (top)", "yes", _stable_101,
          expect=True, basis="max|x1| and period within 0.1 %",
          quick_why="the reduced branch stops 3 points after its fold, short of r = 1.01 (the full run follows it "
                    "until it passes 1.01)"),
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
    Check("Figure 5.9", "how close to r = 1 the stable non-smooth branch is followed", "r = 1 + 1e-5",
          lambda o: _ns_closest(o, "fig5.9-branch"), expect=True,
          basis="fricobs continue (shooting on x2 = 0, tolerances 1e-12/1e-14) gets at least as close"),
    Check("Figure 5.9", "no unstable limit cycles: every cycle on the non-smooth branch is stable",
          "yes ('no unstable limit cycles could be found')", lambda o: _ns_stable(o, "fig5.9-branch"), expect=True,
          basis="Floquet multipliers of the return map (finite-difference Jacobian)"),
    Check("Figure 5.9", "the non-smooth stable cycles shrink to (1, 0) as r -> 1", "yes (figure 5.9, right)",
          _ns_shrinks, expect=True),
    Check("Figure 5.10", "asymmetric: r < 1 only rest states", "yes", lambda o: _under_rest(o, "fig5.10"), expect=True),
    Check("Figure 5.10", "asymmetric: r > 1 a stable limit cycle", "yes", lambda o: _over_cycles(o, "fig5.10"),
          expect=True),
    Check("Figure 5.10", "asymmetric: the equilibrium set is asymmetric", "yes", _asym_set, expect=True),
    Check("Figure 5.10", "asymmetric: how close to r = 1 the stable non-smooth branch is followed", "not stated",
          lambda o: _ns_closest(o, "fig5.10-branch"), basis="fricobs continue (shooting); see the next row"),
    Check("Figure 5.10", "asymmetric: every cycle on the non-smooth branch is stable", "yes (as figure 5.9)",
          lambda o: _ns_stable(o, "fig5.10-branch"), expect=True),
    Check("Figure 5.10", "asymmetric: the stable cycles shrink to (1, 0) as r -> 1, as in the symmetric case",
          "yes ('comparable with the symmetrical case')", _ns_asym, expect=True, why=WHY_ASYM),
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


def _fig52(o, path):
    brs = o.branches("fig5.2")
    figures.branch_overlay(brs, [f"eps = {b['cfg'].friction.eps:g} ({'I' if i == 0 else 'II'})"
                                 for i, b in enumerate(brs)], path,
                           "Figure 5.2: branches of limit cycles from the Hopf point r_b, n2 = 0.02, L = 73.5")


def _fig54(o, path):
    at = _at101(o)
    if at is None:
        raise ValueError("the branch has no cycles at r = 1.01")
    figures.cycles_at(at, o.branch("fig5.2", 0)["layouts"]["at"], o.cfg("fig5.2", 0), path,
                      "Figure 5.4: the cycles of branch I at r = 1.01 (eps = 1e4)")


def _fig59(o, path):
    brute = {r: v["amp"] for r, v in _bif(o, "fig5.9-zoom").items() if v["amp"] > 0}
    figures.nonsmooth_branches([o.branch("fig5.9-branch"), o.branch("fig5.10-branch")],
                               ["non-smooth, symmetric (figure 5.9)", "non-smooth, asymmetric (figure 5.10)"], path,
                               "Figures 5.9/5.10 (right): stable cycles towards r = 1 by shooting",
                               smooth=o.branches("fig5.2"), smooth_labels=["smooth eps = 1e4", "smooth eps = 1e6"],
                               brute=brute)


FIGURES = (
    Figure("fig5.2-branches", "Figure 5.2", "max x1 of the cycles against r (solid stable, dashed unstable; "
           "circles folds, squares Hopf points; black: the origin); fricobs continue", _fig52),
    Figure("fig5.4-cycles", "Figure 5.4", "the stable and the unstable cycle of branch I at r = 1.01: x1, x2, e over "
           "one period and f(x2) over the cycle's velocities", _fig54),
    Figure("fig5.9-branch", "Figures 5.9, 5.10 (right)", "max|x1| of the stable non-smooth cycles against r - 1 "
           "(shooting), the smooth branches and brute-force simulations", _fig59),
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
