"""Two-parameter curves: the fold of cycles r_Fold and the Hopf value r_b as a second parameter varies.

The design question of issue 22: how much over-compensation ``r`` does each gain
tolerate before the stable cycles of section 5.1 appear? Below r_Fold no cycle
exists (the origin attracts); between r_Fold and r_b a stable cycle coexists with
the stable origin; above r_b the origin is unstable (5.6).

The curve is followed in the second parameter ``p`` (``observer.L``,
``controller.n2``, ``friction.eps`` or ``compensation.r``'s partners) from the
config's value outwards, step by step. At each ``p`` the fold is located afresh
on its own one-parameter branch in ``r``, not extrapolated: the previous fold's
orbit, its mesh re-adapted, is corrected at the new ``p`` and a fixed L2 size
``a`` (the branch parameterised by the orbit's size, which is monotone through
the fold), and the secant method finds the zero of the branch slope ``dr/da``
(the tangent of the collocation system with the size fixed, from the same
condensed Jacobian as every continuation step). There ``r`` is extremal, so its
error is quadratic in that of ``a``: the curve's points are folds of the
one-parameter branches at those ``p`` to the accuracy of those branches
(checked against them in tests/test_fold_curve.py).

The Hopf curve is (5.6) at each ``p`` (:func:`fricobs.analysis.stability.hopf_value`),
its period ``2 pi / omega`` from the origin's critical eigenvalues.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from ... import config as config_mod
from . import branch as B
from . import collocation as col
from .system import System, loop_system, split_joint_key

SECOND = ("observer.L", "controller.n2", "friction.eps", "observer.l1", "observer.l2", "controller.ni")
"""Second parameters a fold curve can follow (the first is ``compensation.r``)."""
GEOMETRIC = ("friction.eps",)
"""Second parameters stepped in their logarithm (equal ratios, not equal differences)."""


def known_second(key: str) -> bool:
    """Whether ``key`` is a second parameter: one of :data:`SECOND`, or (an arm) a joint's entry of one,
    ``observer.joints.elbow.L``."""
    return split_joint_key(key)[0] in SECOND


@dataclass
class Fold:
    second: float  # the second parameter's value
    r: float
    x1_max: float
    period: float
    slope_iterations: int
    change: float  # |change of a| in the last secant step, relative
    orbit: col.Orbit
    trivial_error: float = math.nan  # mesh quality at the fold: see pair_error


@dataclass
class Curve:
    second: str  # dotted key of the second parameter
    folds: list[Fold]  # sorted by the second parameter
    hopf: list[dict]  # {second, r, period}, sorted alike
    start: float  # the config's value
    messages: list[str] = field(default_factory=list)
    wall_s: float = 0.0

    def fold_rows(self) -> list[dict]:
        return [{self.second: f.second, "r": f.r, "x1_max": f.x1_max, "period": f.period} for f in self.folds]

    def hopf_rows(self) -> list[dict]:
        return [{self.second: h["second"], "r": h["r"], "x1_max": 0.0, "period": h["period"]} for h in self.hopf]

    def summary(self, output: str | None = None) -> dict:
        """The ``--json`` payload of ``fricobs continue --fold-curve``."""
        return {"output": output, "second": self.second, "start": self.start, "points": len(self.folds),
                "fold_curve": self.fold_rows(), "hopf_curve": self.hopf_rows(),
                "max_slope_change": max((f.change for f in self.folds), default=math.nan),
                "max_trivial_multiplier_error": max((f.trivial_error for f in self.folds), default=math.nan),
                "wall_s": self.wall_s, "messages": list(self.messages)}

    def tables(self, samples: int = 200) -> tuple[dict, dict]:
        """``(groups, attrs)`` for :func:`fricobs.results.write_fold_curve`."""
        tau = np.linspace(0.0, 1.0, samples)
        fold = {"second": np.array([f.second for f in self.folds]), "r": np.array([f.r for f in self.folds]),
                "x1_max": np.array([f.x1_max for f in self.folds]),
                "period": np.array([f.period for f in self.folds]),
                "trivial_error": np.array([f.trivial_error for f in self.folds]),
                "intervals": np.array([f.orbit.N for f in self.folds]),
                "tau": tau, "x": np.array([f.orbit(tau) for f in self.folds])}
        hopf = {"second": np.array([h["second"] for h in self.hopf]), "r": np.array([h["r"] for h in self.hopf]),
                "period": np.array([h["period"] for h in self.hopf])}
        attrs = {"fold": {"second": self.second, "start": self.start, "wall_s": self.wall_s,
                          "messages": list(self.messages)},
                 "hopf": {"second": self.second, "source": "(5.6)"}}
        return {"fold": fold, "hopf": hopf}, attrs


class FoldNotFound(RuntimeError):
    """The fold could not be located from the previous one (the branch changed too much, or has no fold)."""


def size_row(prob: col.Problem, orbit: col.Orbit) -> np.ndarray:
    """A linear size functional ``a = row . U``: the orbit's projection on itself, normalised (``a`` = its L2
    size at ``orbit``)."""
    W = col.point_weights(prob.tau, prob.m)
    Y = orbit.Y
    norm = max(orbit.norm(), 1e-300)
    return np.concatenate([(W[:, None] * Y).ravel() / norm, [0.0, 0.0]])


def locate(system: System, orbit: col.Orbit, *, rel_step: float = 2e-3, xtol: float = 1e-10,
           max_iter: int = 30) -> Fold:
    """The fold of ``system``'s branch of cycles in its continuation parameter nearest ``orbit``.

    ``orbit`` (at some parameter value, on a mesh adapted to it) is corrected at fixed size, then the
    secant method on ``a -> dr/da`` runs from ``a0`` and ``a0 (1 + rel_step)``
    until the size changes by less than ``xtol`` relatively.
    """
    prob = col.Problem(system, orbit.tau, orbit.m)
    row = size_row(prob, orbit)
    state = {"U": prob.unknowns(orbit)}

    def slope(a: float) -> float:
        U0 = state["U"]
        guess = np.concatenate([U0[:-2] * (a / col.dot(row, U0)), U0[-2:]])
        ref = prob.orbit(guess)
        U, _, lin = prob.solve(guess, [(prob.phase_row(ref), 0.0), (row, a)], tol=1e-10, max_iter=20)
        lin = prob.linearise(U)
        t = prob.tangent(U, prob.phase_row(prob.orbit(U)), row, lin)
        state["U"], state["lin"] = U, lin
        return float(t[-1])

    a0 = col.dot(row, state["U"])
    a_prev, g_prev = a0, slope(a0)
    a, g = a0 * (1 + rel_step), slope(a0 * (1 + rel_step))
    it = 2
    while abs(a - a_prev) > xtol * a0:
        if it >= max_iter:
            raise FoldNotFound(f"the slope dr/da did not vanish in {max_iter} steps")
        if g == g_prev:
            raise FoldNotFound("the branch slope dr/da does not change: no fold nearby")
        a_next = a - g * (a - a_prev) / (g - g_prev)
        if not (0.5 * a0 < a_next < 2.0 * a0):
            raise FoldNotFound(f"the fold moved beyond a factor 2 in the orbit's size (to {a_next / a0:.3g} a0)")
        a_prev, g_prev = a, g
        a, g = a_next, slope(a_next)
        it += 1
    U = state["U"]
    fold_orbit = prob.orbit(U)
    lo, hi = fold_orbit.extremes(system.amplitude)
    mono = state["lin"].monodromy
    trivial = pair_error(mono) if mono is not None else math.nan
    return Fold(second=math.nan, r=float(U[-1]), x1_max=hi, period=float(U[-2]), slope_iterations=it,
                change=abs(a - a_prev) / a0, orbit=fold_orbit, trivial_error=trivial)


def pair_error(monodromy: np.ndarray) -> float:
    """How far the Floquet multipliers of a fold miss their exact pair at 1.

    At a fold the trivial multiplier and the one that crosses 1 meet (a 2 x 2
    Jordan block), so a discretisation error ``e`` splits them by about
    ``sqrt(e)``: the distance of the nearest one from 1 says little. The mean of
    the two nearest 1 is perturbed by ``O(e)``: that is the mesh's quality here.
    """
    mu = np.linalg.eigvals(monodromy).astype(complex)
    near = mu[np.argsort(np.abs(mu - 1.0))[:2]]
    return float(abs(near.mean() - 1.0))


def locate_refined(system: System, orbit: col.Orbit, *, mesh_target: float = 1e-6,
                   max_intervals: int = 1024) -> Fold:
    """:func:`locate` on a mesh re-adapted to ``orbit``, refined (by half, up to ``max_intervals``) while
    Newton fails or the fold's multiplier pair misses 1 by more than ``mesh_target`` (:func:`pair_error`)."""
    N = orbit.N
    while True:
        try:
            f = locate(system, col.adapt(orbit, N))
        except (FoldNotFound, col.NewtonFailure):
            if N >= max_intervals:
                raise
            N = min(int(math.ceil(1.5 * N / 8.0)) * 8, max_intervals)
            continue
        if not f.trivial_error > mesh_target or N >= max_intervals:
            return f
        N = min(int(math.ceil(1.5 * N / 8.0)) * 8, max_intervals)
        orbit = f.orbit


