"""Single shooting on the compiled flow: the cross-check of collocation, and the method for stable cycles.

The flow map ``phi(T, y0)`` is the compiled Radau IIA integrator of the engine
(:func:`fricobs.integrate.radau5.integrate`) on the same model code as the
collocation; its derivatives (the monodromy matrix and ``d phi / d p``) are
central finite differences of the flow with steps scaled to the orbit's size.
Unknowns ``(y0, T)`` (and the parameter, for the fold): ``phi(T, y0) = y0``, the
phase condition ``f_0(y0) = 0`` (``y0`` at an extremum of the first state; for
the friction loop ``x2 = 0``, so ``y0[0]`` is ``max x1``), and either the
parameter or ``y0[0]`` fixed.

Single shooting fails for the strongly unstable cycles near the Hopf point (the
multipliers of 10-1000 amplify every integration error by as much), which is why
collocation is the primary method; near the fold the cycles are only weakly
unstable or stable and shooting is accurate.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...integrate import common as C
from ...integrate import radau5
from . import floquet
from .system import System


class ShootingFailure(RuntimeError):
    """Newton's method on the shooting equations did not converge, or the integrator failed."""


@dataclass
class Shot:
    y0: np.ndarray
    period: float
    value: float
    multipliers: floquet.Multipliers
    iterations: int
    steps: int  # integrator steps of the last flow evaluation
    slope: float = math.nan  # with a fixed amplitude: d value / d amplitude along the branch (0 at a fold)

    @property
    def x1_max(self) -> float:
        return float(self.y0[0])


def flow(system: System, y0, T: float, value: float, *, rtol: float = 1e-12, atol: float = 1e-15,
         samples: int = 0):
    """``phi(T, y0)`` at ``value``; with ``samples`` also the states on an equally spaced grid of ``samples`` times.

    Returns ``(y(T), steps)`` or ``(y(T), steps, t, y)``.
    """
    y0 = np.asarray(y0, float)
    n = y0.size
    stats = np.zeros(C.NSTATS, np.int64)
    ts, ys = np.empty(max(samples, 1) + 8), np.empty((max(samples, 1) + 8, n))
    ts[0], ys[0] = 0.0, y0
    dt_out = T / samples if samples else 2.0 * T
    status, t, y, h, nout, ts, ys, k = radau5.integrate(
        y0.copy(), 0.0, T, 0.0, system.at(value), system.model, 0.0, rtol, atol, 10**7, dt_out, 0.0,
        None, None, ts, ys, 1, stats, np.zeros(1), 0.0)  # no events (the engine's specialisation)
    if status != C.DONE:
        raise ShootingFailure(f"integration failed: {C.STATUS_MESSAGES.get(int(status), status)}")
    if samples:
        return y, int(stats[C.STEPS]), ts[:nout], ys[:nout]
    return y, int(stats[C.STEPS])


def _derivatives(system, y0, T, value, scale, rtol, atol):
    """``phi``, monodromy (central differences), ``f(phi)`` and ``d phi / d value``."""
    n = y0.size
    y1, steps = flow(system, y0, T, value, rtol=rtol, atol=atol)
    M = np.empty((n, n))
    for j in range(n):
        d = 1e-5 * scale[j]
        e = np.zeros(n)
        e[j] = d
        yp = flow(system, y0 + e, T, value, rtol=rtol, atol=atol)[0]
        ym = flow(system, y0 - e, T, value, rtol=rtol, atol=atol)[0]
        M[:, j] = (yp - ym) / (2 * d)
    dv = 1e-6 * max(abs(value), 1e-3)
    dphi = (flow(system, y0, T, value + dv, rtol=rtol, atol=atol)[0]
            - flow(system, y0, T, value - dv, rtol=rtol, atol=atol)[0]) / (2 * dv)
    return y1, M, system.field(y1, value), dphi, steps


