"""Chapter 4: the non-smooth case (Table 4.1, figures 4.5, 4.7-4.14, the coexisting cycles of figure 4.7)."""

from __future__ import annotations

import json

import numpy as np

from ..analysis import equilibria
from . import figures
from . import measures as M
from .checks import Chapter, Check, Figure, Run, Value

EVENT = ("friction.treatment=event", "friction.eta=null")
SMOOTH = ("friction.model=smooth", "friction.treatment=null", "friction.eta=null", "friction.eps=1e6")
ESTIMATE = ("simulation.coordinates=estimate",)
ONE_B = ("friction.positive.b=0.0809", "friction.negative.b=0.0809")
ASYM_L = [20, 55, 55.2, 75, 94.3, 94.5, 95, 96, 100]
QUICK_SIM = ("simulation.t_end=60", "sweep.tail=30")
QUICK_SWEEP = ("sweep.initial_conditions.random.n=3", "simulation.t_end=60", "sweep.tail=30")

RUNS = (
    Run("table4.1", "table4.1.yaml", "analysis"),
    Run("fig4.5", "fig4.5.yaml", "lyapunov", options={"L": [5, 20, 35, 50, 65, 72.9, 73, 74]},
        figures=(("lyapunov", "Figure 4.5 (top)"),), caption="regions where dV/dt > 0, non-smooth, symmetric"),
    Run("fig4.5-asymmetric", "fig4.5-asymmetric.yaml", "lyapunov", options={"L": ASYM_L},
        figures=(("lyapunov", "Figure 4.5 (bottom)"),), caption="regions where dV/dt > 0, non-smooth, asymmetric"),
    Run("fig4.5-asymmetric-one-b", "fig4.5-asymmetric.yaml", "lyapunov", sets=ONE_B, options={"L": ASYM_L},
        caption="as figure 4.5 (bottom) with one viscous coefficient b+ = b- = 0.0809"),
    Run("fig4.7", "fig4.7.yaml", "simulate", quick=QUICK_SIM,
        figures=(("states", "Figure 4.7"), ("friction", "Figure 4.8")), caption="switch model, L = 35"),
    Run("fig4.7-event", "fig4.7.yaml", "simulate", sets=EVENT, quick=QUICK_SIM, figures=(("states", "Figure 4.7"),),
        caption="exact stick/slip (treatment: event), L = 35"),
    Run("fig4.7-estimate", "fig4.7.yaml", "simulate", sets=ESTIMATE, quick=QUICK_SIM,
        caption="switch model, L = 35, the thesis's coordinates [x1, x2, xh]"),
    Run("fig4.7-attractors", "fig4.7-attractors.yaml", "sweep", quick=QUICK_SWEEP,
        figures=(("coexistence", "Figure 4.7, attractors"),)),
    Run("fig4.7-attractors-event", "fig4.7-attractors.yaml", "sweep", sets=EVENT, quick=QUICK_SWEEP,
        figures=(("coexistence", "Figure 4.7, attractors (exact stick/slip)"),)),
    Run("fig4.7-attractors-smooth", "fig4.7-attractors.yaml", "sweep", sets=SMOOTH,
        quick=("sweep.initial_conditions.random.n=2", "simulation.t_end=20", "sweep.tail=10"),
        figures=(("coexistence", "Figure 4.10, attractors of the smooth model"),)),
    Run("fig3.6-smooth", "fig3.8.yaml", "simulate", quick=("simulation.t_end=15",),
        caption="smooth, eps = 1e6, L = 35 in the thesis's coordinates (figure 3.6's solution)"),
    Run("fig4.11", "fig4.11.yaml", "simulate", quick=("simulation.t_end=60",),
        figures=(("states", "Figure 4.11"), ("friction", "Figure 4.12")), caption="switch model, L = 37"),
    Run("fig4.11-estimate", "fig4.11.yaml", "simulate", sets=ESTIMATE, quick=("simulation.t_end=60",),
        figures=(("states", "Figures 4.11 and 4.12, thesis's coordinates"),),
        caption="switch model, L = 37, the thesis's coordinates [x1, x2, xh]"),
    Run("fig4.13", "fig4.13.yaml", "simulate", figures=(("states", "Figure 4.13"), ("torque", "Figure 4.14")),
        caption="switch model, L = 74"),
)


