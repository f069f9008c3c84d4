"""The critical observer gain of an arm: the design rule (3.13) for several joints.

Near rest, with exact compensation (``r = 1``), the observer error of an arm obeys (the arm loop's error
equation with the velocity terms dropped: ``c(x1, x2) - c(x1, xh)`` is of the order of the velocities times
``e``)::

    M(x1) e' = -M(x1) L e - (B_obs + S) e,     S = diag(s_i),  s_i = (f_i(x2_i) - f_i(xh_i)) / e_i

``s_i`` is a mean slope of joint i's friction curve; it is at least ``-eta_beta (Fs_i - Fc_i)/vs_i`` (the
steepest fall of the Stribeck curve (2.2), on the side that falls fastest), so ``-(B_obs + S) <= D`` with
``D = diag(d_i)``, ``d_i = eta_beta (Fs_i - Fc_i)/vs_i - b_obs_i`` (``d_i / J`` is (3.13)'s ``L_c``). With
``V = e' M e / 2`` and ``M`` frozen (its rate is of the order of the velocities)::

    V' = -e' (M L) e - e' (B_obs + S) e  <=  -e' (sym(M L) - D) e

so the error decays wherever ``sym(M(q) L) - D`` is positive definite: a sufficient condition at the position
``q``. For a common gain ``L = lambda I`` it holds exactly when ``lambda`` exceeds the largest generalised
eigenvalue of ``(D, M(q))``; the bound ``L_c`` is its maximum over the positions. For one joint ``M = J`` and
``L_c = d / J``: (3.13). The bound holds near rest: over a set of positions where the arm is slow, not along a
fast transient (there the velocity terms and ``M``'s rate enter).

The naive rule, (3.13) joint by joint with the smallest diagonal ``M_ii`` over the positions, ignores the
coupling through ``M^-1``: a joint feels the inertia ``1 / (M^-1)_ii`` when the others move freely, smaller than
``M_ii``. ``tests/test_arm_gain.py`` shows an arm that meets the naive rule and misses its set point.

Positions: ``M`` does not depend on the coordinates of the joints at the root of the tree (turning or shifting
the whole arm about its first axis changes nothing it feels), so those are held at 0. The others take a grid
over their range (a URDF's ``<limit>``, else ``[-pi, pi]`` for a revolute joint and 0 for a prismatic one)
with ``points`` values each when that is at most ``MAX_GRID`` positions, else ``MAX_GRID`` random positions in
the ranges (seed 0) with the grid's corners.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from itertools import product

import numpy as np
from scipy.linalg import eigh

from ..model import rigid, robot
from .critical_gain import critical_gain_side, eta_beta

MAX_GRID = 20_000


@dataclass
class ArmCriticalGain:
    """The arm's critical gain (see the module docstring); the one-link command's keys first."""

    L_c: float  # the bound for a common gain, 1/s
    L_c_positive: float  # the same with every joint's positive friction side only
    L_c_negative: float
    eta_beta: float  # of the joint and side that sets d_max
    L: float  # the config's smallest per-joint gain
    margin: float  # L - L_c
    observer_error_stable: bool  # the sufficient condition holds at every position with the config's gains
    L_joints: dict = field(default_factory=dict)  # the config's gain per joint
    L_c_naive: dict = field(default_factory=dict)  # (3.13) per joint with the smallest M_ii over the positions
    meets_naive: bool = False
    d: dict = field(default_factory=dict)  # d_i per joint, Nm s/rad
    worst_position: dict = field(default_factory=dict)  # where the bound L_c is reached
    weakest_position: dict = field(default_factory=dict)  # where the config's gains have the least margin
    weakest_eigenvalue: float = 0.0  # the smallest eigenvalue of sym(M L) - D there (> 0: the condition holds)
    positions: int = 0
    grid: str = ""
    model: str = ""
    verdict: str = ""
    set_point: dict = field(default_factory=dict)  # the bound at the set point q_ref and the joint that sets it

    def as_dict(self) -> dict:
        return asdict(self)


def joint_values(chain: rigid.Chain, i: int, points: int) -> np.ndarray:
    """``points`` equally spaced values of joint ``i`` over its range (a URDF's ``<limit>``, else ``[-pi, pi]``
    for a revolute joint and 0 for a prismatic one); one value where the range is a point."""
    lo, hi = chain.lower[i], chain.upper[i]
    if not np.isfinite(lo) or not np.isfinite(hi):
        lo, hi = (-np.pi, np.pi) if chain.kind[i] == rigid.REVOLUTE else (0.0, 0.0)
    return np.linspace(lo, hi, points) if hi > lo else np.array([lo])


def positions(chain: rigid.Chain, points: int = 13, max_grid: int = MAX_GRID) -> tuple[np.ndarray, str]:
    """The positions the bound is taken over (module docstring) and a sentence saying which."""
    n = chain.n
    ranges = []
    for i in range(n):
        if chain.parent[i] < 0:
            ranges.append(np.zeros(1))
            continue
        ranges.append(joint_values(chain, i, points))
    total = int(np.prod([len(r) for r in ranges]))
    if total <= max_grid:
        return np.array(list(product(*ranges))), f"a grid of {total} positions ({points} per moving joint)"
    rng = np.random.default_rng(0)
    lows, highs = np.array([r[0] for r in ranges]), np.array([r[-1] for r in ranges])
    corners = np.array(list(product(*[(r[0], r[-1]) for r in ranges])))[: max_grid // 2]
    q = lows + (highs - lows) * rng.random((max_grid - len(corners), n))
    return np.vstack([corners, q]), f"{max_grid} positions: the range's corners and uniform random ones (seed 0)"


def _sides(cfg) -> list[tuple[float, float, float, float]]:
    """Per joint ``(d_i`` of its positive side, of its negative side, their beta's): (3.13)'s numerator."""
    sides = []
    for j in (cfg.joint(i) for i in range(len(cfg.joint_names))):
        pos, neg = j.friction.sides()
        b_obs = j.observer_b()
        sides.append((critical_gain_side(pos.Fs, pos.Fc, pos.vs, pos.beta, 1.0, b_obs),
                      critical_gain_side(neg.Fs, neg.Fc, neg.vs, neg.beta, 1.0, b_obs), pos.beta, neg.beta))
    return sides


def critical_gain(cfg, points: int = 13) -> ArmCriticalGain:
    """The design rule of an arm config (module docstring)."""
    chain = robot.chain(cfg)
    desc = rigid.pack(chain)
    n = chain.n
    names = cfg.joint_names
    joints = [cfg.joint(i) for i in range(n)]
    sides = _sides(cfg)
    d_pos = np.array([s[0] for s in sides])
    d_neg = np.array([s[1] for s in sides])
    d = np.maximum(d_pos, d_neg)
    k = int(np.argmax(d))
    L = np.array([j.observer.L for j in joints])
    qs, grid = positions(chain, points)
    M = np.empty((n, n))
    best = {"pos": -np.inf, "neg": -np.inf, "both": -np.inf}
    worst_q = qs[0]
    weakest, weakest_q = np.inf, qs[0]
    diag_min = np.full(n, np.inf)
    sym_scale = np.diag(L)
    for q in qs:
        rigid.mass_matrix(desc, np.ascontiguousarray(q), M)
        for key, dd in (("pos", d_pos), ("neg", d_neg), ("both", d)):
            top = float(eigh(np.diag(dd), M, eigvals_only=True)[-1])
            if top > best[key]:
                best[key] = top
                if key == "both":
                    worst_q = q.copy()
        ML = M @ sym_scale
        low = float(np.linalg.eigvalsh(0.5 * (ML + ML.T) - np.diag(d))[0])
        if low < weakest:
            weakest, weakest_q = low, q.copy()
        diag_min = np.minimum(diag_min, np.diag(M))
    naive = d / diag_min
    L_c = best["both"]
    stable = weakest > 0.0
    meets_naive = bool(np.all(L > naive))
    res = ArmCriticalGain(
        L_c=L_c, L_c_positive=best["pos"], L_c_negative=best["neg"],
        eta_beta=eta_beta(sides[k][2] if d_pos[k] >= d_neg[k] else sides[k][3]),
        L=float(L.min()), margin=float(L.min() - L_c), observer_error_stable=bool(stable),
        L_joints=dict(zip(names, L.tolist(), strict=True)), L_c_naive=dict(zip(names, naive.tolist(), strict=True)),
        meets_naive=meets_naive, d=dict(zip(names, d.tolist(), strict=True)),
        worst_position=dict(zip(names, worst_q.tolist(), strict=True)),
        weakest_position=dict(zip(names, weakest_q.tolist(), strict=True)), weakest_eigenvalue=weakest,
        positions=len(qs), grid=grid, model=cfg.friction.label,
        set_point=bound_at(cfg, cfg.q_ref()).as_dict())
    if stable:
        res.verdict = ("sym(M L) - D > 0 at every position: the observer error decays near rest wherever the arm "
                       "is (a sufficient condition)")
    else:
        res.verdict = ("sym(M L) - D is not positive definite at some position: the sufficient condition fails "
                       "there" + ("; the naive per-joint rule (3.13) with M_ii holds but does not account for the "
                              "coupling through M^-1" if meets_naive else ""))
    return res


@dataclass
class PoseBound:
    """The bound for a common gain at one position, and which joint sets it."""

    position: dict  # {joint: q}
    L_c: float  # the largest generalised eigenvalue of (D, M(q)), 1/s
    mode: dict  # its eigenvector, scaled to a largest entry of 1 (the joints the critical error moves)
    setting_joint: str  # the joint whose friction, left out (d_i = 0), lowers the bound most
    without: dict  # {joint: the bound with that joint's d_i = 0}
    naive: dict  # {joint: d_i / M_ii(q)}: the one-link rule (3.13) with the diagonal
    felt: dict  # {joint: d_i (M^-1)_ii(q)}: the same with the inertia the joint feels when the others move freely

    def as_dict(self) -> dict:
        return asdict(self)


def bound_at(cfg, q) -> PoseBound:
    """The bound of the module docstring at the single position ``q`` (e.g. a robot's home pose), with the joint
    that sets it: the largest eigenvalue's mode, and the bound again with each joint's friction left out."""
    chain = robot.chain(cfg)
    n = chain.n
    names = list(cfg.joint_names)
    d = np.array([max(s[0], s[1]) for s in _sides(cfg)])
    M = np.empty((n, n))
    rigid.mass_matrix(rigid.pack(chain), np.ascontiguousarray(q, dtype=float), M)
    w, V = eigh(np.diag(d), M)
    v = V[:, -1] / V[np.argmax(np.abs(V[:, -1])), -1]
    without = {}
    for i in range(n):
        dd = d.copy()
        dd[i] = 0.0
        without[names[i]] = float(eigh(np.diag(dd), M, eigvals_only=True)[-1])
    Minv = np.linalg.inv(M)
    return PoseBound(position=dict(zip(names, map(float, q), strict=True)), L_c=float(w[-1]),
                     mode=dict(zip(names, v.tolist(), strict=True)),
                     setting_joint=min(without, key=without.get), without=without,
                     naive=dict(zip(names, (d / np.diag(M)).tolist(), strict=True)),
                     felt=dict(zip(names, (d * np.diag(Minv)).tolist(), strict=True)))
