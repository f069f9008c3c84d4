"""Chapter 6: experimental results (figures 6.1, 6.2 simulated; figures 6.3-6.8 as virtual experiments)."""

from __future__ import annotations

import numpy as np

from .. import config
from ..analysis import equilibria
from ..analysis.measured import measured
from . import figures
from . import measures as M
from .checks import Chapter, Check, Figure, Run, Value

Q = 3.835e-5  # the setup's encoder count, rad (configs/thesis/fig6.3-6.8.yaml)
R3 = ("sweep.axes={compensation.r: [1.0, 1.01, 1.05]}",)
R2 = ("sweep.axes={compensation.r: [1.01, 1.05]}",)
CONT = ("sampling=null",)
QUICK_V = ("simulation.t_end=60", "sweep.tail=30")
EVENT = ("friction.treatment=event", "friction.eta=null")
ONE_B = ("friction.positive.b=0.0809", "friction.negative.b=0.0809")
QUICK_SIM = ("simulation.t_end=60", "sweep.tail=30")
QUICK_SWEEP = ("sweep.initial_conditions.random.n=3", "simulation.t_end=60", "sweep.tail=30")

RUNS = (
    Run("fig6.1", "fig6.1.yaml", "simulate", quick=QUICK_SIM, figures=(("states", "Figure 6.1 (top)"),),
        caption="asymmetric friction, switch model, L = 10, r = 1"),
    Run("fig6.1-one-b", "fig6.1.yaml", "simulate", sets=ONE_B, quick=QUICK_SIM,
        figures=(("states", "Figure 6.1 (top), one viscous coefficient"),),
        caption="as figure 6.1 with b+ = b- = 0.0809"),
    Run("fig6.1-attractors", "fig6.1-attractors.yaml", "sweep", quick=QUICK_SWEEP,
        figures=(("coexistence", "Figure 6.1, attractors"),)),
    Run("fig6.1-attractors-event", "fig6.1-attractors.yaml", "sweep", sets=EVENT, quick=QUICK_SWEEP,
        figures=(("coexistence", "Figure 6.1, attractors (exact stick/slip)"),)),
    Run("fig6.1-attractors-one-b", "fig6.1-attractors.yaml", "sweep", sets=ONE_B, quick=QUICK_SWEEP,
        figures=(("coexistence", "Figure 6.1, attractors (one viscous coefficient)"),)),
    Run("fig6.2", "fig6.2.yaml", "simulate", options={"tail": 90.0}, quick=("simulation.t_end=60",),
        figures=(("states", "Figure 6.2 (right)"),), caption="asymmetric friction, L = 10, r = 1.01"),
    # the virtual experiments: the sampled-data loop (1 kHz, zoh observer, encoder count 3.835e-5 rad)
    Run("fig6.3", "fig6.3.yaml", "simulate", options={"tail": 90.0}, quick=("simulation.t_end=60",),
        figures=(("states", "Figure 6.3 (left), virtual"),), caption="sampled loop, L = 10, r = 1.01"),
    Run("fig6.4", "fig6.4.yaml", "simulate", sets=R3, quick=QUICK_V, caption="sampled loop, L = 35"),
    Run("fig6.4-continuous", "fig6.4.yaml", "simulate", sets=R2 + CONT, quick=QUICK_V,
        caption="continuous loop (5.7), L = 35"),
    Run("fig6.5", "fig6.5.yaml", "simulate", sets=R3, quick=QUICK_V,
        figures=(("states", "Figure 6.5 (left), virtual"),), caption="sampled loop, L = 100"),
    Run("fig6.5-continuous", "fig6.5.yaml", "simulate", sets=R2 + CONT, quick=QUICK_V,
        caption="continuous loop (5.7), L = 100"),
    Run("fig6.5-unquantized", "fig6.5.yaml", "simulate",
        sets=("sweep.axes={compensation.r: [1.01]}", "sampling.quantization=0"), quick=QUICK_V,
        caption="sampled loop without quantization, L = 100, r = 1.01"),
    Run("fig6.6", "fig6.6.yaml", "simulate", quick=("simulation.t_end=30", "sweep.tail=10"),
        caption="sampled loop, L = 95, r = 0.8"),
    Run("fig6.7", "fig6.7.yaml", "simulate", quick=("simulation.t_end=30", "sweep.tail=10"),
        caption="sampled loop, L = 95, r = 0"),
    Run("fig6.8", "fig6.8.yaml", "sweep", quick=("sweep.axes={compensation.r: [0.8, 0.9, 1.0, 1.05, 1.1]}",
                                                 "sweep.initial_conditions.random.n=2", "simulation.t_end=60",
                                                 "sweep.tail=20"),
        figures=(("bifurcation", "Figure 6.8, virtual"),), caption="sampled loop, L = 95"),
)