def hopf_point(cfg) -> dict:
    """The Hopf value r_b (5.6) of ``cfg`` (a loop of further blocks: found from its eigenvalues,
    :func:`fricobs.analysis.stability.loop_stability`) and the period of its critical pair."""
    from ...errors import RunError
    from ...model.assemble import is_thesis_loop
    from ..stability import hopf_value, loop_stability

    if cfg.plant.arm:
        from ..arm_stability import stability

        found = stability(cfg).r_hopf
        if found is None:
            raise RunError(f"{cfg.source}: the set point has no Hopf point in the common r in [0, 5] "
                           "(fricobs stability)")
        r_b = float(found)
    elif is_thesis_loop(cfg):
        r_b = float(hopf_value(cfg))
    else:
        found = loop_stability(cfg).r_hopf
        if found is None:
            raise RunError(f"{cfg.source}: the origin has no Hopf point in r in [0, 5] (fricobs stability)")
        r_b = float(found)
    lam, _ = B.hopf_eigen(loop_system(cfg, "compensation.r"), r_b)
    return {"r": r_b, "period": 2 * math.pi / abs(lam.imag)}


def first_fold(cfg, settings: B.Settings | None = None) -> tuple[col.Orbit, B.Branch]:
    """The one-parameter branch of ``cfg`` in r from its Hopf point to the first fold, and the fold's orbit."""
    from . import driver

    settings = settings or B.Settings(stop_after_folds=1, points_after_fold=1)
    res = driver.run(cfg, "compensation.r", "hopf", settings, confirm=False)
    folds = [s for s in res.branch.of_kind("fold") if "orbit" in s.details]
    if not folds:
        raise FoldNotFound(f"{cfg.source}: the branch from the Hopf point has no fold (stopped: {res.branch.stop})")
    return folds[0].details["orbit"], res.branch


