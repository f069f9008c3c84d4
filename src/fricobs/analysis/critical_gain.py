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
    from scipy.optimize import minimize_scalar

    from ..model import friction as fr

    sign = 1.0 if positive else -1.0
    off = P.POS if positive else P.NEG
    eps, vs = p[P.EPS], p[off + P.VS]
    lo, hi = math.log(1e-3 / eps), math.log(100.0 * vs)
    grid = np.linspace(lo, hi, 4001)

    def slope(log_v):
        return fr.smooth_slope(sign * math.exp(log_v), p)

    values = np.array([slope(x) for x in grid])
    i = int(np.argmin(values))
    a, b = grid[max(i - 1, 0)], grid[min(i + 1, len(grid) - 1)]
    res = minimize_scalar(slope, bounds=(a, b), method="bounded", options={"xatol": 1e-12})
    if res.fun < values[i]:
        return float(res.fun), sign * math.exp(res.x)
    return float(values[i]), sign * math.exp(grid[i])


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