def _atts(o, name):
    return o.attractors(name)


def _count(o, name):
    atts = _atts(o, name)
    return Value(len(M.oscillations(atts)), detail=M.describe(atts))


def _why_two(o):
    one = M.oscillations(_atts(o, "fig6.1-attractors-one-b"))
    return ("Table 2.1's viscous coefficients differ (b+ = 0.0828, b- = 0.0790) while the observer has one b (the "
            "mean 0.0809), so e' holds (b_obs - b+-) x2 / J and e = 0 is not invariant: the solution that starts with "
            "e > 0 crosses to e < 0 and joins the other cycle. Evidence: with one viscous coefficient b+- = 0.0809 "
            f"(same sweep, --set friction.positive.b / negative.b) fricobs finds {len(one)} oscillating attractors: "
            + M.describe(one) + ", the thesis's two asymmetric cycles on their own sides of e = 0")


def _why_event(o):
    return ("exact stick/slip: e = 0 is reached exactly when a stick phase ends (rule (4.2)); with one viscous "
            "coefficient it would stay 0 and the motion decay (chapter 4), here the (b_obs - b+-) x2 term drives e "
            "off 0 again and one cycle remains, crossing e = 0; the thesis's two cycles need its band model and one b")


def _two_sides(o):
    atts = M.oscillations(_atts(o, "fig6.1-attractors-one-b"))
    sides = {a.side for a in atts}
    return Value(sides == {"e > 0", "e < 0"}, detail=", ".join(sorted(sides)) or "no cycles")


def _asym(o):
    atts = M.oscillations(_atts(o, "fig6.1-attractors-one-b"))
    amps = [a.amplitude for a in atts]
    return Value(len(amps) == 2 and abs(amps[0] - amps[1]) > 0.02 * max(amps),
                 detail=", ".join(f"max|x1| = {a:.3g}" for a in amps))


def _one_cycle(o):
    s = o.sim("fig6.2")
    return Value(s.steady.classification == "periodic",
                 detail=f"T = {s.steady.period or float('nan'):.4g} s, max|x1| = {s.steady.x1_max_abs:.3g} rad")


def _crosses(o):
    s = o.sim("fig6.2")
    n = M.sign_changes(s.e, s.t, float(s.t[-1]) - s.steady.tail)
    return Value(n > 0, detail=f"{n} sign changes of e over the tail")


def _covers(o):
    big = o.sim("fig6.2").steady.x1_max_abs
    small = [a.amplitude for a in M.oscillations(_atts(o, "fig6.1-attractors-one-b"))]
    return Value(bool(small) and big >= max(small), detail=f"{big:.3g} against " + ", ".join(f"{a:.3g}" for a in small))


def _s(o, name, i=0) -> M.Sampled:
    return M.sampled(o.samples(name, i), o.tail(name) or 30.0, Q)


def _r(o, name, i):
    return o.cfg(name, i).compensation.r


def _index(o, name, r):
    return next(i for i in range(len(o.paths(name))) if abs(_r(o, name, i) - r) < 1e-12)


def _osc_like(o, name, cont, i_s, i_c):
    s, c = _s(o, name, i_s), o.sim(cont, i_c).steady
    ratio = s.amplitude / c.x1_max_abs if c.x1_max_abs else float("nan")
    return s, c, ratio


def _fig63(o):
    s, c, ratio = _osc_like(o, "fig6.3", "fig6.2", 0, 0)
    return Value(s.moving and abs(ratio - 1) < 0.15, detail=f"sampled: y in [{s.y_min:.3g}, {s.y_max:.3g}] rad over "
                 f"the tail; continuous r = 1.01 cycle: max|x1| = {c.x1_max_abs:.3g} rad (ratio {ratio:.3f})")


