"""Critical observer gain ``L_c`` (3.12)/(3.13), corrected for ``beta > 1``.

The observer error ``e = x2 - xh`` obeys (3.6)/(4.19); ``e = 0`` is globally
asymptotically stable if ``b_obs + L J + g'(v) sgn(v) > 0`` for all ``v != 0``
(3.12). From (A.1), with ``s = |v|/vs``,

    g'(v) sgn(v) = -(Fs - Fc)/vs * h(s),   h(s) = beta s^(beta-1) exp(-s^beta),

so ``L_c = (eta_beta (Fs - Fc)/vs - b_obs) / J`` with
``eta_beta = max_{s>0} h(s)``. ``h'(s) = 0`` gives ``s^beta = (beta-1)/beta``, so

    eta_beta = beta ((beta-1)/beta)^((beta-1)/beta) exp(-(beta-1)/beta),

which is 1 for ``beta = 1`` (the supremum, approached as ``s -> 0``). The
printed (3.13)/(A.4) differ from this for ``beta > 1`` (garbled); the closed
form here is checked against a numerical maximum in the tests.

For the smooth model (3.1) the condition is really ``b_obs + L J + f'(v) > 0``
with the atan factor included, whose infimum lies above ``g'(v) sgn(v)``; the
*exact* bound from ``inf f'`` is therefore below the closed form.

**A compensation that is not the friction** (``compensation.r != 1`` or a ``compensation.model``
with its own levels ``Fs_m, Fc_m, vs_m, beta_m``). With ``b = b_obs``, the error obeys

    J e' = -L J e - (F(x2) - F(xh)) - d(xh),   d(v) = f(v) - r f_m(v),

``F(v) = f(v) + b v`` the plant's friction with its viscous part. The first two terms are those of
(3.6): ``V = J e^2 / 2`` decreases through them at the rate ``(L - L_c) J e^2`` with the *plant's*
``L_c`` (the slope of the friction the link feels; for non-smooth friction the Filippov set of
``F(0)`` lies within ``[-Fs, Fs]``, and ``Fs - g(s) <= eta_beta (Fs - Fc) s / vs`` bounds it by the
same constant). The compensation's mismatch ``d`` is a bounded input, so

    V' <= -(L - L_c) J e^2 + |d| |e|   =>   |e| ultimately <= D / ((L - L_c) J),   D = sup |d|

(``e_bound``; the smooth model: with ``L_c_exact``, the rate its exact slope gives). ``e = 0`` is no
longer invariant unless ``d = 0``. A viscous coefficient of the plant's side other than ``b_obs``
adds ``(b - b_obs) xh`` to ``d``: ``e_bound_per_xh = max |b - b_obs| / ((L - L_c) J)`` times ``|xh|``.

Rest states with ``e != 0`` (non-smooth friction: the link stuck, ``x2 = 0``, ``xh = s sigma`` with
``s > 0`` on side ``sigma``): ``xh' = 0`` gives ``uc = (L J + b_obs) xh``, so the torque
``(L J + b_obs) s + r g_m(s)`` (both terms of the sign of ``xh``) must not exceed the plant's static
level ``Fs`` (5.8). They exist

* for every ``L`` when ``r Fs_m < Fs`` (small ``s``): the compensation's static level under the
  plant's leaves the equilibrium set of chapter 5 whatever the observer; ``L_c_rest`` is ``None``;
* otherwise exactly when ``L <= L_c_rest = (sup_s (Fs - r g_m(s)) / s - b_obs) / J``. For
  ``r Fs_m = Fs`` and ``beta_m = 1`` the supremum is the limit ``s -> 0``, ``r (Fs_m - Fc_m) / vs_m``:
  the bound (3.13) with the compensation's own slope; for the thesis's exact compensation it is
  (3.13) itself. Over-compensation (``r Fs_m > Fs``) lowers it.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from .. import params as P

# scipy.optimize and the compiled friction model are imported where the smooth model's exact bound
# needs them: the non-smooth bound is closed-form, and a warm `fricobs critical-gain` then starts
# without numba or scipy (about 0.5 s of its 1 s)


def eta_beta(beta: float) -> float:
    """``max_{s>0} beta s^(beta-1) exp(-s^beta)`` in closed form, ``beta >= 1``."""
    if beta < 1.0:
        raise ValueError("eta_beta needs beta >= 1")
    q = (beta - 1.0) / beta
    return beta * q**q * math.exp(-q)  # 0**0 == 1 for beta = 1


def eta_beta_numeric(beta: float) -> float:
    """The same maximum found numerically (an independent check)."""
    from scipy.optimize import minimize_scalar

    def neg_h(log_s):
        s = math.exp(log_s)
        return -beta * s ** (beta - 1.0) * math.exp(-(s**beta))

    grid = np.linspace(-30.0, 3.0, 3301)
    values = np.array([neg_h(x) for x in grid])
    i = int(np.argmin(values))
    if i == 0:  # supremum at s -> 0 (beta = 1)
        return -values[0]
    res = minimize_scalar(neg_h, bounds=(grid[max(i - 1, 0)], grid[min(i + 1, len(grid) - 1)]), method="bounded",
                          options={"xatol": 1e-12})
    return -min(res.fun, values[i])


def critical_gain_side(Fs: float, Fc: float, vs: float, beta: float, J: float, b_obs: float) -> float:
    """``L_c = (eta_beta (Fs - Fc)/vs - b_obs)/J`` (3.13) for one parameter set, 1/s."""
    return (eta_beta(beta) * (Fs - Fc) / vs - b_obs) / J


def smooth_slope_infimum(p: np.ndarray, positive: bool) -> tuple[float, float]:
    """``(inf f'(v), argmin v)`` of the smooth model (3.1) over one sign of ``v``."""
    from ..model import friction as fr

    sign = 1.0 if positive else -1.0
    off = P.POS if positive else P.NEG
    eps, vs = p[P.EPS], p[off + P.VS]

    def falling(v):  # -f'(v) at the speeds v (an array, or one speed)
        return -np.vectorize(lambda s: fr.smooth_slope(sign * s, p), otypes=[float])(v)

    top, at = _sup(falling, 1e-3 / eps, 100.0 * vs)
    return -top, sign * at


def stribeck(s, Fs: float, Fc: float, vs: float, beta: float):
    """``g(s) = Fc + (Fs - Fc) exp(-(s / vs)^beta)`` (2.2), ``s >= 0``: :func:`fricobs.model.friction.stribeck_curve`,
    written here again so that the closed-form bounds load without the compiled model (numba)."""
    return Fc + (Fs - Fc) * np.exp(-((np.asarray(s, float) / vs) ** beta))


def _sup(fun, lo: float, hi: float, n: int = 4001) -> tuple[float, float]:
    """``(max, argmax)`` of ``fun(exp(x))`` over ``x`` in ``[log lo, log hi]``: a dense grid refined by a bounded
    search around its best point."""
    from scipy.optimize import minimize_scalar

    grid = np.linspace(math.log(lo), math.log(hi), n)
    values = fun(np.exp(grid))
    i = int(np.argmax(values))
    a, b = grid[max(i - 1, 0)], grid[min(i + 1, n - 1)]
    res = minimize_scalar(lambda x: -float(fun(np.exp(x))), bounds=(a, b), method="bounded",
                          options={"xatol": 1e-12})
    if -res.fun > values[i]:
        return float(-res.fun), float(math.exp(res.x))
    return float(values[i]), float(math.exp(grid[i]))


STATIC_TOL = 1e-12
"""Relative tolerance of ``r Fs_m`` against ``Fs``: equal levels (the thesis's exact compensation, ``r = 1``) up to
rounding count as equal, so ``L_c_rest`` is (3.13) there rather than "every L"."""


def rest_gain_side(plant, model, r: float, J: float, b_obs: float) -> tuple[float | None, float | None]:
    """``(L_c_rest, s*)`` of one side (the module notes): rest states with ``e != 0`` exist exactly when
    ``L <= L_c_rest``; ``(None, None)`` when they exist for every ``L`` (``r Fs_m < Fs``). ``s*`` is the
    ``|xh|`` of the supremum (``0.0`` when it is the limit ``s -> 0``)."""
    Fs, Fsm, Fcm, vsm, betam = plant.Fs, model.Fs, model.Fc, model.vs, model.beta
    delta = Fs - r * Fsm
    if delta > STATIC_TOL * Fs:
        return None, None
    delta = min(delta, 0.0)
    lo, hi = 1e-14 * vsm, 1e4 * max(vsm, plant.vs)

    def phi(s):  # (Fs - r g_m(s)) / s, the fall of the Stribeck curve written without cancellation
        return (delta + r * (Fsm - Fcm) * -np.expm1(-((s / vsm) ** betam))) / s

    sup, s_star = _sup(phi, lo, hi)
    if delta == 0.0 and betam == 1.0:  # the supremum is the limit s -> 0: the compensation's slope
        limit = r * (Fsm - Fcm) / vsm
        if limit >= sup:
            sup, s_star = limit, 0.0
    return (sup - b_obs) / J, s_star


def mismatch_torque(plant, model, r: float, eps: float | None = None) -> float:
    """``D = sup_v |f(v) - r f_m(v)|`` over one side, Nm: the Stribeck curves' difference (with the atan factor
    ``(2/pi) atan(eps v)`` of the smooth model when ``eps`` is given), its limits ``v -> 0`` and ``v -> inf``
    included."""
    def d(s):
        diff = np.abs(stribeck(s, plant.Fs, plant.Fc, plant.vs, plant.beta)
                      - r * stribeck(s, model.Fs, model.Fc, model.vs, model.beta))
        return diff if eps is None else diff * (2.0 / math.pi) * np.arctan(eps * s)

    lo, hi = 1e-14 * min(plant.vs, model.vs), 1e4 * max(plant.vs, model.vs)
    sup = _sup(d, lo, hi)[0]
    ends = [abs(plant.Fc - r * model.Fc)]  # v -> inf
    if eps is None:
        ends.append(abs(plant.Fs - r * model.Fs))  # v -> 0 (the smooth model's factor vanishes there)
    return max(sup, *ends)


@dataclass
class CriticalGain:
    """Result of :func:`critical_gain`; ``L_c = max(L_c_positive, L_c_negative)``."""

    model: str
    L_c: float
    L_c_positive: float
    L_c_negative: float
    eta_beta: float
    eta_beta_positive: float
    eta_beta_negative: float
    b_obs: float
    L: float
    margin: float
    observer_error_stable: bool
    verdict: str
    L_c_exact: float | None = None
    L_c_exact_positive: float | None = None
    L_c_exact_negative: float | None = None
    exact_margin: float | None = None
    observer: str = "reduced"  # full: L is the full-order observer's effective gain min(l1, l2/l1)
    l1: float | None = None
    l2: float | None = None
    bound: str = "sufficient"  # full-order observer: "necessary" (the frozen-slope bound, docs/further.md)
    # the compensation against the friction (module notes); reduced observer only
    r: float = 1.0
    compensation_model: bool = False
    mismatch_torque: float | None = None
    e_bound: float | None = None
    e_bound_per_xh: float | None = None
    L_c_rest: float | None = None
    L_c_rest_positive: float | None = None
    L_c_rest_negative: float | None = None
    rest_states_every_L: bool | None = None

    def as_dict(self) -> dict:
        return asdict(self)


def covered(cfg) -> None:
    """Refuse, with the reason, a loop the bound does not cover. The observer error's dynamics (3.6)
    do not involve the controller (the observer is fed the torque the controller computes), so integral
    action keeps the bound; a LuGre plant (its friction has a state of its own, not a function of x2) or
    an actuator lag (the plant feels ua, not the torque the observer is fed) changes them."""
    from ..errors import UserError
    from ..model.layout import blocks_of

    blocks = blocks_of(cfg)
    why = {"friction.lugre": "a LuGre plant's friction has its own state z (the bound assumes a static law f(x2))",
           "actuator.lag": "with an actuator lag the plant feels ua, not the torque the observer is fed"}
    reasons = [why[b] for b in blocks if b in why]
    if reasons:
        raise UserError(f"{cfg.source}: the critical gain (3.13) covers static friction with the reduced or the "
                        f"full-order observer (and PD or PID control); {'; '.join(reasons)}: simulate or sweep "
                        "this loop instead")


def full_order_gain(l1: float, l2: float) -> float:
    """The full-order observer's effective gain ``l2 / l1``, 1/s: the analogue of ``L`` in (3.13).

    Derivation (docs/further.md): at rest (``x2 = 0`` stuck, ``xh1``, ``xh`` constant) the observer gives
    ``xh = -l1 (x1 - xh1)`` and ``uc = (b_obs + J l2 / l1) xh``; with the compensation ``g(xh) sgn(xh)``
    (``r = 1``) the torque on the stuck link is ``u = (b_obs + J l2/l1) xh + g(xh) sgn(xh)``, below the
    static level ``Fs`` for small ``xh != 0`` exactly when ``b_obs + J l2/l1 <= (Fs - Fc)/vs`` (``beta = 1``):
    when ``l2 / l1 <= L_c``, rest states with ``e != 0`` exist arbitrarily close to the origin and ``e = 0``
    is not globally asymptotically stable. With the friction slope frozen at its steepest (any ``beta``) the
    error's characteristic polynomial ``lambda^2 + (l1 + c) lambda + l2 + l1 c`` has a root in the right
    half-plane when ``l2 / l1 < L_c`` (its constant term turns negative). The bound is necessary; that it
    is also sufficient (``l1`` free) is what ``make further`` tests by simulation."""
    return l2 / l1


def critical_gain(cfg) -> CriticalGain:
    """Critical observer gain of a config, per side and overall, with the verdict (the full-order observer:
    the bound on its effective gain :func:`full_order_gain`)."""
    covered(cfg)
    pos, neg = cfg.friction.sides()
    J = cfg.plant.J
    b_obs = cfg.observer_b()
    full = cfg.observer.full
    L = full_order_gain(cfg.observer.l1, cfg.observer.l2) if full else cfg.observer.L
    Lp = critical_gain_side(pos.Fs, pos.Fc, pos.vs, pos.beta, J, b_obs)
    Ln = critical_gain_side(neg.Fs, neg.Fc, neg.vs, neg.beta, J, b_obs)
    Lc = max(Lp, Ln)
    dominant = pos if Lp >= Ln else neg
    stable = L > Lc
    smooth = cfg.friction.model == "smooth"
    result = CriticalGain(
        model=cfg.friction.label,
        L_c=Lc,
        L_c_positive=Lp,
        L_c_negative=Ln,
        eta_beta=eta_beta(dominant.beta),
        eta_beta_positive=eta_beta(pos.beta),
        eta_beta_negative=eta_beta(neg.beta),
        b_obs=b_obs,
        L=L,
        margin=L - Lc,
        observer_error_stable=stable,
        verdict="",
    )
    if full:
        result.observer, result.l1, result.l2, result.bound = "full", cfg.observer.l1, cfg.observer.l2, "necessary"
    if smooth:
        p = P.from_config(cfg)
        ep = (-smooth_slope_infimum(p, True)[0] - b_obs) / J
        en = (-smooth_slope_infimum(p, False)[0] - b_obs) / J
        result.L_c_exact_positive, result.L_c_exact_negative = ep, en
        result.L_c_exact = max(ep, en)
        result.exact_margin = L - result.L_c_exact
        if stable:
            result.verdict = "L > L_c: e = 0 is globally asymptotically stable (sufficient condition, section 3.2)"
        elif L > result.L_c_exact:
            result.verdict = (
                "L_c_exact < L <= L_c: b_obs + L J + f'(v) > 0 still holds for every v, so e = 0 is "
                "globally asymptotically stable for this eps; the closed form (3.13) is only sufficient"
            )
        else:
            result.verdict = "L <= L_c_exact: e = 0 is not globally asymptotically stable (dV/dt > 0 somewhere)"
    elif stable:
        result.verdict = (
            "L > L_c: e = 0 is globally asymptotically stable and the origin is the unique "
            "equilibrium (necessary and sufficient for non-smooth friction, sections 4.3-4.4)"
        )
    else:
        result.verdict = (
            "L <= L_c: e = 0 is not globally asymptotically stable; an equilibrium set around the "
            "origin may exist (sections 4.3-4.4)"
        )
    if not full and cfg.compensation.adapt is None:
        _mismatch(cfg, result)
    if full:
        result.verdict = (
            f"full-order observer, effective gain l2/l1 = {L:.6g} 1/s "
            + ("above" if stable else "not above") + " L_c: "
            + ("no rest state with e != 0 near the origin (the bound is necessary; its sufficiency is "
               "tested by simulation, docs/further.md)" if stable else
               "rest states with e != 0 exist near the origin (and the error linearised at the steepest "
               "Stribeck slope grows), so e = 0 is not globally asymptotically stable")
        )
    return result


def _mismatch(cfg, result: CriticalGain) -> None:
    """The compensation against the friction (module notes): the error's ultimate bound and, for non-smooth
    friction, the rest states with ``e != 0``; the verdict says what they mean when the compensation is not
    the friction (``r != 1`` or a ``compensation.model``)."""
    pos, neg = cfg.friction.sides()
    mpos, mneg = cfg.compensation.sides(pos, neg)
    r = float(cfg.compensation.r)
    J, b_obs = cfg.plant.J, result.b_obs
    smooth = cfg.friction.model == "smooth"
    eps = cfg.friction.eps if smooth else None
    result.r, result.compensation_model = r, cfg.compensation.model is not None
    exact = r == 1.0 and not result.compensation_model  # the thesis's compensation: d = 0, closed forms only
    D = 0.0 if exact else max(mismatch_torque(pos, mpos, r, eps), mismatch_torque(neg, mneg, r, eps))
    result.mismatch_torque = D
    rate = result.L - (result.L_c_exact if smooth else result.L_c)
    if rate > 0.0:
        result.e_bound = D / (rate * J)
        result.e_bound_per_xh = max(abs(pos.b - b_obs), abs(neg.b - b_obs)) / (rate * J)
    if not smooth and exact and pos.beta == neg.beta == 1.0:  # the limit s -> 0 of (Fs - g(s)) / s: (3.13)
        result.L_c_rest_positive, result.L_c_rest_negative = result.L_c_positive, result.L_c_negative
        result.rest_states_every_L, result.L_c_rest = False, result.L_c
    elif not smooth:
        (lp, _), (ln, _) = (rest_gain_side(pl, m, r, J, b_obs) for pl, m in ((pos, mpos), (neg, mneg)))
        result.L_c_rest_positive, result.L_c_rest_negative = lp, ln
        result.rest_states_every_L = lp is None or ln is None
        if not result.rest_states_every_L:
            result.L_c_rest = max(lp, ln)
    if exact:
        return
    what = "the compensation's model" if result.compensation_model else "the friction"
    parts = [f"compensation r = {r:g} times {what}: it differs from the plant's friction by up to {D:.4g} Nm"]
    if result.e_bound is not None:
        parts.append(f"the observer error contracts (L above the plant's bound) to |e| <= {result.e_bound:.4g} rad/s"
                     + (f" + {result.e_bound_per_xh:.3g} |xh|" if result.e_bound_per_xh else "")
                     + ("; e = 0 is not invariant" if D > 0.0 else ""))
    else:
        parts.append("L is not above the plant's bound: the observer error need not stay bounded by the mismatch")
    if result.rest_states_every_L:
        sides = [name for name, v in (("positive", result.L_c_rest_positive), ("negative", result.L_c_rest_negative))
                 if v is None]
        parts.append(f"rest states with e != 0 exist for every L ({' and '.join(sides)} side: r Fs of the "
                     "compensation below the plant's Fs, an equilibrium set (5.8))")
    elif result.L_c_rest is not None:
        parts.append(f"rest states with e != 0 exist exactly when L <= L_c_rest = {result.L_c_rest:.6g} 1/s: "
                     + ("none here" if result.L > result.L_c_rest else "they exist here"))
    result.verdict = "; ".join(parts)