def shoot(system: System, y0, T: float, value: float, *, amplitude: float | None = None, tol: float = 1e-11,
          max_iter: int = 15, rtol: float = 1e-12) -> Shot:
    """Newton's method on the shooting equations.

    Without ``amplitude`` the parameter is fixed at ``value`` and ``(y0, T)`` are
    sought; with it ``y0[0] = amplitude`` is fixed and the parameter is sought too
    (used to locate folds). Tolerances are relative to the orbit's size.
    """
    y = np.asarray(y0, float).copy()
    n = y.size
    size = max(float(np.max(np.abs(y))), 1e-300)
    scale = np.maximum(np.abs(y), 1e-3 * size)
    atol = 1e-3 * rtol * size
    free_value = amplitude is not None
    for it in range(1, max_iter + 1):
        y1, M, f1, dphi, steps = _derivatives(system, y, T, value, scale, rtol, atol)
        A0 = system.jacobian(y, value)
        k = n + 1 + (1 if free_value else 0)
        Jm = np.zeros((k, k))
        g = np.zeros(k)
        Jm[:n, :n] = M - np.eye(n)
        Jm[:n, n] = f1
        g[:n] = y1 - y
        Jm[n, :n] = A0[0]  # phase: f_0(y0) = 0
        g[n] = system.field(y, value)[0]
        if free_value:
            Jm[:n, n + 1] = dphi
            Jm[n, n + 1] = (system.field(y, value + 1e-6) - system.field(y, value - 1e-6))[0] / 2e-6
            Jm[n + 1, 0] = 1.0
            g[n + 1] = y[0] - amplitude
        try:
            d = np.linalg.solve(Jm, -g)
        except np.linalg.LinAlgError:
            raise ShootingFailure("singular shooting Jacobian") from None
        y += d[:n]
        T += d[n]
        if free_value:
            value += d[n + 1]
        if not (np.all(np.isfinite(y)) and math.isfinite(T)):
            raise ShootingFailure("Newton diverged")
        if np.max(np.abs(d[:n])) < tol * size and abs(d[n]) < tol * T and \
                (not free_value or abs(d[n + 1]) < tol * max(abs(value), 1.0)):
            # the derivatives of this last iteration, at a state within tol of the solution, give the
            # multipliers and the slope (to about tol relative): no second evaluation at the update
            slope = math.nan
            if free_value:
                # the tangent of the branch in the amplitude: the same bordered Jacobian, right-hand side
                # d(conditions)/d(amplitude)
                rhs = np.zeros(k)
                rhs[n + 1] = 1.0
                try:
                    slope = float(np.linalg.solve(Jm, rhs)[n + 1])
                except np.linalg.LinAlgError:
                    pass
            return Shot(y, float(T), float(value), floquet.multipliers(M), it, steps, slope)
    raise ShootingFailure(f"no convergence in {max_iter} iterations")


def from_orbit(orbit) -> tuple[np.ndarray, float, float]:
    """Starting guess ``(y0, T, value)`` of a collocation orbit: the state where the first component is maximal
    (shooting's phase condition fixes the first component, which is the position of a loop's layout)."""
    t = np.linspace(0.0, 1.0, 4001)
    y = orbit(t)
    k = int(np.argmax(y[:, 0]))
    return y[k], orbit.T, orbit.value


@dataclass
class ShootingFold:
    value: float
    x1_max: float
    period: float
    converged: float  # change of the parameter between the last two shots
    evaluations: int


def fold(system: System, y0, T: float, value: float, *, width: float = 0.03, rtol: float = 1e-12,
         xtol: float = 1e-7, max_evaluations: int = 12) -> ShootingFold:
    """Fold of cycles by shooting: where the parameter is extremal over ``y0[0]`` (``max x1``), near ``y0[0]``.

    Every shot at a fixed amplitude ``a = y0[0]`` also gives the slope ``d value /
    d a`` of the branch (the bordered shooting Jacobian's tangent); the fold is its
    zero, found by the secant method from ``a0`` and ``a0 (1 + 1e-5)``, kept
    within ``[1 - width, 1 + width]`` times ``a0``. The parameter is extremal
    there, so its error is quadratic in that of ``a``: ``xtol`` (relative, in ``a``)
    of 1e-7 leaves about 1e-16 in the parameter on the loop's folds, and is above
    the noise of the slope (finite-difference monodromy, about 1e-10).
    """
    a0 = float(y0[0])
    state = {"y": np.asarray(y0, float).copy(), "T": T, "v": value}
    history = []

    def shot_at(a):
        shot = shoot(system, state["y"] * (a / state["y"][0]), state["T"], state["v"], amplitude=a, rtol=rtol)
        if not math.isfinite(shot.slope):
            raise ShootingFailure("singular shooting Jacobian at the fold")
        state.update(y=shot.y0, T=shot.period, v=shot.value)
        history.append((a, shot.value, shot.period))
        return shot.slope

    lo, hi = a0 * (1 - width), a0 * (1 + width)
    a_prev, g_prev = a0, shot_at(a0)
    a, g = a0 * (1 + 1e-5), shot_at(a0 * (1 + 1e-5))
    while abs(a - a_prev) > xtol * a0:
        if len(history) >= max_evaluations:
            raise ShootingFailure(f"fold not located in {max_evaluations} shots (last amplitude step "
                                  f"{abs(a - a_prev):.1e})")
        if g == g_prev:
            raise ShootingFailure("the slope of the branch does not change near the fold")
        a_next = min(max(a - g * (a - a_prev) / (g - g_prev), lo), hi)
        a_prev, g_prev = a, g
        a, g = a_next, shot_at(a_next)
    return ShootingFold(state["v"], a, state["T"], abs(history[-1][1] - history[-2][1]), len(history))