def _oscillates(o, name, rs):
    parts, ok = [], True
    for r in rs:
        s = _s(o, name, _index(o, name, r))
        ok &= s.moving
        parts.append(f"r = {r:g}: y in [{s.y_min:.3g}, {s.y_max:.3g}] rad")
    return Value(bool(ok), detail="; ".join(parts))


def _l35_shift(o):
    parts = []
    for r in (1.01, 1.05):
        s = _s(o, "fig6.4", _index(o, "fig6.4", r))
        c = o.sim("fig6.4-continuous", _index(o, "fig6.4-continuous", r)).steady
        parts.append(f"r = {r:g}: sampled max|y| = {s.amplitude:.3g}, continuous max|x1| = {c.x1_max_abs:.3g} rad")
    return Value("the sampled r = 1.01 run stays with the continuous r = 1.01 cycle", detail="; ".join(parts))


def _exact100(o):
    s = _s(o, "fig6.5", _index(o, "fig6.5", 1.0))
    return Value(s.moving, shown="no" if not s.moving else "yes",
                 detail=f"rests at y = {s.y_final:.3g} rad (x1 = {s.x1_final:.2g} rad, {abs(s.x1_final) / Q:.2f} "
                        f"counts) from x0 = [0.001, 0.001, 0.002]")


WHY_EXACT = ("the virtual plant has exactly the friction the compensation assumes (r = 1): at L = 100 > L_c+ = 94.4 "
             "the sampled (1 kHz), quantized (3.835e-5 rad) loop comes to rest within a count, so sampling and the "
             "encoder alone do not sustain the oscillation; the thesis attributes its measured oscillation to the "
             "imperfect friction model, and over-compensation reproduces it (next row: r = 1.01, 1.05 oscillate)")


def _asym100(o):
    parts, ok = [], True
    for r in (1.01, 1.05):
        s = _s(o, "fig6.5", _index(o, "fig6.5", r))
        ok &= s.moving and abs(s.y_max + s.y_min) > 0.1 * s.amplitude
        parts.append(f"r = {r:g}: y in [{s.y_min:.3g}, {s.y_max:.3g}] rad")
    return Value(bool(ok), detail="; ".join(parts))


def _rough(o):
    rows = [("fig6.3", 0, 10.0), ("fig6.4", _index(o, "fig6.4", 1.01), 35.0), ("fig6.5", _index(o, "fig6.5", 1.01),
                                                                              100.0)]
    vals = [(_s(o, n, i), L) for n, i, L in rows]
    rough = [s.rough for s, _ in vals]
    base = _s(o, "fig6.5-unquantized").rough
    return Value(bool(np.all(np.diff(rough) > 0) and rough[-1] > 10 * base),
                 detail="; ".join(f"L = {L:g}: {s.rough:.2g} rad/s = {s.rough / (L * Q):.2f} L q (step rms "
                                  f"{s.step:.2g})" for s, L in vals) + f"; L = 100 without quantization: {base:.1g}")


def _line(cfg):
    return -(cfg.observer_b() + cfg.observer.L * cfg.plant.J + cfg.controller.n2) / cfg.controller.n1


def _rest_on_line(o, name):
    sims = o.sims(name)
    eq = equilibria.equilibrium_set(sims[0].cfg)
    at_rest = [s.steady.classification in ("rest_set", "rest_origin") for s in sims]
    stats = [_s(o, name, i) for i in range(len(sims))]
    k = _line(sims[0].cfg)
    off = max(abs(st.y_final - k * st.xh_final) for st in stats)
    outside = sum(not (eq.x1_min - Q <= st.x1_final <= eq.x1_max + Q) for st in stats)
    return Value(all(at_rest) and outside == 0 and off < 2 * Q,
                 detail=f"{sum(at_rest)} of {len(sims)} at rest; x1 in [{min(st.x1_final for st in stats):.3g}, "
                        f"{max(st.x1_final for st in stats):.3g}] rad, the set (5.8)-(5.10) [{eq.x1_min:.3g}, "
                        f"{eq.x1_max:.3g}]; {outside} outside; measured y from the line (5.9) at most {off / Q:.2f} "
                        "counts")


