"""Independent references for the tests, written from the thesis's equations with numpy and scipy only.

Nothing here imports fricobs: the oracles share no kernel, reduction or closed form with the code they
check. Parameters are the thesis's (the average friction of Table 2.1, n1 = 0.4, n2 = 0.02, J = 0.026).

* :func:`stick_slip` integrates the closed loop (4.4) with the exact non-smooth friction (4.1) and the
  compensation rule (4.2) by ``scipy.integrate.solve_ivp`` (DOP853) with events: slip phases run on the
  branch of the signs of ``x2`` and ``xh`` until one of them reaches zero; at ``x2 = 0`` the loop sticks
  while ``|u| <= Fs`` (``x2 = 0``, ``x1`` frozen, ``xh' = -b1 x1 - b4 xh``) and leaves stick when ``|u|``
  reaches ``Fs``. The switch model (4.50)/(4.52) with ``eta = 1e-9`` differs from it only inside the band.
* :func:`limit_cycle` reads the period and the amplitude of the cycle off the events of that run.
* :func:`routh_hopf` finds the Hopf value ``r_b`` as the root of the Routh-Hurwitz determinant ``a b - c``
  of the characteristic polynomial of the Jacobian (5.2), coefficients from the matrix's trace, principal
  minors and determinant (not from (5.3)-(5.6)), and the crossing frequency ``omega = sqrt(c / a)``.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

# Table 2.1 averages, the thesis's controller (chapter 3) and inertia
THESIS = dict(J=0.026, Fs=0.5429, Fc=0.3939, vs=0.0753, b=0.0809, beta=1.0, n1=0.4, n2=0.02)


def stribeck(v, Fs, Fc, vs, beta):
    """The Stribeck curve (2.2), g(v) = Fc + (Fs - Fc) exp(-(|v|/vs)^beta)."""
    return Fc + (Fs - Fc) * np.exp(-((np.abs(v) / vs) ** beta))


# ------------------------------------------------------------------ exact stick-slip loop (4.1), (4.2), (4.4)


@dataclass
class Run:
    events: list  # (t, kind, state) with kind "x2=0", "xh=0", "stick-end"
    t: np.ndarray  # the accepted steps and event points, in order
    y: np.ndarray  # [x1, x2, xh] at t


def stribeck_branch(v, s, Fs, Fc, vs, beta):
    """The Stribeck curve (2.2) without its viscous part, on the branch of sign ``s``, continued analytically
    across v = 0 for beta = 1 (so a phase's field is smooth where the integrator's stages overshoot the surface
    before the event)."""
    z = s * v / vs
    return Fc + (Fs - Fc) * (np.exp(-z) if beta == 1.0 else np.exp(-(abs(z) ** beta)))


def stick_slip(r, L, x0, t_end, rtol=1e-12, atol=1e-14, **par):
    """The loop (4.4) with exact stick and slip from ``x0 = [x1, x2, xh]`` to ``t_end``, by DOP853 per phase."""
    p = {**THESIS, **par}
    J, Fs, Fc, vs, b, beta, n1, n2 = (p[k] for k in ("J", "Fs", "Fc", "vs", "b", "beta", "n1", "n2"))
    b1, b4 = n1 / J, (L * J + b + n2) / J

    def g_branch(v, s):
        return stribeck_branch(v, s, Fs, Fc, vs, beta)

    def torque(x1, xh, sh):
        uc = -n1 * x1 - n2 * xh
        fc = Fs * np.sign(uc) if sh == 0 else sh * g_branch(xh, sh)  # (4.2)
        return uc + r * fc

    def sign_of(v):
        return 1.0 if v > 0 else (-1.0 if v < 0 else 0.0)

    t, y = 0.0, np.array(x0, float)
    s2, sh = sign_of(y[1]), sign_of(y[2])
    if sh == 0.0:  # xh leaves 0 at once in the direction of xh'
        sh = sign_of(-b1 * y[0] + L * y[1])
    stuck = s2 == 0.0 and abs(torque(y[0], y[2], sh)) <= Fs
    if s2 == 0.0 and not stuck:  # at rest but |u| > Fs: slip in the direction of u
        s2 = sign_of(torque(y[0], y[2], sh))
    ts, ys, events = [t], [y.copy()], []
    while t < t_end:
        if not stuck:
            def field(_, z, s2=s2, sh=sh):
                u = torque(z[0], z[2], sh)
                return [z[1], (u - b * z[1] - s2 * g_branch(z[1], s2)) / J, -b1 * z[0] + L * z[1] - b4 * z[2]]

            def hit_x2(_, z):
                return z[1]

            def hit_xh(_, z):
                return z[2]

            hit_x2.terminal, hit_x2.direction = True, -s2
            hit_xh.terminal, hit_xh.direction = True, -sh if sh else 0.0
            evs = [hit_x2, hit_xh] if sh else [hit_x2]
        else:
            def field(_, z, sh=sh):
                return [0.0, 0.0, -b1 * z[0] - b4 * z[2]]

            def leave_up(_, z, sh=sh):
                return torque(z[0], z[2], sh) - Fs

            def leave_down(_, z, sh=sh):
                return torque(z[0], z[2], sh) + Fs

            def hit_xh(_, z):
                return z[2]

            leave_up.terminal, leave_up.direction = True, 1.0
            leave_down.terminal, leave_down.direction = True, -1.0
            hit_xh.terminal, hit_xh.direction = True, -sh if sh else 0.0
            evs = [leave_up, leave_down, hit_xh] if sh else [leave_up, leave_down]
        sol = solve_ivp(field, (t, t_end), y, method="DOP853", rtol=rtol, atol=atol, events=evs)
        if sol.status == -1:
            raise RuntimeError(sol.message)
        ts.extend(sol.t[1:])
        ys.extend(sol.y.T[1:])
        if sol.status == 0:
            break
        hit = next(i for i, te in enumerate(sol.t_events) if len(te))
        t, y = float(sol.t_events[hit][0]), np.array(sol.y_events[hit][0])
        kind = evs[hit].__name__
        if kind == "hit_x2":  # arrival at x2 = 0: stick, or slip on in the direction of u
            y[1] = 0.0
            u = torque(y[0], y[2], sh)
            events.append((t, "x2=0", y.copy()))
            if abs(u) <= Fs:
                stuck = True
            else:
                s2 = sign_of(u)
        elif kind == "hit_xh":  # the compensation changes branch with the sign of xh'
            y[2] = 0.0
            sh = sign_of(-b1 * y[0] + L * y[1])
            events.append((t, "xh=0", y.copy()))
            if stuck and abs(torque(y[0], y[2], sh)) > Fs:  # the jump of (4.2) can end stick at once
                stuck, s2 = False, sign_of(torque(y[0], y[2], sh))
        else:  # |u| reached Fs: slip starts in the direction of u
            events.append((t, "stick-end", y.copy()))
            stuck, s2 = False, (1.0 if kind == "leave_up" else -1.0)
    return Run(events, np.array(ts), np.array(ys))


def switch_model(r, L, x0, t_end, eta=1e-9, rtol=1e-12, atol=1e-14, **par):
    """The loop (4.4) with the switch model (4.50) and its compensation (4.52), band half-width ``eta``, from
    ``x0`` to ``t_end``: DOP853 per region of the field's pieces (``x2`` and ``xh`` below, in or above their
    bands; in the ``x2`` band ``u`` below, within or above ``+-Fs``; in the ``xh`` band the sign of ``uc``), each
    boundary an event. Returns a :class:`Run` whose events are the arrivals at ``x2 = 0`` (``"x2=0"``), located
    on the band's crossings by the dense output."""
    p = {**THESIS, **par}
    J, Fs, Fc, vs, b, beta, n1, n2 = (p[k] for k in ("J", "Fs", "Fc", "vs", "b", "beta", "n1", "n2"))
    b1, b4 = n1 / J, (L * J + b + n2) / J

    def g_branch(v, s):
        return stribeck_branch(v, s, Fs, Fc, vs, beta)

    def side(v):  # -1 below the band, 0 in it, 1 above
        return 1 if v > eta else (-1 if v < -eta else 0)

    def torques(z, k):
        uc = -n1 * z[0] - n2 * z[2]
        fc = k["sh"] * g_branch(z[2], k["sh"]) if k["sh"] else Fs * k["su"]  # (4.52)
        return uc, uc + r * fc

    def field(_, z, k):
        _, u = torques(z, k)
        if k["s2"]:
            f = k["s2"] * g_branch(z[1], k["s2"])  # slip
        else:
            f = u if k["sat"] == 0 else k["sat"] * Fs  # stick, or transition (4.50)
        return [z[1], (u - b * z[1] - f) / J, -b1 * z[0] + L * z[1] - b4 * z[2]]

    def fill(z, k):  # the flags that follow from the state inside the bands
        if k["sh"] == 0 and k["su"] is None:
            k["su"] = 1.0 if -n1 * z[0] - n2 * z[2] >= 0 else -1.0
        _, u = torques(z, k)
        k["sat"] = 0 if abs(u) <= Fs else (1 if u > 0 else -1)

    def boundaries(k):
        # (function, direction, flag, value after the crossing)
        out = []
        for name, i in (("s2", 1), ("sh", 2)):
            s_ = k[name]
            if s_ == 1:
                out.append((lambda t, z, i=i: z[i] - eta, -1, name, 0))
            elif s_ == -1:
                out.append((lambda t, z, i=i: z[i] + eta, 1, name, 0))
            else:
                out.append((lambda t, z, i=i: z[i] - eta, 1, name, 1))
                out.append((lambda t, z, i=i: z[i] + eta, -1, name, -1))
        if k["sh"] == 0:
            out.append((lambda t, z: -n1 * z[0] - n2 * z[2], -k["su"], "su", -k["su"]))
        if k["s2"] == 0:
            if k["sat"] == 0:
                out.append((lambda t, z: torques(z, k)[1] - Fs, 1, "sat", 1))
                out.append((lambda t, z: torques(z, k)[1] + Fs, -1, "sat", -1))
            else:
                out.append((lambda t, z: torques(z, k)[1] - k["sat"] * Fs, -k["sat"], "sat", 0))
        return out

    t, y = 0.0, np.array(x0, float)
    k = {"s2": side(y[1]), "sh": side(y[2]), "su": None}
    fill(y, k)
    ts, ys, events = [t], [y.copy()], []
    while t < t_end:
        bs = boundaries(k)
        evs = []
        for fn, direction, _, _ in bs:
            fn.terminal, fn.direction = True, direction
            evs.append(fn)

        def zero(_, z):
            return z[1]

        zero.terminal, zero.direction = False, 0.0
        evs.append(zero)  # x2 = 0 inside the band: the extrema of x1, located on the dense output
        sol = solve_ivp(lambda t_, z, k=dict(k): field(t_, z, k), (t, t_end), y, method="DOP853", rtol=rtol,
                        atol=atol, events=evs)
        if sol.status == -1:
            raise RuntimeError(sol.message)
        crossings = zip(sol.t_events[-1], sol.y_events[-1], strict=True)
        events.extend((float(te), "x2=0", np.array(ye)) for te, ye in crossings)
        if sol.status == 0:
            ts.extend(sol.t[1:])
            ys.extend(sol.y.T[1:])
            break
        hit = next(i for i, te in enumerate(sol.t_events[:-1]) if len(te))
        t_new = float(sol.t_events[hit][0])
        ts.extend(sol.t[1:])
        ys.extend(sol.y.T[1:])
        _, _, name, value = bs[hit]
        t, y = t_new, np.array(sol.y_events[hit][0])
        k = {**k, name: value}
        if name == "sh":
            k["su"] = None if value == 0 else k["su"]
        if name != "sat":  # on a saturation boundary the crossing itself sets the flag
            fill(y, k)
        ts.append(t)
        ys.append(y.copy())
    return Run(events, np.array(ts), np.array(ys))


