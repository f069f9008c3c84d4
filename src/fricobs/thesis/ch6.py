"""Chapter 6: experimental results (figures 6.1, 6.2 simulated; the virtual experiments 6.3-6.8 pending)."""

from __future__ import annotations

import numpy as np

from . import figures
from . import measures as M
from .checks import Chapter, Check, Figure, Run, Value

SAMPLING = "needs sampling: (the sampled-data engine, DESIGN.md section 7)"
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


CHECKS = (
    Check("Figure 6.1", "L = 10, r = 1, asymmetric friction: distinct limit cycles (24 random initial states)",
          "2 ('two coexisting limit cycles')", lambda o: _count(o, "fig6.1-attractors"), expect=2, why=_why_two,
          basis="fricobs sweep; cycles grouped by the side of e, max|x1| and period within 2 %"),
    Check("Figure 6.1", "the same with exact stick/slip (treatment: event)", "2",
          lambda o: _count(o, "fig6.1-attractors-event"), expect=2, why=_why_event),
    Check("Figure 6.1", "one viscous coefficient (b+- = 0.0809): distinct limit cycles", "2",
          lambda o: _count(o, "fig6.1-attractors-one-b"), expect=2),
    Check("Figure 6.1", "the cycles exist each on its own side of e = 0 (one b)", "yes", _two_sides, expect=True),
    Check("Figure 6.1", "the two cycles are no longer symmetrical (one b)", "yes", _asym, expect=True),
    Check("Figure 6.1", "steady states besides the cycles (L = 10 < L_c)", "not mentioned",
          lambda o: Value(M.describe([a for a in _atts(o, "fig6.1-attractors") if a.kind != "oscillation"]) or "none"),
          basis="the equilibrium set (4.38) is not empty for L < L_c"),
    Check("Figure 6.2", "r = 1.01: one limit cycle", "yes", _one_cycle, expect=True),
    Check("Figure 6.2", "r = 1.01: the cycle crosses e = 0 (invariance lost, the two cycles connected)", "yes",
          _crosses, expect=True),
    Check("Figure 6.2", "its projection spans both r = 1 cycles (max|x1| at least theirs)", "yes", _covers,
          expect=True),
    Check("Figure 6.3", "virtual experiment L = 10: persistent oscillation like the r = 1.01 cycle", "yes",
          pending=SAMPLING),
    Check("Figure 6.4", "virtual experiment L = 35: oscillation, closer to r = 1.05 than to r = 1.01", "yes",
          pending=SAMPLING),
    Check("Figure 6.5", "virtual experiment L = 100 > L_c: still oscillates (noisy), asymmetric about x1 = 0", "yes",
          pending=SAMPLING),
    Check("Figure 6.6", "virtual experiment L = 95, r = 0.8: rests in the equilibrium set, on the line (5.9)", "yes",
          pending=SAMPLING),
    Check("Figure 6.7", "virtual experiment r = 0: steady-state error much larger than for r = 0.8", "yes",
          pending=SAMPLING),
    Check("Figure 6.8", "virtual bifurcation diagram: error decreases with r until oscillation is born, then the "
          "amplitude grows", "yes", pending=SAMPLING),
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


FIGURES = (
    Figure("fig6.1-overlay", "Figure 6.1 (bottom)", "projection on x2 = 0 (t >= 60 s) of the solutions from both "
           "initial states, with Table 2.1's two viscous coefficients and with one", _fig61),
    Figure("fig6.2-overlay", "Figure 6.2 (left)", "the r = 1.01 cycle against the two r = 1 cycles on x2 = 0", _fig62),
)

CHAPTER = Chapter(6, "Experimental results (virtual counterparts)", RUNS, CHECKS, FIGURES,
                  intro="Figures 6.1 and 6.2 are simulations of (5.7) with the asymmetric friction of Table 2.1; "
                        "figures 6.3-6.8 are measurements, whose virtual counterparts (the sampled-data loop with the "
                        "encoder's resolution, configs/thesis/fig6.3-6.8.yaml) wait for the sampling engine.")