def _r0_larger(o):
    e8 = max(abs(_s(o, "fig6.6", i).x1_final) for i in range(len(o.paths("fig6.6"))))
    e0 = max(abs(_s(o, "fig6.7", i).x1_final) for i in range(len(o.paths("fig6.7"))))
    s8 = equilibria.equilibrium_set(o.cfg("fig6.6")).x1_max_abs
    s0 = equilibria.equilibrium_set(o.cfg("fig6.7")).x1_max_abs
    return Value(bool(e0 > 2 * e8), detail=f"largest |x1| at rest: r = 0: {e0:.3g} rad, r = 0.8: {e8:.3g} rad; "
                                           f"the sets' max|x1*|: {s0:.3g} and {s8:.3g} rad")


def _bif68(o):
    return M.per_value(o.sweep("fig6.8"), "compensation.r")


def _err_decreases(o):
    d = _bif68(o)
    under = {r: v for r, v in d.items() if r < 1 and not v["amp"]}
    errs = [max((abs(x) for x in v["x1_rest"]), default=0.0) for v in under.values()]
    base = o.sweep("fig6.8")["base"]
    bound = [equilibria.equilibrium_set(config.override(base, {"compensation.r": r})).x1_max_abs for r in under]
    return Value(bool(len(bound) > 1 and np.all(np.diff(bound) < 0) and errs[-1] < errs[0]),
                 detail=", ".join(f"r = {r:g}: {e:.3g}" for r, e in list(zip(under, errs, strict=True))[:: max(
                     1, len(errs) // 5)]) + f" rad (largest |x1| at rest of the sampled states; the set's bound "
                                            f"from {bound[0]:.3g} to {bound[-1]:.3g})")


def _onset(o):
    d = _bif68(o)
    osc = [r for r, v in d.items() if v["amp"] > 0]
    rest = [r for r, v in d.items() if r < (min(osc) if osc else 9) and v["amp"] == 0]
    amps = [d[r]["amp"] for r in osc]
    ok = bool(osc) and min(osc) > 1.0 and all(d[r]["amp"] > 0 for r in d if r > min(osc)) and bool(
        np.all(np.diff(amps) > 0))
    return Value(ok, detail=(f"rest up to r = {max(rest):g}, " if rest else "") + (
        f"oscillation from r = {min(osc):g}: max|x1| " + ", ".join(f"{a:.3g}" for a in amps) if osc else
        "no oscillation"))


# why the reduced run (--quick) cannot reproduce the rows on the cycles with one viscous coefficient
QUICK_ONE_B = ("3 random initial states over 60 s (the full sweep: 24 over 150 s) may all stick in the equilibrium "
               "set (L = 10 < L_c) and reach neither cycle")

CHECKS = (
    Check("Figure 6.1", "L = 10, r = 1, asymmetric friction: distinct limit cycles (24 random initial states)",
          "2 ('two coexisting limit cycles')", lambda o: _count(o, "fig6.1-attractors"), expect=2, why=_why_two,
          basis="fricobs sweep; cycles grouped by the side of e, max|x1| and period within 2 %"),
    Check("Figure 6.1", "the same with exact stick/slip (treatment: event)", "2",
          lambda o: _count(o, "fig6.1-attractors-event"), expect=2, why=_why_event),
    Check("Figure 6.1", "one viscous coefficient (b+- = 0.0809): distinct limit cycles", "2",
          lambda o: _count(o, "fig6.1-attractors-one-b"), expect=2, quick_why=QUICK_ONE_B),
    Check("Figure 6.1", "the cycles exist each on its own side of e = 0 (one b)", "yes", _two_sides, expect=True,
          quick_why=QUICK_ONE_B),
    Check("Figure 6.1", "the two cycles are no longer symmetrical (one b)", "yes", _asym, expect=True,
          quick_why=QUICK_ONE_B),
    Check("Figure 6.1", "steady states besides the cycles (L = 10 < L_c)", "not mentioned",
          lambda o: Value(M.describe([a for a in _atts(o, "fig6.1-attractors") if a.kind != "oscillation"]) or "none"),
          basis="the equilibrium set (4.38) is not empty for L < L_c"),
    Check("Figure 6.2", "r = 1.01: one limit cycle", "yes", _one_cycle, expect=True),
    Check("Figure 6.2", "r = 1.01: the cycle crosses e = 0 (invariance lost, the two cycles connected)", "yes",
          _crosses, expect=True),
    Check("Figure 6.2", "its projection spans both r = 1 cycles (max|x1| at least theirs)", "yes", _covers,
          expect=True, quick_why="it is compared with the one-b cycles of the reduced sweep: " + QUICK_ONE_B),
    Check("Figure 6.3", "virtual experiment L = 10: persistent oscillation like the r = 1.01 cycle", "yes",
          _fig63, expect=True, basis="sampled loop at r = 1.01: the measured y keeps moving; its max|y| within 15 % "
          "of the continuous r = 1.01 cycle's max|x1| (figure 6.2)"),
    Check("Figure 6.3", "the estimate xh is jagged, more so as L grows (L = 10, 35, 100; r = 1.01)", "yes",
          _rough, expect=True, basis="rms of the second differences of xh_k over the tail (the sample-to-sample "
          "jaggedness; one count changes xh by about L q), against the same loop without quantization"),
    Check("Figure 6.4", "virtual experiment L = 35: the sampled loop oscillates (r = 1.01 and 1.05)", "yes",
          lambda o: _oscillates(o, "fig6.4", (1.01, 1.05)), expect=True),
    Check("Figure 6.4", "L = 35: the measurement is closer to r = 1.05 than to r = 1.01", "yes", _l35_shift,
          basis="the virtual plant has no friction-model error beyond r, so it cannot shift; it shows that sampling "
                "and quantization do not cause the shift the thesis needed (the setup's friction does)"),
    Check("Figure 6.5", "L = 100 > L_c, r = 1 (exact friction model): the sampled, quantized loop oscillates",
          "yes (measured: 'still exhibits persistent oscillatory behaviour')", _exact100, expect=True, why=WHY_EXACT),
    Check("Figure 6.5", "L = 100, r = 1.01 and 1.05: persistent oscillation, asymmetric about x1 = 0", "yes",
          _asym100, expect=True, basis="y keeps moving; |max y + min y| > 10 % of max|y|"),
    Check("Figure 6.6", "virtual experiment L = 95, r = 0.8: rests in the equilibrium set, on the line (5.9)", "yes",
          lambda o: _rest_on_line(o, "fig6.6"), expect=True,
          basis="8 initial states; in (5.8)-(5.10) within one count, measured y on (5.9) within 2 counts"),
    Check("Figure 6.7", "virtual experiment r = 0: steady-state error much larger than for r = 0.8", "yes",
          _r0_larger, expect=True, basis="largest |x1| at rest over the 8 initial states, more than twice"),
    Check("Figure 6.7", "r = 0: the states rest in the equilibrium set, on the line (5.9)", "yes (figure 6.7)",
          lambda o: _rest_on_line(o, "fig6.7"), expect=True),
    Check("Figure 6.8", "virtual bifurcation diagram: the steady-state error decreases as r rises to the onset", "yes",
          _err_decreases, expect=True, basis="the equilibrium set's bound falls with r and the largest rest |x1| "
          "with it (random initial states do not reach the bound)"),
    Check("Figure 6.8", "persistent oscillation is born (at r just above 1 here), then its amplitude grows with r",
          "yes", _onset, expect=True, basis="sweep with sampling on; the onset r > 1 (exact model)"),
)


def _x0(s):
    return "[" + ", ".join(f"{v:g}" for v in s.cfg.simulation.x0) + "]"


def _fig61(o, path):
    sims = o.sims("fig6.1") + o.sims("fig6.1-one-b")
    labels = [f"Table 2.1, x0 = {_x0(s)}" for s in o.sims("fig6.1")] + [f"one b, x0 = {_x0(s)}"
                                                                         for s in o.sims("fig6.1-one-b")]
    after = 60.0 if float(np.asarray(sims[0].t)[-1]) > 100 else None
    figures.phase_overlay(sims, labels, path, "Figure 6.1 (bottom): projections on x2 = 0, L = 10, r = 1", after=after)


def _fig62(o, path):
    sims = [o.sim("fig6.2")] + o.sims("fig6.1-one-b")
    labels = ["r = 1.01"] + [f"r = 1 (one b), x0 = {_x0(s)}" for s in sims[1:]]
    after = 60.0 if float(np.asarray(sims[0].t)[-1]) > 100 else None
    figures.phase_overlay(sims, labels, path, "Figure 6.2 (left): the r = 1.01 cycle and the r = 1 cycles", after=after)


def _projection(o, path, pairs, title):
    curves = []
    for name, i in pairs:
        r = _r(o, name, i)
        if o.cfg(name, i).sampling is not None:
            s, smp = o.sim(name, i), o.samples(name, i)["data"]
            m = measured(s.t, s.x, s.layout, smp)
            curves.append((m.y, m.xh, f"virtual experiment, r = {r:g} (sampled, quantized)", False))
        else:
            s = o.sim(name, i)
            m = measured(s.t, s.x, s.layout)
            curves.append((m.y, m.xh, f"continuous (5.7), r = {r:g}", True))
    figures.projection(curves, path, title)


def _fig63p(o, path):
    _projection(o, path, [("fig6.3", 0), ("fig6.2", 0)], "Figure 6.3 (right), virtual: L = 10")


def _fig64p(o, path):
    _projection(o, path, [("fig6.4", _index(o, "fig6.4", 1.01)), ("fig6.4", _index(o, "fig6.4", 1.05)),
                          ("fig6.4-continuous", 0), ("fig6.4-continuous", 1)], "Figure 6.4 (right), virtual: L = 35")


def _fig65p(o, path):
    _projection(o, path, [("fig6.5", i) for i in range(len(o.paths("fig6.5")))]
                + [("fig6.5-continuous", 0), ("fig6.5-continuous", 1)], "Figure 6.5 (right), virtual: L = 100")


def _fig6x(o, path, name, title):
    sims = o.sims(name)
    figures.phase_overlay(sims, [f"x0 = {_x0(s)}" for s in sims], path, title,
                          eq_set=equilibria.equilibrium_set(sims[0].cfg), zoom=0.1)


FIGURES = (
    Figure("fig6.3-projection", "Figure 6.3 (right)", "virtual experiment (sampled, quantized) against the "
           "continuous r = 1.01 cycle, projection on x2 = 0 (as fricobs plot --kind projection)", _fig63p),
    Figure("fig6.4-projection", "Figure 6.4 (right)", "L = 35: sampled runs at r = 1.01, 1.05 against the continuous "
           "cycles", _fig64p),
    Figure("fig6.5-projection", "Figure 6.5 (right)", "L = 100: sampled runs at r = 1, 1.01, 1.05 against the "
           "continuous cycles", _fig65p),
    Figure("fig6.6-overlay", "Figure 6.6", "sampled loop, L = 95, r = 0.8, eight initial states on x2 = 0, with the "
           "equilibrium set on the line (5.9)",
           lambda o, p: _fig6x(o, p, "fig6.6", "Figure 6.6 (virtual): r = 0.8, L = 95")),
    Figure("fig6.7-overlay", "Figure 6.7", "as figure 6.6 with r = 0 (no compensation)",
           lambda o, p: _fig6x(o, p, "fig6.7", "Figure 6.7 (virtual): r = 0, L = 95")),
    Figure("fig6.1-overlay", "Figure 6.1 (bottom)", "projection on x2 = 0 (t >= 60 s) of the solutions from both "
           "initial states, with Table 2.1's two viscous coefficients and with one", _fig61),
    Figure("fig6.2-overlay", "Figure 6.2 (left)", "the r = 1.01 cycle against the two r = 1 cycles on x2 = 0", _fig62),
)

CHAPTER = Chapter(6, "Experimental results (virtual counterparts)", RUNS, CHECKS, FIGURES,
                  intro="Figures 6.1 and 6.2 are simulations of (5.7) with the asymmetric friction of Table 2.1; "
                        "figures 6.3-6.8 are measurements, compared here with their virtual counterparts: the "
                        "sampled-data loop (1 kHz, zoh observer, the encoder's 3.835e-5 rad; configs/thesis/"
                        "fig6.3-6.8.yaml) against the continuous loop (5.7).")