@dataclass
class Cycle:
    period: float  # s, between successive arrivals at x2 = 0 from above (the maxima of x1)
    x1_max: float  # rad, the largest |x1| over the last period (x1 is extremal where x2 = x1' = 0)
    drift: float  # s, change of the period over the last two periods: the run's distance from the cycle


def limit_cycle(run: Run, periods: int = 2) -> Cycle:
    """Period and amplitude of the cycle a :func:`stick_slip` run has settled on, from its events only."""
    tops = [(t, y) for t, kind, y in run.events if kind == "x2=0" and y[0] > 0]
    (t0, _), (t1, _), (t2, _) = tops[-3:]
    last = [abs(y[0]) for t, kind, y in run.events if kind == "x2=0" and t >= t1 - 1e-12]
    return Cycle(period=t2 - t1, x1_max=max(last), drift=abs((t2 - t1) - (t1 - t0)))


# ------------------------------------------------------------------ Hopf value of the smooth loop (5.1), (5.2)


def jacobian_52(r, L, eps, **par):
    """The Jacobian (5.2) of the smooth loop at the origin, with f'(0) = 2 eps Fs / pi."""
    p = {**THESIS, **par}
    J, b, n1, n2, Fs = p["J"], p["b"], p["n1"], p["n2"], p["Fs"]
    fp = 2.0 * eps * Fs / math.pi
    b1, b2, b3, b4 = n1 / J, b / J, n2 / J, (L * J + b + n2) / J
    return np.array([[0.0, 1.0, 0.0], [-b1, -b2 - fp / J, -b3 + r * fp / J], [-b1, L, -b4]])


