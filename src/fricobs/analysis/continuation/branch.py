"""Pseudo-arclength continuation of a branch of periodic orbits, with special points.

Each step predicts along the tangent ``t0`` and corrects with Newton on the
collocation equations (:mod:`.collocation`) plus the integral phase condition and
the pseudo-arclength equation ``<U - U0, t0>_theta = ds`` (Keller; Doedel's
lecture notes). The metric ``theta`` is *relative*: the orbit is measured against
its own L2 size, the period against itself and the parameter against a fraction
of its value, so a step of 0.1 changes the orbit by about 10 %. That lets one
continuation run follow cycles from 1e-9 rad near the Hopf point ``r_b`` of (5.6)
up to the large stable cycles past the fold, with Newton tolerances relative to
the orbit's size. Step control: Newton iterations and the angle between
successive tangents; the tangent is oriented by ``<t, t0> > 0``.

Special points: folds of cycles (LPC) where the parameter component of the
tangent changes sign, refined by Brent's method on that component along the
local arclength (the extremum of the parameter along the branch); Hopf end points
where the orbit shrinks to zero; period doubling and torus bifurcations from the
Floquet multipliers (:mod:`.floquet`).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import brentq

from . import collocation as col
from . import floquet
from .collocation import NewtonFailure, Orbit, Problem
from .system import System


@dataclass
class Settings:
    """Numerical settings of a continuation run (defaults suit the friction loop of section 5.1)."""

    intervals: int = 64  # mesh intervals N
    degree: int = 4  # collocation points per interval m
    ds: float = 0.05  # first step (relative units, see the module docstring)
    ds_min: float = 1e-6
    ds_max: float = 0.4
    max_points: int = 400
    bounds: tuple[float, float] | None = None  # stop when the parameter leaves this range
    max_norm: float = math.inf  # stop when the orbit's L2 size exceeds this
    parameter_scale: float = 0.01  # parameter unit of the metric, relative to its value
    tol: float = 1e-10  # relative Newton tolerance
    max_angle: float = 0.35  # rad between successive tangents (in the metric)
    fast_newton: int = 5  # the step grows after at most this many Newton iterations, shrinks after 3 more
    substeps: int = 2  # Radau IIA sub-steps per mesh interval for the multipliers (monodromy = "radau")
    monodromy: str = "condensed"  # multipliers from the condensed collocation Jacobian, or "radau": by
    #                               integrating the variational equation along the orbit
    mesh_target: float = 1e-6  # refine the mesh when the trivial multiplier is farther from 1
    max_intervals: int = 1024
    remesh_ratio: float = 2.0  # re-distribute the mesh when an interval's error share exceeds this times the mean
    hopf_end_ratio: float = 1e-7  # orbit size, relative to the largest seen, that ends at a Hopf point
    stop_after_folds: int | None = None  # stop this many points after the k-th fold
    points_after_fold: int = 5
    until_after_fold: float | None = None  # with stop_after_folds: go on after those points until the parameter
    #                                         has passed this value (on the far side from the fold)
    direction: int = 1  # initial direction: +1 growing orbit (Hopf start) or growing parameter


@dataclass
class Point:
    value: float
    period: float
    norm: float  # L2 size of the orbit, sqrt(int |y|^2 dtau)
    minima: np.ndarray  # per state
    maxima: np.ndarray
    multipliers: floquet.Multipliers
    tangent_value: float  # parameter component of the unit tangent
    iterations: int
    ds: float
    orbit: Orbit

    @property
    def stable(self) -> bool:
        return self.multipliers.stable


@dataclass
class SpecialPoint:
    kind: str  # hopf | fold | period_doubling | torus
    value: float
    period: float
    x1_max: float
    norm: float
    index: int  # branch point just before (or at) it
    converged: float  # last change of the parameter in the refinement (nan: not refined)
    details: dict = field(default_factory=dict)


@dataclass
class Branch:
    system: System
    points: list[Point]
    special: list[SpecialPoint]
    stop: str
    wall_s: float
    settings: Settings
    log: list[str] = field(default_factory=list)

    @property
    def parameter(self) -> str:
        return self.system.name

    def of_kind(self, kind: str) -> list[SpecialPoint]:
        return [s for s in self.special if s.kind == kind]

    def column(self, name: str) -> np.ndarray:
        return np.array([getattr(p, name) for p in self.points])


# ----------------------------------------------------------------- metric


def metric(prob: Problem, orbit: Orbit, settings: Settings) -> np.ndarray:
    """Diagonal weights ``theta`` of the relative arclength metric at ``orbit``."""
    W = col.point_weights(prob.tau, prob.m)
    size = max(orbit.norm(), 1e-300)
    vscale = settings.parameter_scale * max(abs(orbit.value), 1e-12)
    return np.concatenate([np.repeat(W, prob.n) / size**2, [1.0 / orbit.T**2, 1.0 / vscale**2]])


def monodromy(prob: Problem, orbit: Orbit, settings: Settings, lin: col.Linearisation | None = None) -> np.ndarray:
    """The monodromy matrix of ``orbit``: from the condensed Jacobian (``lin``, or computed) unless
    ``settings.monodromy`` is ``"radau"`` or the condensation failed."""
    if settings.monodromy == "condensed":
        lin = lin if lin is not None else prob.linearise(prob.unknowns(orbit))
        mono = lin.monodromy
        if mono is not None:
            return mono
    return prob.monodromy(orbit, settings.substeps)


def refined_intervals(N: int, error: float, settings: Settings) -> int:
    """Mesh intervals for a trivial multiplier error ``error`` at ``N`` to meet ``settings.mesh_target``.

    The error of the equidistributed Gauss collocation falls like ``N^-4`` here (the
    layer is resolved, not in the asymptotic ``N^-2m`` regime), so ``N`` grows by
    ``(error / (target / 2))^(1/4)``: adapted to the miss, not doubled; at least
    by an eighth, a multiple of 8, at most ``max_intervals``.
    """
    grow = (error / (0.5 * settings.mesh_target)) ** 0.25
    new = max(int(math.ceil(N * grow / 8.0)) * 8, N + max(8, N // 8))
    return min(new, settings.max_intervals)


def _flush(x: np.ndarray) -> np.ndarray:
    """``x`` with entries below 1e-200 of its largest set to zero: subnormal numbers (tangent components of
    a state that does not move, times the metric) make every dot product with them some 100 times slower."""
    big = float(np.max(np.abs(x))) if x.size else 0.0
    return np.where(np.abs(x) < 1e-200 * big, 0.0, x)


def _normalise(t: np.ndarray, theta: np.ndarray) -> np.ndarray:
    t = _flush(t)
    return t / math.sqrt(col.dot(t, theta * t))


def _interpolate(U: np.ndarray, prob: Problem, new: Problem) -> np.ndarray:
    """Unknowns (or a tangent) of ``prob``'s mesh on ``new``'s mesh."""
    if np.array_equal(prob.tau, new.tau) and prob.m == new.m:
        return U.copy()
    orb = prob.orbit(U)
    return np.concatenate([orb(col.point_times(new.tau, new.m)).ravel(), U[-2:]])


# ----------------------------------------------------------------- stepping


class Continuation:
    """The state of a running continuation: current solution, tangent, mesh and the branch so far."""

    def __init__(self, system: System, settings: Settings, progress: Callable[[int, float], None] | None = None):
        self.system = system
        self.s = settings
        self.progress = progress
        self.points: list[Point] = []
        self.special: list[SpecialPoint] = []
        self.log: list[str] = []
        self.max_norm_seen = 0.0
        # per point: (problem, unknowns, tangent, theta) as used to reach the next point
        self._states: dict[int, tuple[Problem, np.ndarray, np.ndarray, np.ndarray]] = {}

    # ---- points
    def make_point(self, prob: Problem, U: np.ndarray, t: np.ndarray, it: int, ds: float,
                   lin: col.Linearisation | None = None) -> Point:
        orbit = prob.orbit(U)
        mults = floquet.multipliers(monodromy(prob, orbit, self.s, lin))
        ext = [orbit.extremes(c) for c in range(orbit.n)]
        return Point(value=orbit.value, period=orbit.T, norm=orbit.norm(), minima=np.array([e[0] for e in ext]),
                     maxima=np.array([e[1] for e in ext]), multipliers=mults, tangent_value=float(t[-1]),
                     iterations=it, ds=ds, orbit=orbit)

    def add(self, point: Point):
        self.points.append(point)
        self.max_norm_seen = max(self.max_norm_seen, point.norm)
        if self.progress is not None:
            self.progress(len(self.points), point.value)

    # ---- one step
    def step(self, prob: Problem, U0: np.ndarray, t0: np.ndarray, theta: np.ndarray, ds: float):
        """Predict ``U0 + ds t0`` and correct; returns ``(U, t, iterations, lin)`` with the new unit tangent and
        the Jacobian at the new point (for its multipliers)."""
        ref = prob.orbit(U0)
        phase = prob.phase_row(ref)
        arc = _flush(theta * t0)
        U, it, lin = prob.solve(U0 + ds * t0, [(phase, 0.0), (arc, col.dot(arc, U0) + ds)], tol=self.s.tol)
        orbit = prob.orbit(U)
        # the last Newton iteration's Jacobian (at an iterate within tol of U) serves the tangent and the
        # multipliers; folds are refined with Jacobians at their own solutions (refine_fold)
        t = prob.tangent(U, prob.phase_row(orbit), arc, lin)
        return U, t, it, lin

    def run(self, prob: Problem, U: np.ndarray, t: np.ndarray, it0: int = 0) -> str:
        """Continue from a solution ``U`` with unit tangent ``t`` until a stop condition; returns the reason.

        Before each step the mesh is re-distributed for the predicted orbit; if the
        new point's trivial multiplier misses 1 by more than ``mesh_target`` the
        step is redone on a mesh re-adapted to the new orbit, then on one with more
        intervals (:func:`refined_intervals`, up to ``max_intervals``).
        """
        s = self.s
        theta = metric(prob, prob.orbit(U), s)
        t = _normalise(t, theta)
        self.add(self.make_point(prob, U, t, it0, 0.0))
        ds = s.ds
        N = prob.N
        folds_seen_at = None
        while True:
            if len(self.points) >= s.max_points:
                return "maximum number of points"
            # the mesh is adapted to the predicted orbit, so that it does not lag behind a moving layer
            target_orbit = prob.orbit(U + ds * t)
            readapted = False
            remesh = col.equidistribution(target_orbit) > s.remesh_ratio or prob.N != N
            while True:
                new = Problem(self.system, col.adapt(target_orbit, N).tau, s.degree) if remesh else prob
                remeshed, remesh = remesh, True
                Us, ts_ = _interpolate(U, prob, new), _interpolate(t, prob, new)
                theta = metric(new, new.orbit(Us), s)
                ts_ = _normalise(ts_, theta)
                try:
                    U1, t1, it, lin = self.step(new, Us, ts_, theta, ds)
                    theta1 = metric(new, new.orbit(U1), s)
                    t1 = _normalise(t1, theta1)
                    cos = col.dot(ts_, theta1 * t1) / math.sqrt(col.dot(ts_, theta1 * ts_))
                    if cos < math.cos(s.max_angle) and ds > 4 * s.ds_min:
                        raise NewtonFailure(f"tangent turned by {math.degrees(math.acos(min(cos, 1.0))):.0f} deg")
                except NewtonFailure as exc:
                    ds *= 0.5
                    if ds < s.ds_min:
                        return f"step size below {s.ds_min:g} ({exc})"
                    continue
                point = self.make_point(new, U1, t1, it, ds, lin)
                if point.multipliers.trivial_error > s.mesh_target:
                    # first re-adapt the mesh to the new orbit (the layer moves), then refine it
                    if not readapted:
                        readapted = True
                        target_orbit = point.orbit
                        continue
                    if N < s.max_intervals:
                        N = refined_intervals(N, point.multipliers.trivial_error, s)
                        target_orbit = point.orbit
                        self.log.append(f"point {len(self.points)}: {N} mesh intervals "
                                        f"(trivial multiplier off by {point.multipliers.trivial_error:.1e})")
                        continue
                break
            self._states[len(self.points) - 1] = (new, Us, ts_, theta)
            prob = new
            prev = self.points[-1]
            self.add(point)
            U, t = U1, t1
            self._detect(prev, point)
            # step control
            # a new mesh costs Newton iterations of its own (the layer's interpolation error): not the step's
            fast = s.fast_newton + (3 if remeshed else 0)
            if it <= fast:
                ds = min(ds * 1.5, s.ds_max)
            elif it >= fast + 3:
                ds *= 0.6
            if s.bounds is not None and not (s.bounds[0] <= point.value <= s.bounds[1]):
                return f"parameter left [{s.bounds[0]:g}, {s.bounds[1]:g}]"
            if point.norm > s.max_norm:
                return f"orbit size above {s.max_norm:g}"
            if point.norm < s.hopf_end_ratio * self.max_norm_seen:
                self._hopf_end()
                return "orbit shrank to zero (Hopf point)"
            nfolds = len([x for x in self.special if x.kind == "fold"])
            if s.stop_after_folds is not None and nfolds >= s.stop_after_folds:
                folds_seen_at = len(self.points) if folds_seen_at is None else folds_seen_at
                if len(self.points) - folds_seen_at >= s.points_after_fold:
                    until = s.until_after_fold
                    if until is None:
                        return f"{s.points_after_fold} points after fold {nfolds}"
                    fold = [x for x in self.special if x.kind == "fold"][s.stop_after_folds - 1]
                    if (point.value - until) * (fold.value - until) <= 0.0:
                        return f"passed {until:g} after fold {s.stop_after_folds}"
                    if (point.value - fold.value) * (fold.value - until) > 0.0:
                        # the fold itself lies beyond `until` and the branch moves away from it: it never passes
                        return (f"fold {s.stop_after_folds} at {fold.value:.9g} lies beyond {until:g}: "
                                f"{s.points_after_fold} points after it")

    # ---- special points
    def _detect(self, prev: Point, point: Point):
        i = len(self.points) - 2
        if prev.tangent_value * point.tangent_value < 0.0:
            try:
                self.special.append(self.refine_fold(i))
            except (NewtonFailure, ValueError) as exc:
                self.log.append(f"fold between points {i} and {i + 1} not refined: {exc}")
                self.special.append(SpecialPoint("fold", 0.5 * (prev.value + point.value), point.period,
                                                 point.maxima[self.system.amplitude], point.norm, i, math.nan))
            return
        kind = floquet.crossing(prev.multipliers, point.multipliers)
        if kind in ("period_doubling", "torus"):
            # linear interpolation of |mu| - 1 of the crossing multiplier
            a = abs(prev.multipliers.leading) - 1.0
            b = abs(point.multipliers.leading) - 1.0
            w = a / (a - b) if a != b else 0.5
            v = prev.value + w * (point.value - prev.value)
            a = self.system.amplitude
            self.special.append(SpecialPoint(kind, v, prev.period + w * (point.period - prev.period),
                                             prev.maxima[a] + w * (point.maxima[a] - prev.maxima[a]),
                                             prev.norm + w * (point.norm - prev.norm), i, math.nan))

    def refine_fold(self, i: int, *, xtol: float = 1e-13) -> SpecialPoint:
        """Locate the fold between points ``i`` and ``i + 1``: the zero of the tangent's parameter component.

        The solutions between the two points are parameterised by the arclength
        ``s`` along the tangent at point ``i`` (the step's own hyperplanes); at
        each ``s`` the orbit is corrected and its tangent computed, and Brent's
        method finds the ``s`` where the tangent is orthogonal to the parameter
        axis. There the parameter is extremal along the branch, so its error is
        quadratic in the error of ``s``.
        """
        prob, U0, t0, theta = self._states[i]
        ref = prob.orbit(U0)
        phase = prob.phase_row(ref)
        arc = _flush(theta * t0)
        cache: dict[float, tuple[np.ndarray, np.ndarray]] = {}
        history: list[float] = []

        def solve(s):
            if s in cache:
                return cache[s]
            U, _, _ = prob.solve(U0 + s * t0, [(phase, 0.0), (arc, col.dot(arc, U0) + s)], tol=1e-12)
            lin = prob.linearise(U)
            t = prob.tangent(U, prob.phase_row(prob.orbit(U)), arc, lin)
            cache[s] = (U, t, lin)
            history.append(float(U[-1]))
            return U, t, lin

        s_end = self.points[i + 1].ds
        s_root = brentq(lambda s: solve(s)[1][-1], 0.0, s_end, xtol=xtol * max(s_end, 1e-300), rtol=1e-14)
        U, t, lin = solve(s_root)
        orbit = prob.orbit(U)
        lo, hi = orbit.extremes(0)
        mults = floquet.multipliers(monodromy(prob, orbit, self.s, lin))
        conv = abs(history[-1] - history[-2]) if len(history) >= 2 else math.nan
        # the fold's parameter changes by O(ds^2) between brent iterates near the root: report the spread
        # of the last few iterates as its convergence
        spread = float(np.ptp(history[-3:])) if len(history) >= 3 else conv
        return SpecialPoint("fold", float(U[-1]), float(U[-2]), hi, orbit.norm(), i, spread,
                            {"multipliers": [[float(z.real), float(z.imag)] for z in mults.values],
                             "trivial_error": mults.trivial_error, "iterations": len(history),
                             "orbit": orbit})

    def _hopf_end(self):
        """Extrapolate the Hopf point from the last two points, linearly in the orbit's size.

        Linear, not quadratic: with ``beta = 1`` the Stribeck curve (2.2) has a kink
        at ``v = 0``, so the loop's leading nonlinearity is ``|x2| x2`` and ``r - r_b``
        is proportional to the size for the smallest cycles (and to its square
        once the atan term dominates).
        """
        p0, p1 = self.points[-1], self.points[-2]
        w = p0.norm / (p0.norm - p1.norm) if p0.norm != p1.norm else 0.0
        v = p0.value + w * (p1.value - p0.value) * -1.0
        T = p0.period + w * (p1.period - p0.period) * -1.0
        self.special.append(SpecialPoint("hopf", float(v), float(T), 0.0, 0.0, len(self.points) - 1, math.nan,
                                         {"omega": 2 * math.pi / T, "source": "branch end"}))

    def branch(self, stop: str, wall_s: float) -> Branch:
        return Branch(self.system, self.points, sorted(self.special, key=lambda x: x.index), stop, wall_s, self.s,
                      self.log)


# ----------------------------------------------------------------- starts


def hopf_eigen(system: System, value: float) -> tuple[complex, np.ndarray]:
    """Critical eigenvalue ``i omega`` and eigenvector of the Jacobian at the origin at ``value``."""
    A = system.jacobian(np.zeros(system.n), value)
    lam, vec = np.linalg.eig(A)
    k = int(np.argmax(np.where(lam.imag > 0, -np.abs(lam.real), -np.inf)))
    return complex(lam[k]), vec[:, k]


def hopf_value(system: System, guess: float) -> float:
    """The parameter where the largest real part of the origin's eigenvalues vanishes, near ``guess``."""

    def g(v):
        return float(np.max(np.linalg.eigvals(system.jacobian(np.zeros(system.n), v)).real))

    for f in (0.01, 0.05, 0.2, 0.5, 0.9):
        lo, hi = guess * (1 - f), guess * (1 + f)
        if g(lo) * g(hi) < 0:
            return brentq(g, lo, hi, xtol=1e-15 * abs(guess), rtol=1e-15)
    raise ValueError(f"no Hopf point of the origin within a factor 10 of {guess:g}")


def from_hopf(system: System, value: float, amplitude: float, settings: Settings, *,
              approach: int = 3, progress=None) -> Branch:
    """Continue the branch born at the Hopf point ``value`` of the origin.

    The first orbit is the critical eigen-solution ``Re(v exp(2 pi i tau))``
    scaled to L2 size ``amplitude``, corrected with the size fixed; ``approach``
    more orbits, each 10 times smaller, show the limit at the Hopf point (size to
    zero, parameter to ``value``, period to ``2 pi / omega``) and start the branch.
    """
    t_start = time.perf_counter()
    lam, v = hopf_eigen(system, value)
    omega = abs(lam.imag)
    tau = col.uniform_mesh(settings.intervals)
    times = col.point_times(tau, settings.degree)
    phi = np.real(v[None, :] * np.exp(2j * np.pi * times)[:, None])
    W = col.point_weights(tau, settings.degree)
    phi /= math.sqrt(float(W @ np.sum(phi**2, axis=1)))
    cont = Continuation(system, settings, progress)
    prob = Problem(system, tau, settings.degree)
    amp_row = np.concatenate([(W[:, None] * phi).ravel(), [0.0, 0.0]])
    U = None
    approach_pts = []
    for k in range(approach, -1, -1):
        a = amplitude * 10.0**-k
        guess = np.concatenate([(a * phi).ravel(), [2 * math.pi / omega, value]]) if U is None else \
            np.concatenate([U[:-2] * (a / float(amp_row @ U)), U[-2:]])
        ref = prob.orbit(guess)
        U, it, _ = prob.solve(guess, [(prob.phase_row(ref), 0.0), (amp_row, a)], tol=settings.tol)
        t = prob.tangent(U, prob.phase_row(prob.orbit(U)), amp_row * settings.direction)
        approach_pts.append((U.copy(), t, it))
    for U_k, t_k, it_k in approach_pts[:-1]:
        th = metric(prob, prob.orbit(U_k), settings)
        cont.add(cont.make_point(prob, U_k, _normalise(t_k, th), it_k, 0.0))
    hopf = SpecialPoint("hopf", value, 2 * math.pi / omega, 0.0, 0.0, 0, math.nan,
                        {"omega": omega, "source": "origin eigenvalues"})
    if len(cont.points) >= 2:
        p0, p1 = cont.points[0], cont.points[1]
        slope = (p1.value - p0.value) / (p1.norm - p0.norm)  # linear in the size, see Continuation._hopf_end
        hopf.details["branch_limit"] = p0.value - slope * p0.norm
        hopf.converged = abs(hopf.details["branch_limit"] - value)
        # subcritical: the small cycles exist where the origin is stable, and are unstable
        first = cont.points[-1]
        origin_stable = float(np.max(np.linalg.eigvals(system.jacobian(np.zeros(system.n), first.value)).real)) < 0
        hopf.details["subcritical"] = bool(origin_stable and not first.stable)
        hopf.details["slope"] = slope
    cont.special.append(hopf)
    U, t, it = approach_pts[-1]
    stop = cont.run(prob, U, t, it)
    return cont.branch(stop, time.perf_counter() - t_start)


def from_orbit(system: System, orbit: Orbit, settings: Settings, progress=None) -> Branch:
    """Continue from a periodic orbit (e.g. found by simulation), first in the direction ``settings.direction``
    of the parameter."""
    t_start = time.perf_counter()
    guess = _resample(orbit, settings.degree)
    N = settings.intervals
    while True:
        # a large cycle's atan layer needs more intervals than a small one's: double until Newton converges
        try:
            orbit = col.adapt(guess, N)
            for _ in range(3):
                orbit, it = col.correct(system, orbit)
                orbit = col.adapt(orbit, N)
            orbit, it = col.correct(system, orbit)
            break
        except NewtonFailure:
            if N >= settings.max_intervals:
                raise
            N *= 2
    prob = Problem(system, orbit.tau, orbit.m)
    U = prob.unknowns(orbit)
    direction = np.zeros(prob.size)
    direction[-1] = settings.direction
    t = prob.tangent(U, prob.phase_row(orbit), direction)
    cont = Continuation(system, settings, progress)
    stop = cont.run(prob, U, t, it)
    return cont.branch(stop, time.perf_counter() - t_start)


def _resample(orbit: Orbit, m: int) -> Orbit:
    if orbit.m == m:
        return orbit
    return Orbit(orbit.tau, m, orbit(col.point_times(orbit.tau, m)), orbit.T, orbit.value)