def _table41(o, positive: bool):
    X2, XH, D = M.friction_difference(o.cfg("table4.1"))
    Fc = o.cfg("table4.1").friction.Fc
    if positive:
        worst = float(np.max(D[(X2 > 0) & (XH < 0)]))
        return Value(bool(worst <= -2 * Fc), detail=f"largest value {worst:.6g} Nm, -2 Fc = {-2 * Fc:.6g} Nm")
    worst = float(np.min(D[(X2 < 0) & (XH > 0)]))
    return Value(bool(worst >= 2 * Fc), detail=f"smallest value {worst:.6g} Nm, 2 Fc = {2 * Fc:.6g} Nm")


def _regions(o, name):
    g = o.group(name, "regions")
    frac = g["attrs"]["positive_fraction"]
    frac = json.loads(frac) if isinstance(frac, str) else list(frac)
    return dict(zip(map(float, g["data"]["L"]), map(float, frac), strict=True)), g["attrs"]


def _empty_from(o, name):
    frac, attrs = _regions(o, name)
    value = attrs["L_empty_grid"]
    value = float(value) if value not in ("", None) else float("nan")
    return Value(value, shown=f"{value:g}" if value == value else "none of the listed L",
                 detail="share of grid points with dV/dt > 0: " +
                 ", ".join(f"L={k:g}: {100 * v:.2g}%" for k, v in frac.items()))


def _off_axes(o, name):
    """Smallest listed L whose regions dV/dt > 0 vanish away from the axes x2 = 0, xh = 0 (and the count on them)."""
    g = o.group(name, "regions")["data"]
    X2, XH = np.meshgrid(g["x2"], g["xh"])
    off = (X2 != 0) & (XH != 0)
    first = next((float(L) for L, v in zip(g["L"], g["vdot"], strict=True) if not np.any((v > 0) & off)), float("nan"))
    on_axis = int(np.count_nonzero((g["vdot"][-1] > 0) & ~off))
    return first, on_axis, float(g["L"][-1])


def _why_asym_b(o):
    one = _off_axes(o, "fig4.5-asymmetric-one-b")[0]
    return ("Table 2.1's viscous coefficients differ (b+ = 0.0828, b- = 0.0790) while the linear observer has one b "
            "(the mean 0.0809), so dV/dt holds the extra term (b_obs - b+-) x2 e / J: small regions near the origin "
            "(0 < x2 < xh < 1e-4 rad/s) survive just above L_c+ = 94.44 and are gone by 96. Evidence: with one viscous "
            "coefficient b+- = 0.0809 (same config, --set friction.positive.b / negative.b) they vanish from "
            f"L = {one:g}, as the thesis states (its L_c+ itself needs the mean b, see chapter 2)")


def _why_asym(o):
    first, on_axis, L = _off_axes(o, "fig4.5-asymmetric")
    return ("the same cause as the previous row: with the stick friction's worst case at the static level of the "
            "direction of u (-sgn(e) Fs of the side opposite to e; an earlier fricobs took the side of e and left "
            "0.061 Nm of spurious repulsion on x2 = 0 for every L, fixed in analysis/lyapunov.py) the regions on the "
            f"axes vanish together with the off-axis ones (from L = {first:g} here): the plant's two viscous "
            "coefficients against the observer's mean b keep thin regions just above L_c+ = 94.44")


def _oscillating(sim):
    st = sim.steady
    return st.classification in M.OSCILLATING and st.x1_max_abs > 1e-3


def _both(o, name, test, show):
    sims = o.sims(name)
    return Value(all(test(s) for s in sims), detail="; ".join(show(s) for s in sims))