def char_poly(A):
    """``(a, b, c)`` of ``lambda^3 + a lambda^2 + b lambda + c = det(lambda I - A)`` (trace, minors, det)."""
    minors = A[0, 0] * A[1, 1] - A[0, 1] * A[1, 0] + A[0, 0] * A[2, 2] - A[0, 2] * A[2, 0] \
        + A[1, 1] * A[2, 2] - A[1, 2] * A[2, 1]
    return -np.trace(A), minors, -np.linalg.det(A)


@dataclass
class Hopf:
    r_b: float
    omega: float  # rad/s, the imaginary eigenvalue pair +-i omega at r_b
    real: float  # 1/s, the third (real) eigenvalue, -a


def routh_hopf(L, eps, lo=0.5, hi=3.0, **par) -> Hopf:
    """The r where the Routh-Hurwitz determinant ``a b - c`` of (5.2)'s polynomial vanishes (brentq to 1e-15)."""
    def hurwitz(r):
        a, b, c = char_poly(jacobian_52(r, L, eps, **par))
        return (a * b - c) / (abs(a * b) + abs(c))

    r_b = brentq(hurwitz, lo, hi, xtol=1e-15, rtol=4 * np.finfo(float).eps)
    a, _, c = char_poly(jacobian_52(r_b, L, eps, **par))
    # at the root (lambda^2 + b)(lambda + a) = lambda^3 + a lambda^2 + b lambda + a b, so omega^2 = b = c / a; c / a
    # is the well-conditioned form: b's minors cancel (f'(0)/J (b4 - r L), terms of 1e11 for omega^2 = 15 at
    # eps = 1e6, L = 7350), while a = -trace and c = -det (LU, backward stable) have no cancellation
    return Hopf(r_b=r_b, omega=math.sqrt(c / a), real=-a)