def follow(cfg, second: str, bounds: tuple[float, float] | None = None, steps: int = 8,
           progress=None) -> Curve:
    """The fold curve r_Fold(p) and the Hopf curve r_b(p) of ``cfg`` for ``p`` = ``second``.

    From the config's value ``p0`` the curve is followed to each end of
    ``bounds`` (default ``p0`` +/- 20 %) in ``steps`` equal steps a side (equal
    ratios for :data:`GEOMETRIC` parameters such as ``friction.eps``). A step
    whose fold cannot be located from the last one is halved (up to four times);
    then that side ends there, with a message. Raises ``KeyError`` for a second
    parameter that is not in :data:`SECOND`, ``ValueError`` when ``p0`` is outside
    ``bounds`` and :class:`FoldNotFound` when the config's own branch has no fold.
    """
    t0 = time.perf_counter()
    curve = _follow(cfg, second, bounds, steps, progress)
    curve.wall_s = time.perf_counter() - t0
    return curve


def _follow(cfg, second: str, bounds: tuple[float, float] | None, steps: int, progress) -> Curve:
    if not known_second(second):
        raise KeyError(second)
    p0 = _value(cfg, second)
    lo, hi = bounds if bounds is not None else (p0 - 0.2 * abs(p0), p0 + 0.2 * abs(p0))
    if not lo <= p0 <= hi:
        raise ValueError(f"the config's {second} = {p0:g} lies outside the range {lo:g}:{hi:g}")
    messages: list[str] = []
    orbit0, _ = first_fold(cfg)

    def system_at(p: float) -> System:
        return loop_system(config_mod.override(cfg, {second: p}), "compensation.r")

    fold0 = locate_refined(system_at(p0), orbit0)
    fold0.second = p0
    folds = [fold0]
    done = 1
    # steps in log(eps) for the atan steepness (its folds move with its decades), else in the value
    geometric = split_joint_key(second)[0] in GEOMETRIC and lo > 0.0

    def coord(p: float) -> float:
        return math.log(p) if geometric else p

    def value(u: float) -> float:
        return math.exp(u) if geometric else u

    for end in (hi, lo):
        if end == p0:
            continue
        prev = fold0
        u, u_end = coord(p0), coord(end)
        step = (u_end - u) / steps
        halvings = 0
        while (u_end - u) * np.sign(step) > 1e-12 * max(abs(u_end), 1.0):
            last = abs(u_end - u) <= abs(step) * (1 + 1e-9)
            target = end if last else value(u + step)
            sysm = system_at(target)
            try:
                # the previous fold's orbit on a mesh re-adapted to it, corrected at the same size on the new p
                f = locate_refined(sysm, prev.orbit)
            except (FoldNotFound, col.NewtonFailure) as exc:
                if halvings >= 4:
                    messages.append(f"fold curve stops at {second} = {value(u):.6g} towards {end:.6g}: {exc}")
                    break
                step *= 0.5
                halvings += 1
                continue
            f.second = float(target)
            folds.append(f)
            prev, u = f, coord(target)
            done += 1
            if progress is not None:
                progress(done, target)
    folds.sort(key=lambda f: f.second)
    hopf = []
    for f in folds:
        h = hopf_point(config_mod.override(cfg, {second: f.second}))
        hopf.append({"second": f.second, **h})
    return Curve(second, folds, hopf, p0, messages)


def _value(cfg, key: str) -> float:
    common, joint = split_joint_key(key)
    if joint is not None and not cfg.plant.arm:
        raise KeyError(key)
    if cfg.plant.arm:  # a joint's value (a common key: the first joint's, equal to the others' (arm_system))
        section, name = common.split(".")
        i = list(cfg.joint_names).index(joint) if joint is not None else 0
        return float(getattr(getattr(cfg.joint(i), section), name))
    obj = cfg
    for part in key.split("."):
        obj = getattr(obj, part)
    return float(obj)