def _x0(s):
    return "[" + ", ".join(f"{v:g}" for v in s.cfg.simulation.x0) + "]"


def _state(s):
    st = s.steady
    return f"x0 = {_x0(s)}: {st.classification}, max|x1| = {st.x1_max_abs:.3g} rad"


def _returns(s):
    r = M.returns(s.t, s.x, after=60.0 if s.t[-1] > 100 else s.t[-1] / 2, layout=s.layout)
    return r


def _osc_count(o, name):
    atts = o.attractors(name)
    return Value(len(M.oscillations(atts)), detail=M.describe(atts))


def _why_event(o):
    s = o.sim("fig4.7-event")
    zero = np.nonzero(s.e == 0.0)[0]
    t0 = f"{s.t[zero[0]]:.4g} s" if zero.size else "never"
    return ("exact stick/slip: leaving a stick phase as xh crosses 0 puts e at exactly 0 (rule (4.2)), and e = 0 is "
            f"invariant for r = 1 (here e = 0 exactly from t = {t0} on), so the motion is the linear part's and "
            "decays. "
            "The thesis's band model (4.50)/(4.52) leaves an O(eta) error in the band that the Stribeck region "
            "(L = 35 < L_c) amplifies into the oscillation: the cycles belong to the band model, not to (4.1)-(4.2)")


def _why_411(o):
    s = o.sim("fig4.11-estimate")
    return ("x_b(0) = [0.2, 0, 0] has e = 0 exactly, and fricobs integrates e itself (error coordinates), in which "
            "e = 0 stays 0: the motion is the linear part's and decays to the origin. In the thesis's coordinates "
            f"[x1, x2, xh] (same config, coordinates: estimate) rounding seeds e: the solution oscillates "
            f"({s.steady.classification}, max|x1| = {s.steady.x1_max_abs:.3g}) and e changes sign "
            f"{M.sign_changes(s.e)} times, i.e. it switches between the two cycles: the switching is driven by "
            "rounding errors, as the thesis suspects")