@functools.cache
def settled_cycle(r, L, model="exact", x0=(0.2, 0.0, 0.0), t_end=60.0) -> Cycle:
    """The cycle :func:`stick_slip` (``model="exact"``) or :func:`switch_model` (``"switch"``, eta = 1e-9) settles
    on at ``(r, L)`` (1-2 s; cached per process). From ``x0 = [0.2, 0, 0]`` at L = 73.5 the period has settled to
    1e-13 s within 60 s for r = 1.01 and 1.05 (other starts, [1, 0, 0], [-0.3, 0.1, 0], [0, 2e-9, 2e-9], and
    150-400 s give the same period and amplitude to 1e-13)."""
    run = (stick_slip if model == "exact" else switch_model)(r, L, list(x0), t_end)
    cyc = limit_cycle(run)
    assert cyc.drift < 1e-10, cyc
    return cyc


# How closely fricobs's runs match :func:`settled_cycle` of the same model (measured at r = 1.05 and 1.01,
# L = 73.5: the event treatment against "exact" 1e-10 s and 3e-12 rad; the switch treatment, its shooting and
# its sweep rows against "switch" 3e-11 s and 8e-14 rad): the integrators' accuracy (the engine's rtol 1e-10,
# the oracle's 1e-12, over one period of 7 s); allowed 1e-8 s and 1e-10 rad.
PERIOD, X1 = 1e-8, 1e-10
# How far the switch model (4.50)/(4.52) with eta = 1e-9 moves the exact model's cycle: while xh crosses its band
# the compensation is Fs sgn(uc), not g(xh) sgn(xh), for 2 eta / |xh'| = 2e-7 s per crossing at r = 1.05 (where
# |xh'| = 9e-3 rad/s^2 at xh = 0), longer at r = 1.01: measured 2.0e-7 s and 5.4e-9 rad at r = 1.05, 4.6e-7 s
# and 5.1e-9 rad at r = 1.01; allowed 2e-6 s (3e-7 of the period) and 5e-8 rad.
BAND_PERIOD, BAND_X1 = 2e-6, 5e-8


def jacobian_full_observer(r, eps, l1, l2, ni=None, b_obs=None, **par):
    """The Jacobian at the origin of the smooth loop (5.1) with the full-order observer ``xh1' = xh + l1 (x1 -
    xh1)``, ``xh' = (uc - b_obs xh) / J + l2 (x1 - xh1)`` and, with ``ni``, integral action ``q' = x1``,
    ``uc = -n1 x1 - n2 xh - ni q`` (docs/further.md); states ``[x1, x2, xh1, xh(, q)]``, f'(0) = 2 eps Fs / pi."""
    p = {**THESIS, **par}
    J, b, n1, n2, Fs = p["J"], p["b"], p["n1"], p["n2"], p["Fs"]
    bo = b if b_obs is None else b_obs
    fp = 2.0 * eps * Fs / math.pi
    A = [[0.0, 1.0, 0.0, 0.0],
         [-n1 / J, -(b + fp) / J, 0.0, (-n2 + r * fp) / J],
         [l1, 0.0, -l1, 1.0],
         [-n1 / J + l2, 0.0, -l2, (-n2 - bo) / J]]
    if ni is not None:
        A = [row + [0.0] for row in A]
        A[1][4] = A[3][4] = -ni / J
        A.append([1.0, 0.0, 0.0, 0.0, 0.0])
    return np.array(A)


def eig_hopf(jacobian, lo, hi):
    """The r in [lo, hi] where the largest real part of the eigenvalues of the hand-written ``jacobian(r)`` changes
    sign (numpy's eigvals, brentq to 1e-15). (A Hurwitz determinant is no use here: with the fast pole near
    -1.3e5 1/s the order-4 determinant of the quintic of integral action loses every digit to cancellation.)"""
    return brentq(lambda r: np.max(np.linalg.eigvals(jacobian(r)).real), lo, hi, xtol=1e-15,
                  rtol=4 * np.finfo(float).eps)


def rest_bound(J, b_obs, L, n1, n2, r, sides, static):
    """``max |x1*|`` over the equilibria (4.36)-(4.38) of the loop whose plant sticks below the static levels
    ``static = (Fs+, Fs-)`` (Nm) while the compensation is ``r g(xh) sgn(xh)`` of the model's ``sides = ((Fs, Fc,
    vs, beta) +, (...) -)``: at rest ``uc* = (b_obs + L J) xh`` and the plant holds while ``|uc* + r g(xh) sgn(xh)|
    <= Fs_plant``; ``x1* = -(b_obs + L J + n2) xh / n1``. Per side the largest ``|xh|`` of that set: a scan of
    20,001 points for the last sign change of ``(b_obs + L J) |xh| + r g(|xh|) - Fs_plant``, then brentq to 1e-15
    relative. Written from the thesis's equilibrium conditions directly, with the drifted static level as given
    (no equivalent loop with rescaled levels and r)."""
    k = b_obs + L * J
    worst = 0.0
    for (Fs, Fc, vs, beta), level in zip(sides, static, strict=True):
        def m(v, Fs=Fs, Fc=Fc, vs=vs, beta=beta, level=level):
            return k * v + r * stribeck(v, Fs, Fc, vs, beta) - level

        hi = (level + r * Fs) / k * 1.01  # m > 0 beyond: k v >= level + r Fs >= level - r g(v)
        v = np.linspace(0.0, hi, 20_001)[1:]
        ok = m(v) <= 0
        if not ok.any():
            continue
        i = np.nonzero(ok)[0][-1]
        top = brentq(m, v[i], v[i + 1], xtol=1e-300, rtol=4 * np.finfo(float).eps)
        worst = max(worst, top)
    return worst * (k + n2) / n1


# ------------------------------------------------------------------ other controllers, the digital loop, an arm
#
# Written from docs/further.md, docs/model.md ("The sampled-data loop") and docs/arms.md ("The loop") with numpy
# and scipy only, like the oracles above: the exact stick/slip plant (4.1) under any linear controller-observer
# (reduced- or full-order observer, with or without integral action), the same plant under the digital controller
# of a `sampling:` section, and a planar two-link arm with smooth friction from its closed-form equations of motion.


@dataclass
class Orbit:
    """A run of one of the loops below, read at its section and at its turning points."""
    section: np.ndarray  # times of the downward crossings of x1 (an arm: the watched joint's error) through `level`
    states: np.ndarray  # the state at each of those crossings
    turns: list  # (t, x1) where x1 is extremal (x2 = 0 reached, in slip or on sticking)
    t: np.ndarray  # the accepted steps (and events), in order
    y: np.ndarray  # the state at t
    level: float
    watch: int | None = None  # an arm: the column of the watched joint's position
    offset: float = 0.0  # an arm: that joint's set point

    @property
    def x1(self) -> np.ndarray:
        """The watched position at ``t`` (an arm: the watched joint's error), as the section and turns read it."""
        return self.y[:, 0] if self.watch is None else self.y[:, self.watch] - self.offset

    def short_tail(self) -> float:
        """A tail that starts at a maximum of :attr:`x1` and holds exactly two of its downward crossings of the
        mid-level of its last period (the section a classifier would take): from the top before the second-last
        of those crossings to the end. Between turning points x1 is monotone, so the crossings are read off the
        rows."""
        tc = self.section
        x1 = self.x1
        top = max(x for t, x in self.turns if t >= tc[-3])
        bottom = min(x for t, x in self.turns if t >= tc[-3])
        mid = 0.5 * (top + bottom)
        down = self.t[1:][(x1[:-1] > mid) & (x1[1:] <= mid)]
        t_top = max(t for t, x in self.turns if t < down[-2] and x > mid)
        return float(self.t[-1] - t_top)


@dataclass
class LoopCycle:
    period: float  # s, the mean of the last two return times to the section
    x1_max: float  # rad, max |x1| over the turning points of the last period (x1 is extremal where x2 = 0)
    drift: float  # s, the change of the return time over the last two returns: the run's distance from the cycle
    moved: float  # the largest change of the state at the section over the last return, per state's max |.|


def orbit_cycle(orbit: Orbit) -> LoopCycle:
    """Period, amplitude and drift of the cycle an :class:`Orbit` has settled on, from its section and turns."""
    tc, xs = orbit.section, orbit.states
    if len(tc) < 3:
        raise AssertionError(f"{len(tc)} section crossings: no cycle to read")
    T1, T2 = tc[-2] - tc[-3], tc[-1] - tc[-2]
    last = [abs(x) for t, x in orbit.turns if t >= tc[-2] - 1e-12]
    scale = np.maximum(np.max(np.abs(orbit.y), axis=0), 1e-300)
    return LoopCycle(period=0.5 * (T1 + T2), x1_max=max(last), drift=abs(T2 - T1),
                     moved=float(np.max(np.abs(xs[-1] - xs[-2]) / scale)))