CHECKS = (
    Check("Table 4.1", "x2 > 0 > xh: compensation - friction <= -2 Fc", "<= -2 Fc", lambda o: _table41(o, True),
          expect=True, basis="every point of a 241 x 241 grid in [-0.3, 0.3]^2 rad/s"),
    Check("Table 4.1", "x2 < 0 < xh: compensation - friction >= 2 Fc", ">= 2 Fc", lambda o: _table41(o, False),
          expect=True, basis="same grid"),
    Check("Figure 4.5", "symmetric: smallest L without a region dV/dt > 0 [1/s]", "73 (L_c = 73 is necessary)",
          lambda o: _empty_from(o, "fig4.5"), expect=73.0, tol=0.05,
          basis="listed L 72.9, 73, 74; L_c = 72.994 lies between the first two"),
    Check("Figure 4.5", "asymmetric: smallest L without a region dV/dt > 0 off the axes x2, xh != 0 [1/s]",
          "L_c = max(L_c+, L_c-) = 94.4", lambda o: _off_axes(o, "fig4.5-asymmetric")[0], expect=94.4, tol=0.11,
          basis="listed L 94.3, 94.5: L_c = 94.44 lies between them", why=_why_asym_b),
    Check("Figure 4.5", "asymmetric, with the worst cases on the axes (case III): smallest L without a region [1/s]",
          "L_c = 94.4", lambda o: _empty_from(o, "fig4.5-asymmetric"), expect=94.4, tol=0.11,
          basis="fricobs lyapunov-regions, L_empty_grid", why=_why_asym),
    Check("Section 4.4", "L = 74 > L_c: the equilibrium set (4.38) is only the origin", "yes (empty extra set)",
          lambda o: equilibria.equilibrium_set(o.cfg("fig4.13")).empty, expect=True),
    Check("Section 4.4", "L = 35 < L_c: extra equilibria (4.38)", "'could be an empty or a non-empty set'",
          lambda o: Value(not equilibria.equilibrium_set(o.cfg("fig4.7")).empty,
                          detail="x1 in [{:.4g}, {:.4g}] rad".format(equilibria.equilibrium_set(o.cfg("fig4.7")).x1_min,
                                                                    equilibria.equilibrium_set(o.cfg("fig4.7")).x1_max)),
          basis="fricobs equilibrium-set: a set around the origin exists (and attracts, see the attractors)"),
    Check("Figure 4.7", "L = 35, switch model: persistent oscillation from both initial states", "yes",
          lambda o: _both(o, "fig4.7", _oscillating, _state), expect=True,
          basis="classification over t > 60 s: periodic or unresolved with max|x1| > 1e-3"),
    Check("Figure 4.8", "the zero observer error set is not crossed (sign of e constant)", "yes",
          lambda o: _both(o, "fig4.7", lambda s: M.sign_changes(s.e) == 0,
                          lambda s: f"{M.sign_changes(s.e)} sign changes"), expect=True),
    Check("Figure 4.8", "e comes very close to machine accuracy", "yes",
          lambda o: _both(o, "fig4.7", lambda s: M.min_log10(s.log10_abs_e) < -14,
                          lambda s: f"min |e| = 10^{M.min_log10(s.log10_abs_e):.3g}"), expect=True,
          basis="min |e| below 1e-14"),
    Check("Figure 4.10", "the two solutions lie on opposite sides of e = 0", "yes (figure 6.1: 'own side')",
          lambda o: Value(len({M.side(s.e, s.t, 60.0) for s in o.sims("fig4.7")}) == 2,
                          detail=", ".join(M.side(s.e, s.t, 60.0) for s in o.sims("fig4.7"))), expect=True),
    Check("Figure 4.9", "periodic (Poincare returns on x2 = 0 repeat within 1e-3, up to 12 loops)",
          "not confirmed: 'multiple different encirclements'",
          lambda o: _both(o, "fig4.7", lambda s: _returns(s).loops is not None,
                          lambda s: f"{_returns(s).crossings} returns, return times "
                                    f"{', '.join(map(str, _returns(s).return_times[:6]))} s, best k-loop spread "
                                    f"{_returns(s).spread:.2g} of a return"), expect=False,
          basis="periodic with k loops needs the k-step return times equal within 1e-3 of a return time"),
    Check("Figure 4.7", "distinct oscillating attractors (24 random initial states, switch model)",
          "2 ('two coexisting limit cycles')", lambda o: _osc_count(o, "fig4.7-attractors"), expect=2,
          basis="fricobs sweep; cycles grouped by the side of e, max|x1| and period within 2 %",
          quick_why="3 random initial states over 60 s (the full sweep: 24 over 150 s) need not reach both "
                    "mirror-image cycles, one on each side of e = 0"),
    Check("Figure 4.7", "what else attracts at L = 35 (switch model)", "not mentioned",
          lambda o: Value(any(a.kind != "oscillation" for a in o.attractors("fig4.7-attractors")),
                          detail=M.describe([a for a in o.attractors("fig4.7-attractors")
                                             if a.kind != "oscillation"])),
          basis="initial states that stick in the equilibrium set (4.38), non-empty for L < L_c"),
    Check("Figure 4.7", "exact stick/slip (treatment: event): persistent oscillation", "yes (the band model's result)",
          lambda o: _both(o, "fig4.7-event", _oscillating, _state), expect=True, why=_why_event),
    Check("Figure 4.7", "distinct oscillating attractors, exact stick/slip (24 random states)", "2",
          lambda o: _osc_count(o, "fig4.7-attractors-event"), expect=2, why=_why_event),
    Check("Figure 4.10", "smooth model (eps = 1e6, L = 35): do the two cycles exist there too?",
          "'it could be that the two limit cycles also exist for the smooth system'",
          lambda o: _osc_count(o, "fig4.7-attractors-smooth"),
          basis="number of oscillating attractors of the smooth model from random states (exact e)"),
    Check("Figure 4.11", "L = 37 from [0.2, 0, 0]: persistent oscillation, switching between the two cycles", "yes",
          lambda o: Value(_oscillating(o.sim("fig4.11")), detail=_state(o.sim("fig4.11"))), expect=True, why=_why_411),
    Check("Figure 4.11", "the same in the thesis's coordinates [x1, x2, xh]: switches (e changes sign)", "yes",
          lambda o: Value(_oscillating(o.sim("fig4.11-estimate")) and M.sign_changes(o.sim("fig4.11-estimate").e) > 0,
                          detail=f"{M.sign_changes(o.sim('fig4.11-estimate').e)} sign changes of e; "
                                 + _state(o.sim("fig4.11-estimate"))), expect=True),
    Check("Figure 4.12", "min |e| smaller for L = 37 than for L = 35 (thesis's coordinates)", "yes",
          lambda o: Value(bool(M.min_log10(o.sim("fig4.11-estimate").log10_abs_e)
                               < min(M.min_log10(s.log10_abs_e) for s in o.sims("fig4.7-estimate"))),
                          detail=f"10^{M.min_log10(o.sim('fig4.11-estimate').log10_abs_e):.3g} against "
                                 f"10^{min(M.min_log10(s.log10_abs_e) for s in o.sims('fig4.7-estimate')):.3g}"),
          expect=True),
    Check("Figure 4.13", "L = 74 > L_c: the solution tends to the origin", "yes",
          lambda o: Value(o.sim("fig4.13").steady.classification == "rest_origin", detail=_state(o.sim("fig4.13"))),
          expect=True),
    Check("Figure 4.14", "the input torque u chatters once the solution is at the tolerance level", "yes",
          lambda o: Value(M.sign_changes(o.sim("fig4.13").u, o.sim("fig4.13").t, 5.0) > 2,
                          detail=f"u changes sign {M.sign_changes(o.sim('fig4.13').u, o.sim('fig4.13').t, 5.0)} times "
                                 "for t > 5 s, between about +-Fs (compensation Fs sgn(uc) at xh = 0)"),
          expect=True),
)