def linear_controller(L=None, l1=None, l2=None, ni=None, b_obs=None, **par):
    """The controller-observer of docs/further.md as ``(rate, uc, ih, names)``: states ``w`` after ``[x1, x2]`` in
    the layout's order (``xh1`` with the full-order observer, ``xh``, ``q`` with integral action), ``rate(x1, x2,
    w)`` their derivatives, ``uc(x1, w) = -n1 x1 - n2 xh - ni q``, ``ih`` the index of ``xh`` in ``w``.

    Reduced (``L``): ``xh' = (uc - b_obs xh) / J + L (x2 - xh)`` (the observer fed ``uc``, (2.8) for PD);
    full-order (``l1``, ``l2``): ``xh1' = xh + l1 (x1 - xh1)``, ``xh' = (uc - b_obs xh) / J + l2 (x1 - xh1)``;
    integral action (``ni``): ``q' = x1``."""
    p = {**THESIS, **par}
    J, n1, n2 = p["J"], p["n1"], p["n2"]
    bo = p["b"] if b_obs is None else b_obs
    full = L is None
    names = (["xh1"] if full else []) + ["xh"] + (["q"] if ni is not None else [])
    ih = names.index("xh")

    def uc(x1, w):
        return -n1 * x1 - n2 * w[ih] - (ni * w[-1] if ni is not None else 0.0)

    def rate(x1, x2, w):
        u_c = uc(x1, w)
        xh = w[ih]
        if full:
            out = [xh + l1 * (x1 - w[0]), (u_c - bo * xh) / J + l2 * (x1 - w[0])]
        else:
            out = [(u_c - bo * xh) / J + L * (x2 - xh)]
        if ni is not None:
            out.append(x1)
        return out

    return rate, uc, ih, names


def stick_slip_loop(r, x0, t_end, level=0.0, rtol=1e-12, atol=1e-14, controller=None, **par):
    """The exact stick/slip plant (4.1) with the compensation (4.2) under the linear controller-observer
    ``controller = dict(L=...)`` or ``dict(l1=..., l2=...)``, with ``ni=...`` for integral action
    (:func:`linear_controller`), from ``x0`` (the layout's order) to ``t_end``: DOP853 per phase, as
    :func:`stick_slip` (slip on the branch of the signs of ``x2`` and ``xh`` until one reaches zero; stick while
    ``|u| <= Fs``, ``x1`` frozen and the controller's states moving with ``x2 = 0``). The downward crossings of
    ``x1 = level`` are located by a non-terminal event."""
    p = {**THESIS, **par}
    J, Fs, Fc, vs, b, beta = (p[k] for k in ("J", "Fs", "Fc", "vs", "b", "beta"))
    rate, uc_of, ih, _ = linear_controller(**(controller or {}), **par)
    nw = len(x0) - 2

    def g_branch(v, s):
        return stribeck_branch(v, s, Fs, Fc, vs, beta)

    def torque(z, sh):
        uc = uc_of(z[0], z[2:])
        fc = Fs * np.sign(uc) if sh == 0 else sh * g_branch(z[2 + ih], sh)  # (4.2)
        return uc + r * fc

    def sign_of(v):
        return 1.0 if v > 0 else (-1.0 if v < 0 else 0.0)

    def xh_rate(z):
        return rate(z[0], z[1], z[2:])[ih]

    t, y = 0.0, np.array(x0, float)
    s2, sh = sign_of(y[1]), sign_of(y[2 + ih])
    if sh == 0.0:
        sh = sign_of(xh_rate(y))
    stuck = s2 == 0.0 and abs(torque(y, sh)) <= Fs
    if s2 == 0.0 and not stuck:
        s2 = sign_of(torque(y, sh))
    ts, ys, turns, sec_t, sec_y = [t], [y.copy()], [], [], []

    def section(_, z):
        return z[0] - level

    section.terminal, section.direction = False, -1.0

    def hit_xh(_, z):
        return z[2 + ih]

    while t < t_end:
        if not stuck:
            def field(_, z, s2=s2, sh=sh):
                return [z[1], (torque(z, sh) - b * z[1] - s2 * g_branch(z[1], s2)) / J, *rate(z[0], z[1], z[2:])]

            def hit_x2(_, z):
                return z[1]

            hit_x2.terminal, hit_x2.direction = True, -s2
            hit_xh.terminal, hit_xh.direction = True, -sh if sh else 0.0
            evs = [hit_x2, hit_xh, section] if sh else [hit_x2, section]
        else:
            def field(_, z):
                return [0.0, 0.0, *rate(z[0], 0.0, z[2:])]

            def leave_up(_, z, sh=sh):
                return torque(z, sh) - Fs

            def leave_down(_, z, sh=sh):
                return torque(z, sh) + Fs

            leave_up.terminal, leave_up.direction = True, 1.0
            leave_down.terminal, leave_down.direction = True, -1.0
            hit_xh.terminal, hit_xh.direction = True, -sh if sh else 0.0
            evs = [leave_up, leave_down, hit_xh] if sh else [leave_up, leave_down]
        sol = solve_ivp(field, (t, t_end), y, method="DOP853", rtol=rtol, atol=atol, events=evs)
        if sol.status == -1:
            raise RuntimeError(sol.message)
        ts.extend(sol.t[1:])
        ys.extend(sol.y.T[1:])
        if not stuck:
            k = evs.index(section)
            sec_t.extend(sol.t_events[k])
            sec_y.extend(sol.y_events[k])
        if sol.status == 0:
            break
        hit = next(i for i, te in enumerate(sol.t_events) if len(te) and evs[i] is not section)
        t, y = float(sol.t_events[hit][0]), np.array(sol.y_events[hit][0])
        kind = evs[hit].__name__
        if kind == "hit_x2":
            y[1] = 0.0
            turns.append((t, y[0]))
            u = torque(y, sh)
            if abs(u) <= Fs:
                stuck = True
            else:
                s2 = sign_of(u)
        elif kind == "hit_xh":
            y[2 + ih] = 0.0
            sh = sign_of(xh_rate(y))
            if stuck and abs(torque(y, sh)) > Fs:
                stuck, s2 = False, sign_of(torque(y, sh))
        else:
            stuck, s2 = False, (1.0 if kind == "leave_up" else -1.0)
    assert len(y) == 2 + nw
    return Orbit(np.array(sec_t), np.array(sec_y).reshape(-1, len(y)), turns, np.array(ts), np.array(ys), level)