def _fig49(o, path):
    sims = o.sims("fig4.7")
    figures.phase_overlay(sims, [f"x0 = {_x0(s)}" for s in sims], path, "Figure 4.9: the two solutions of figure 4.7, "
                          "t >= 60 s", after=60.0 if sims[0].t[-1] > 100 else None, zoom=0.01)


def _fig410(o, path):
    sims = o.sims("fig4.7") + [o.sim("fig3.6-smooth")]
    labels = [f"non-smooth, x0 = {_x0(s)}" for s in sims[:-1]] + ["smooth (figure 3.6), thesis's coordinates"]
    figures.phase_overlay(sims, labels, path, "Figure 4.10: the non-smooth cycles and the smooth solution", zoom=0.01)


FIGURES = (
    Figure("fig4.9-overlay", "Figure 4.9", "projection on x2 = 0 of both solutions of figure 4.7 (t >= 60 s), "
           "right: zoomed in", _fig49),
    Figure("fig4.10-overlay", "Figure 4.10", "the two non-smooth solutions and the smooth one (figure 3.6's case in "
           "the thesis's coordinates) on x2 = 0", _fig410),
)

CHAPTER = Chapter(4, "Closed-loop system analysis: non-smooth case", RUNS, CHECKS, FIGURES,
                  intro="The non-smooth model (4.1) with compensation (4.2): Table 4.1, L_c as a necessary condition "
                        "(figure 4.5), equilibria (4.38) and the simulations of figures 4.7-4.14 with the thesis's "
                        "band model (4.50)/(4.52) (treatment: switch), cross-checked with exact stick/slip (event) "
                        "and with sweeps over initial states that count the coexisting attractors.")