def sampled_loop(r, L, rate, x0, t_end, level=0.0, rtol=1e-12, atol=1e-14, **par):
    """The digital controller of docs/model.md ("The sampled-data loop") on the exact stick/slip plant (4.1):
    the reduced observer's ``z = xh - L y`` stepped by the ``zoh`` rule, no quantization, noise or delay; at every
    sample ``t_k = k h``, ``y_k = x1(t_k)``, ``xh_k = z_k + L y_k``, ``uc_k = -n1 y_k - n2 xh_k``, ``u_k = uc_k + r
    fc(xh_k)`` with (4.2) (``Fs sgn(uc_k)`` at ``xh_k = 0``), and ``z_{k+1} = a z_k - (1 - a) (b1 + b4 L) y_k /
    b4``, ``a = exp(-b4 h)``. Between samples the plant alone with ``u_k`` held, by DOP853 with events: slip until
    ``x2 = 0``, then stick if ``|u_k| <= Fs`` (to the next sample at least), else slip the other way. States
    ``[x1, x2, xh]`` (``xh`` held from its sample), rows at the steps and the samples."""
    p = {**THESIS, **par}
    J, Fs, Fc, vs, b, beta, n1, n2 = (p[k] for k in ("J", "Fs", "Fc", "vs", "b", "beta", "n1", "n2"))
    h = 1.0 / rate
    n = int(round(t_end / h))
    b1, b4 = n1 / J, (L * J + b + n2) / J
    a = math.exp(-b4 * h)

    def g_branch(v, s):
        return stribeck_branch(v, s, Fs, Fc, vs, beta)

    x = np.array(x0[:2], float)
    z = x0[2] - L * x[0]
    ts, ys, turns, sec_t, sec_y = [], [], [], [], []

    def section(_, s):
        return s[0] - level

    section.terminal, section.direction = False, -1.0
    for k in range(n + 1):
        tk = k * h
        y = x[0]
        xh = z + L * y
        uc = -n1 * y - n2 * xh
        fc = g_branch(xh, 1.0) if xh > 0 else (-g_branch(xh, -1.0) if xh < 0 else Fs * np.sign(uc))
        u = uc + r * fc
        ts.append(tk)
        ys.append([x[0], x[1], xh])
        if k == n:
            break
        t, t_next = tk, (k + 1) * h
        while t < t_next:
            if x[1] == 0.0:
                if abs(u) <= Fs:
                    break  # stuck to the next sample
                s2 = 1.0 if u > 0 else -1.0
            else:
                s2 = 1.0 if x[1] > 0 else -1.0

            def field(_, s, s2=s2, u=u):
                return [s[1], (u - b * s[1] - s2 * g_branch(s[1], s2)) / J]

            def stop(_, s):
                return s[1]

            stop.terminal, stop.direction = True, -s2
            sol = solve_ivp(field, (t, t_next), x, method="DOP853", rtol=rtol, atol=atol, events=[stop, section])
            if sol.status == -1:
                raise RuntimeError(sol.message)
            for tt, xx in zip(sol.t[1:], sol.y.T[1:], strict=True):
                ts.append(tt)
                ys.append([xx[0], xx[1], xh])
            sec_t.extend(sol.t_events[1])
            sec_y.extend([[s[0], s[1], xh] for s in sol.y_events[1]])
            if sol.status == 1:
                t, x = float(sol.t_events[0][0]), np.array(sol.y_events[0][0])
                x[1] = 0.0
                turns.append((t, x[0]))
            else:
                t, x = t_next, sol.y[:, -1].copy()
        z = a * z - (1.0 - a) * (b1 + b4 * L) * y / b4
    return Orbit(np.array(sec_t), np.array(sec_y).reshape(-1, 3), turns, np.array(ts), np.array(ys), level)


def two_link(links, q):
    """Mass matrix ``M(q)`` and the coefficient ``h = m2 l1 lc2 sin q2`` of the Coriolis and centrifugal terms of a
    planar two-link chain in the horizontal plane (docs/arms.md, "The plant": joint 1 at the origin, angles
    relative, link i's mass ``m`` at ``lc`` along it and inertia ``I`` about its centre of mass), in closed form."""
    (m1, l1, c1, i1), (m2, _, c2, i2) = ((lk["m"], lk["l"], lk["lc"], lk["I"]) for lk in links)
    cos2 = math.cos(q[1])
    m12 = i2 + m2 * (c2**2 + l1 * c2 * cos2)
    M = np.array([[i1 + m1 * c1**2 + i2 + m2 * (l1**2 + c2**2 + 2 * l1 * c2 * cos2), m12], [m12, i2 + m2 * c2**2]])
    return M, m2 * l1 * c2 * math.sin(q[1])


def coriolis(h, v):
    """``c(q, v)`` of the planar two-link chain from ``h`` of :func:`two_link`."""
    return np.array([-h * (2 * v[0] * v[1] + v[1] ** 2), h * v[0] ** 2])


def two_link_smooth(links, joints, q_ref, x0, t_end, watch=1, level=0.0, rtol=1e-10, atol=1e-12,
                    method="Radau"):
    """The arm loop of docs/arms.md ("The loop") for the horizontal two-link chain with smooth friction (3.1) per
    joint, from :func:`two_link`'s closed form (no rigid-body library): ``joints`` per joint ``dict(Fs, Fc, vs, b,
    beta, eps, n1, n2, L, r)``, ``b_obs = b``; ``M x2' = u - c(x1, x2) - B x2 - f(x2)``, ``xh' = L (x2 - xh) + M^-1
    (uc - c(x1, xh) - B xh)``, ``uc = -N1 (x1 - q_ref) - N2 xh``, ``u = uc + r f(xh)``; states ``[x1.1, x1.2,
    x2.1, x2.2, xh.1, xh.2]``. The section is the watched joint's position error ``x1 - q_ref`` crossing ``level``
    downward; the turns its zeros of ``x2``."""
    P = {k: np.array([j[k] for j in joints], float) for k in joints[0]}
    q_ref = np.asarray(q_ref, float)

    def f(v):
        return 2 / np.pi * stribeck(v, P["Fs"], P["Fc"], P["vs"], P["beta"]) * np.arctan(P["eps"] * v)

    def rhs(_, s):
        x1, x2, xh = s[:2], s[2:4], s[4:]
        M, h = two_link(links, x1)
        uc = -P["n1"] * (x1 - q_ref) - P["n2"] * xh
        u = uc + P["r"] * f(xh)
        a = np.linalg.solve(M, u - coriolis(h, x2) - P["b"] * x2 - f(x2))
        dxh = P["L"] * (x2 - xh) + np.linalg.solve(M, uc - coriolis(h, xh) - P["b"] * xh)
        return np.concatenate([x2, a, dxh])

    def section(_, s):
        return s[watch] - q_ref[watch] - level

    def turn(_, s):
        return s[2 + watch]

    section.terminal, section.direction = False, -1.0
    turn.terminal, turn.direction = False, 0.0
    sol = solve_ivp(rhs, (0.0, t_end), np.array(x0, float), method=method, rtol=rtol, atol=atol,
                    events=[section, turn])
    if sol.status != 0:
        raise RuntimeError(sol.message)
    turns = [(float(t), float(s[watch] - q_ref[watch])) for t, s in zip(sol.t_events[1], sol.y_events[1],
                                                                          strict=True)]
    return Orbit(sol.t_events[0], sol.y_events[0], turns, sol.t, sol.y.T, level, watch, float(q_ref[watch]))
