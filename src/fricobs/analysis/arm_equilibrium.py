"""Rest sets of an arm with the switch friction model: the analogue of (5.8)-(5.10) for n joints.

Conditions
----------
At rest ``x2 = 0`` and ``x1``, ``xh`` are constant, so ``e = -xh`` and ``xh' = 0``. With the loop of
:mod:`fricobs.model.arm` (``xh' = L e + M^-1 (uc + gc - g - c(x1, xh) - B_obs xh)``) the observer is at rest iff

    (O)  M(x1) L xh + (N2 + B_obs) xh + c(x1, xh) = -N1 (x1 - q_ref) + gc(x1) - g(x1)

(``M L``, the mass matrix times the diagonal of gains: ``M^-1 (...) = L xh``; ``c(x1, xh)`` the Coriolis and
centrifugal torques at the velocity ``xh``, the observer's model term; ``gc = g`` with ``controller.gravity``,
else 0). Every joint is in its stick band (``x2 = 0``), so the switch model holds them all with no joint moving
(the set F of moving joints is empty): joint i must be held by ``h_i = tau_i = u_i - c_i(x1, 0) - g_i(x1)``,
and ``c(x1, 0) = 0`` (it is quadratic in the velocity). The plant is at rest iff

    (S)  -Fs_i^- <= h_i <= Fs_i^+  for every joint,    h = u - g(x1) = uc + fhat(xh) + gc(x1) - g(x1)

with ``uc = -N1 (x1 - q_ref) - N2 xh`` and ``Fs^+``, ``Fs^-`` the joint's static levels of its positive and
negative side (``|h_i|`` at most the level in the direction of ``h_i``). The compensation is rule (4.52):
``fhat_i = r_i g_c,i(xh_i) sgn(xh_i)`` for ``|xh_i| > eta``, and ``r_i Fs_c,i sgn(uc_i)`` in the band (``g_c``,
``Fs_c`` the compensation's own sets, ``compensation.model``, else the plant's). Then ``x2' = 0`` (the held
friction is ``f = h``) and ``xh' = 0``: the state ``[x1, 0, xh]`` stays. (O) put into (S):

    h = (M(x1) L + B_obs) xh + c(x1, xh) + fhat(xh)

the holding torque does not contain gravity; gravity moves the set through (O), the positions. For one joint
(``M = J``, ``c = g = 0``): ``h = (b_obs + L J) xh + r fc`` is (5.8), (O) is ``x1 = -(b_obs + L J + n2)/n1 xh``
(5.9), and for ``xh != 0`` (S) is (5.10) on the side of ``xh``.

Parameterisation
----------------
By the positions ``x1``. Given ``x1``, (O) is a quadratic system in ``xh``,
``A(x1) xh + c(x1, xh) = -N1 (x1 - q_ref) - (g - gc)(x1)``, ``A = M L + N2 + B_obs``, whose linear part is always
invertible (``A = (M + (N2 + B_obs) L^-1) L``: a positive definite matrix times a positive diagonal) and whose
Coriolis term is far below ``A xh`` at the set's estimates: its root near the linear solution ``A^-1 b`` is
unique and found by fixed-point iteration ``xh <- A^-1 (b - c(x1, xh))`` (contraction about
``2 |A^-1| |dc/dv| |xh|``; ``|c| / |A xh|`` is at most 6e-5 on the two-link example's set, 5e-3 on the three-link
one's). The quadratic's other real roots lie at ``|xh|`` of 1e2 to 1e5 rad/s in the example arms, where ``|h|``
exceeds the levels by 50 to 1e4 Nm (``N2 xh`` alone): a rest state there would need a position error of the order
of ``N2 |xh| / N1``, tens of radians; they are not computed. Given ``xh`` instead (the thesis's direction, (5.9)),
(O) fixes ``x1`` through ``N1 + d(M(x1) L xh + c + g - gc)/dx1``, which for a high observer gain and a weak PD is
not dominated by ``N1`` beyond small estimates (the two-link example's elbow row: ``d(M L xh)_2/dq2`` reaches
``n1 = 0.4`` at ``|xh_shoulder| = 0.031`` rad/s, 1.5 times the set's largest): over a box of ``xh``, which a
search must cover before it knows the set, ``x1(xh)`` folds, with several branches or none, and Newton failed on
6% of such a grid. So the set is ``{x1: (S) at xh(x1)}``.

The compensation is discontinuous where an estimate changes sign, on the surfaces ``xh_i(x1) = 0``. Between them
(signs ``sigma`` of ``xh``) it is one smooth branch, ``r g_c(|xh_i|) sigma_i``, continued to the surfaces by its
limit ``r Fs_c sigma_i``; on a branch every condition (``sigma_i xh_i >= 0`` and (S)) is smooth in ``x1``, which is
what the optimiser works on. The set is the union of the branches' pieces, closed: the band ``|xh_i| <= eta``
(a sliver of width ``2 eta`` in ``xh``) is where two pieces meet, and there rule (4.52) takes the side of ``uc_i``.
An extreme can lie on such a surface: it is then the limit of rest states whose estimate tends to 0 from its
branch's side (the loop's rule at the limit itself may take the other side).

Rest points: at ``xh = 0``, (O) is ``N1 (x1 - q_ref) + g(x1) - gc(x1) = 0``. With gravity compensated or absent
its one solution is ``x1* = q_ref``. Without compensation it is the PD's rest point against gravity; it is unique
when ``N1 + dg/dq`` is positive definite at every position (the gradient of the strongly convex
``(x1 - q_ref)' N1 (x1 - q_ref) / 2 + U(x1)``), which is checked over a grid of positions; otherwise every rest
point is searched by Newton from a grid of starts in the box ``|n1_i (x1_i - q_ref_i)| <= max |g_i|``, where all
lie, and each is the centre of its own piece of the set (several pieces may be one set: the extremes are taken
over all). At ``xh = 0`` the holding torque is ``h_i = r_i Fs_c,i sgn(uc_i)`` with ``uc = (g - gc)(x1*)``: a rest
state unless over-compensation (``r_i Fs_c,i > Fs_i``) meets a joint with ``uc_i != 0``.

With exact compensation (``r = 1``, the plant's own sets, ``beta = 1``) the set near the rest point is the
critical-gain condition again: on branch ``sigma``, ``sigma_i h_i - Fs_i = sigma_i (K xh)_i - s_i |xh_i| +
O(xh^2)`` with ``K = M L + B_obs`` and ``s_i = (Fs_i - Fc_i) / vs_i`` the Stribeck slope at zero; summing
``|xh_i|`` times these gives ``xh' (K - S) xh``, so where ``sym(K - S) = sym(M L) - D`` is positive definite
(:mod:`.arm_gain`) no ``xh != 0`` near the rest point satisfies (S). Below that bound the arm rests off its set
point even with ``r = 1``, in a thin cone at first (the test's two-link arm at 0.98 of the bound at its set point:
up to 0.025 rad).

Computation
-----------
Per rest point, positions tested with the loop's own rule: first a grid of :data:`GRID_POINTS` / 4 over a box of
the position errors (the extremes of the set's linear model, an LP per branch and joint with ``K``, ``A`` and
``dg/dq`` at the rest point and the friction levels' ranges, widened by a quarter; doubled on a side, up to four
times, while a rest state of the grid lies on that side's face); the positions on the segments from the rest point
to each LP's optimum, at the fractions :data:`TOWARD` of the way (seeds where a grid is coarse: four values per
joint for six joints); where the compensation is exact on a branch (its margin at the rest point is 0), the
positions along the ray into the thin cone of the exact-compensation remark (the branch's deepest direction of
``xh`` where the linearised tight conditions hold, an LP; :data:`RAY_POINTS` of them); then a grid of
:data:`GRID_POINTS` over the box of the rest states found (two coarse cells wider each side; 109 per joint for
two joints, 22 for three). For each objective (the position error ``x1_i - q_ref_i`` and ``xh_i`` of each joint,
down and up) the best rest state found on each branch, of the :data:`SEEDS` best branches within two grid cells of
the best, starts SLSQP (scipy) on that branch's smooth conditions; where ``n`` conditions are active at its
solution (a vertex: the generic case, the objective is linear in ``x1``) Newton on those ``n`` equations polishes
it to rounding. A refined point is kept only if it satisfies its branch's conditions (to 1e-12 Nm) and improves on
the positions tested, so a result is never worse than theirs. ``search.refinement_gain`` reports what the
refinement added per joint (about a grid cell: the set is pointed at its extremes); a grid of twice the points
gives the same extremes to 2e-14 on the example arms (the two-link, three-link and URDF ones, with and without
gravity compensation), which the tests check to 1e-9, and a position just beyond an extreme is not at rest.

For two joints the set is also mapped in the plane of the position errors: a square grid (:data:`MAP_POINTS`
per joint) over the extremes widened by 15% on each side, each position tested with the loop's own rule.

Refused with a message: smooth friction (no stiction: an arm at rest is at an equilibrium of the smooth loop, the
set point with gravity compensated, see ``stability``), a digital controller (``sampling:``), an adaptive
compensation and a drifting friction (their rest states are not those of a fixed loop).
"""

from __future__ import annotations

import itertools
import math
from dataclasses import asdict, dataclass, field

import numpy as np

from .. import params as P
from ..errors import UserError
from ..model import rigid, robot
from .arm_gain import joint_values

GRID_POINTS = 12_000
"""Positions of the fine grid around one rest point (module docstring, 'Computation')."""
MAX_AXIS = 2001  # grid values per joint at most (one joint)
SEEDS = 3  # branches refined per objective
TOWARD = (1.0, 0.97, 0.9, 0.8, 0.65, 0.5, 0.3, 0.1)  # fractions of the way to each corner of the linear model
RAY_POINTS = 200  # positions per ray into a cone of exact compensation (_Piece._rays)
MAP_POINTS = 61
"""Points per joint of the two-joint map in the plane of the position errors."""
GROWTH = 4  # times the box may be doubled
NEWTON = 60  # iterations of a Newton solve at most
GRID_RTOL = 1e-12  # of a grid point's estimate (the refinement and the map solve (O) to rounding)
FEASIBLE_TOL = 1e-12  # Nm: how far a refined point may be outside (S) (SLSQP's own tolerance)
STARTS = 5  # Newton starts per joint of the search for the gravity rest points (at most MAX_STARTS in all)
MAX_STARTS = 500
POSITION_GRID = 13  # positions per joint of the uniqueness check of the gravity rest point
MAX_POSITIONS = 20_000


@dataclass
class ArmRestSet:
    """The rest set of an arm (module docstring); the one-link command's keys first, per joint by name."""

    empty: bool  # True if the set has no rest state with xh != 0 (only its rest points)
    xh_min: dict
    xh_max: dict
    x1_min: dict  # positions (rad or m)
    x1_max: dict
    x1_per_xh: list  # -d x1 / d xh at the (first) rest point, rows per joint: (5.9)'s slope for one joint
    r: dict
    L: dict
    model: str
    note: str
    error_min: dict = field(default_factory=dict)  # position errors x1 - q_ref
    error_max: dict = field(default_factory=dict)
    max_abs_error: dict = field(default_factory=dict)
    worst_joint: str = ""
    worst_error: float = 0.0
    q_ref: dict = field(default_factory=dict)
    gravity: str = "none"  # none, compensated, uncompensated
    rest_points: list = field(default_factory=list)  # x1* per piece ({joint: position})
    unique_rest_point: bool = True
    gravity_stiffness_margin: float | None = None  # min eigenvalue of N1 + dg/dq over the positions
    contains_set_point: bool = True
    set_point_margin: float = 0.0  # max_i (|h_i| - level_i) at x1 = q_ref (<= 0: a rest state)
    extreme_states: dict = field(default_factory=dict)  # {joint: {min, max: {x1, xh, branch}}} of the error
    pieces: list = field(default_factory=list)  # per rest point: its own error extremes
    search: dict = field(default_factory=dict)
    map: dict | None = None
    output: str | None = None
    arrays: dict | None = field(default=None, repr=False)  # the map's arrays (error_map); not in as_dict

    def as_dict(self) -> dict:
        return asdict(self, dict_factory=lambda items: {k: v for k, v in items if k != "arrays"})


def check(cfg) -> None:
    """Refuse an arm whose rest states this analysis does not cover (module docstring)."""
    if cfg.friction.model == "smooth":
        raise UserError(f"{cfg.source}: friction.model: equilibrium-set of an arm needs the switch model "
                        "(friction.model: nonsmooth, treatment: switch): smooth friction (3.1) has no stiction, so "
                        "the arm comes to rest only at an equilibrium of the smooth loop (the set point, with gravity "
                        "compensated), not in a set; see stability")
    if cfg.sampling is not None:
        raise UserError(f"{cfg.source}: sampling: equilibrium-set covers an arm's continuous loop; the digital "
                        "controller's rest states depend on its quantised positions and samples: simulate it")
    if cfg.compensation.adapt is not None or any(c.adapt is not None for *_, c in cfg._joint_sections):
        raise UserError(f"{cfg.source}: compensation.adapt: equilibrium-set covers a fixed compensation; an "
                        "adaptive one moves its levels while the arm rests: simulate it")
    if any(fr.drift is not None for fr, *_ in cfg._joint_sections):
        raise UserError(f"{cfg.source}: friction.drift: equilibrium-set covers fixed friction levels: simulate a "
                        "drifting friction")


class Rest:
    """The rest conditions (O) and (S) of an arm config (module docstring)."""

    def __init__(self, cfg):
        check(cfg)
        self.chain = robot.chain(cfg)
        self.desc = rigid.pack(self.chain)
        self.names = tuple(cfg.joint_names)
        n = self.n = self.chain.n
        rec = robot.records(cfg, self.chain)
        self.n1, self.n2, self.L, self.r = rec[:, P.N1], rec[:, P.N2], rec[:, P.L], rec[:, P.R]
        self.bo, self.eta = rec[:, P.B_OBS], rec[:, P.ETA]
        self.fs_pos, self.fs_neg = rec[:, P.POS + P.FS], rec[:, P.NEG + P.FS]
        self.comp = {side: tuple(rec[:, off + k] for k in (P.FS, P.FC, P.VS, P.BETA))
                     for side, off in ((1, P.CPOS), (-1, P.CNEG))}
        self._sets = {side: [tuple(float(a[i]) for a in sets) for i in range(n)] for side, sets in self.comp.items()}
        self.q_ref = np.array(cfg.q_ref(), dtype=float)
        self.gcomp = bool(cfg.controller.gravity)
        self.has_gravity = bool(np.any(self.desc[rigid.GRAVITY:rigid.GRAVITY + 3] != 0.0))
        self.uncompensated = self.has_gravity and not self.gcomp
        self._M, self._c1, self._c2, self._g = np.empty((n, n)), np.empty(n), np.empty(n), np.empty(n)
        self._zero = np.zeros(n)
        self._diag = np.diag_indices(n)

    # ------------------------------------------------------------------ the rigid-body terms and (O), (S)
    def terms(self, x1, v):
        """``M(x1)``, ``c(x1, v)``, ``g(x1)`` (copies)."""
        rigid.arm_terms(self.desc, np.ascontiguousarray(x1, dtype=float), np.ascontiguousarray(v, dtype=float),
                        self._zero, self._M, self._c1, self._c2, self._g)
        return self._M.copy(), self._c1.copy(), self._g.copy()

    def _nonlinear(self, x1, xh):
        """The terms of (O) that are not ``N1 (x1 - q_ref)``: ``M L xh + (N2 + B_obs) xh + c + g - gc``."""
        M, c, g = self.terms(x1, xh)
        out = M @ (self.L * xh) + (self.n2 + self.bo) * xh + c
        return out if not self.uncompensated else out + g

    def observer_residual(self, x1, xh):
        """(O) as ``lhs - rhs``, Nm: zero where the observer is at rest."""
        return self.n1 * (x1 - self.q_ref) + self._nonlinear(x1, xh)

    def jacobian_x1(self, x1, xh):
        """``d(O)/d x1``: ``N1`` plus forward differences of the other terms (relative steps 1e-7)."""
        base = self._nonlinear(x1, xh)
        J = np.diag(self.n1).astype(float)
        for j in range(self.n):
            step = 1e-7 * max(1.0, abs(x1[j]))
            xp = x1.copy()
            xp[j] += step
            J[:, j] += (self._nonlinear(xp, xh) - base) / step
        return J

    def xh_of(self, x1, rtol: float = 4e-16):
        """The estimate where (O) holds at the position ``x1``: the root of the quadratic system near the linear
        solution (fixed-point iteration on the Coriolis term, to ``rtol``); None if it does not converge."""
        x1 = np.ascontiguousarray(x1, dtype=float)
        rigid.arm_terms(self.desc, x1, self._zero, self._zero, self._M, self._c1, self._c2, self._g)
        A = self._M * self.L[None, :]
        A[self._diag] += self.n2 + self.bo
        Ainv = np.linalg.inv(A)
        b = -self.n1 * (x1 - self.q_ref)
        if self.uncompensated:
            b -= self._g
        xh = Ainv @ b
        tol = rtol * rtol
        with np.errstate(over="ignore", invalid="ignore"):
            for _ in range(NEWTON):
                rigid.arm_terms(self.desc, x1, xh, self._zero, self._M, self._c1, self._c2, self._g)
                new = Ainv @ (b - self._c1)
                d = new - xh
                size = float(d @ d)
                xh = new
                if size <= tol * float(xh @ xh):
                    return xh
                if not size < math.inf:
                    return None
        return None

    def compensation(self, xh, uc, sigma=None):
        """``fhat``: rule (4.52) (``sigma`` None), or the branch of orthant ``sigma`` continued to its faces."""
        out = np.empty(self.n)
        for i in range(self.n):
            v = float(xh[i])
            if sigma is not None:
                side = sigma[i]
            elif abs(v) > self.eta[i]:
                side = 1.0 if v > 0.0 else -1.0
            else:  # the band: the static level in the direction of uc
                side = 0.0 if uc[i] == 0.0 else (1.0 if uc[i] > 0.0 else -1.0)
                out[i] = self.r[i] * self._sets[1 if side >= 0.0 else -1][i][0] * side
                continue
            Fs, Fc, vs, beta = self._sets[1 if side > 0 else -1][i]
            t = abs(v) / vs
            if beta != 1.0:
                t = t ** beta
            out[i] = self.r[i] * (Fc + (Fs - Fc) * math.exp(-t)) * side
        return out

    def holding(self, x1, xh, sigma=None):
        """``h = uc + fhat + gc - g``: the torque each joint's friction must hold at the rest state (S)."""
        uc = -self.n1 * (x1 - self.q_ref) - self.n2 * xh
        h = uc + self.compensation(xh, uc, sigma)
        if self.uncompensated:
            h = h - self.terms(x1, self._zero)[2]
        return h

    def margins(self, h):
        """``|h_i|`` minus the static level in the direction of ``h_i``, per joint (<= 0: held)."""
        return np.maximum(h - self.fs_pos, -self.fs_neg - h)

    def conditions(self, x1, xh):
        """``(residual of (O), margins of (S))`` at the state ``[x1, 0, xh]`` with the loop's own rule."""
        x1, xh = np.asarray(x1, dtype=float), np.asarray(xh, dtype=float)
        return self.observer_residual(x1, xh), self.margins(self.holding(x1, xh))

    def member(self, x1, rtol: float = 4e-16):
        """``(margin, xh)`` of the position ``x1``: the largest margin of (S) at the estimate (O) gives there
        (<= 0: a rest state), ``inf`` where (O) has no near root (``rtol``: of the estimate)."""
        x1 = np.asarray(x1, dtype=float)
        xh = self.xh_of(x1, rtol)
        if xh is None:
            return math.inf, None
        return float(np.max(self.margins(self.holding(x1, xh)))), xh

    # ------------------------------------------------------------------ rest points (xh = 0)
    def _positions(self):
        """Positions of every joint (the root's too: gravity depends on it) over their ranges."""
        ranges = [joint_values(self.chain, i, POSITION_GRID) for i in range(self.n)]
        total = int(np.prod([len(r) for r in ranges]))
        if total <= MAX_POSITIONS:
            return np.array(list(itertools.product(*ranges)))
        rng = np.random.default_rng(0)
        lows, highs = np.array([r[0] for r in ranges]), np.array([r[-1] for r in ranges])
        return lows + (highs - lows) * rng.random((MAX_POSITIONS, self.n))

    def rest_points(self):
        """``(points, unique, margin)``: the solutions of (O) at ``xh = 0``, nearest the set point first (module
        docstring); ``margin`` the smallest eigenvalue of ``N1 + dg/dq`` over the positions (None without
        uncompensated gravity)."""
        if not self.uncompensated:
            return [self.q_ref.copy()], True, None
        low, gmax = math.inf, np.zeros(self.n)
        for q in self._positions():
            G = np.empty((self.n, self.n))
            g0 = self.terms(q, self._zero)[2]
            gmax = np.maximum(gmax, np.abs(g0))
            for j in range(self.n):
                step = 1e-6 * max(1.0, abs(q[j]))
                qp, qm = q.copy(), q.copy()
                qp[j] += step
                qm[j] -= step
                G[:, j] = (self.terms(qp, self._zero)[2] - self.terms(qm, self._zero)[2]) / (2.0 * step)
            low = min(low, float(np.linalg.eigvalsh(np.diag(self.n1) + 0.5 * (G + G.T))[0]))
        unique = low > 0.0
        zero = np.zeros(self.n)
        if unique:
            starts = [self.q_ref]
        else:
            half = 1.05 * gmax / self.n1
            axes = [np.linspace(q - h, q + h, STARTS) for q, h in zip(self.q_ref, half, strict=True)]
            if STARTS ** self.n <= MAX_STARTS:
                starts = [self.q_ref] + [np.array(s) for s in itertools.product(*axes)]
            else:
                rng = np.random.default_rng(0)
                starts = [self.q_ref] + list(self.q_ref + half * (2.0 * rng.random((MAX_STARTS, self.n)) - 1.0))
        found: list[np.ndarray] = []
        for s in starts:
            x = self._damped(zero, s)
            if x is not None and not any(np.max(np.abs(x - f)) < 1e-7 for f in found):
                found.append(x)
        if not found:
            raise UserError("equilibrium-set: no rest point of the PD against gravity (N1 (x1 - q_ref) + g(x1) = 0) "
                            "found; the arm's rest set is empty")
        found.sort(key=lambda x: float(np.linalg.norm(x - self.q_ref)))
        return found, unique, low

    def _damped(self, xh, start):
        """Newton on (O) in ``x1`` with a backtracking step (the starts of the gravity rest points); None if it
        does not reach a root (the step stalls)."""
        x1 = np.array(start, dtype=float)
        F = self.observer_residual(x1, xh)
        scale = float(np.max(self.n1)) * max(1.0, float(np.max(np.abs(x1))))
        for _ in range(NEWTON):
            try:
                step = np.linalg.solve(self.jacobian_x1(x1, xh), F)
            except np.linalg.LinAlgError:
                return None
            t = 1.0
            norm = float(np.linalg.norm(F))
            while t >= 1.0 / 1024.0:
                trial = x1 - t * step
                Ft = self.observer_residual(trial, xh)
                if np.linalg.norm(Ft) <= (1.0 - 0.5 * t) * norm:
                    break
                t *= 0.5
            else:  # no descent: converged to rounding, or stalled away from a root
                break
            x1, F = trial, Ft
            if not np.all(np.isfinite(x1)):
                return None
            if np.max(np.abs(t * step)) <= 4e-16 * max(1.0, float(np.max(np.abs(x1)))):
                break
        return x1 if np.max(np.abs(F)) <= 1e-12 * scale else None

    # ------------------------------------------------------------------ the set around one rest point
    def linear_box(self, x1s, slope):
        """``(lo, hi, corners)``: the position errors' range of the set's linear model at the rest point ``x1s``
        (module docstring, 'Computation'): per orthant of ``xh`` the extremes of ``x1 - q_ref = x1s - q_ref - slope
        xh`` subject to ``K xh = h - fhat`` with ``h`` within its levels and ``fhat`` on its branch (``K = M L +
        B_obs`` at ``x1s``, the Coriolis term dropped); ``corners``: the position errors where the LPs reach them."""
        from scipy.optimize import linprog

        n = self.n
        M, _, _ = self.terms(x1s, self._zero)
        K = M * self.L[None, :] + np.diag(self.bo)
        r = np.abs(self.r)
        gmin = {s: np.minimum(self.comp[s][0], self.comp[s][1]) for s in (1, -1)}
        gmax = {s: np.maximum(self.comp[s][0], self.comp[s][1]) for s in (1, -1)}
        d0 = x1s - self.q_ref
        lo, hi = d0.copy(), d0.copy()
        corners = []
        for sigma in itertools.product((1.0, -1.0), repeat=n):
            sig = np.array(sigma)
            low = np.where(sig > 0, -self.fs_neg - r * gmax[1], -self.fs_neg + r * gmin[-1])
            high = np.where(sig > 0, self.fs_pos - r * gmin[1], self.fs_pos + r * gmax[-1])
            A_ub, b_ub = np.vstack([K, -K]), np.concatenate([high, -low])
            bounds = [(0.0, None) if v > 0 else (None, 0.0) for v in sigma]
            for j in range(n):
                for direction in (1.0, -1.0):
                    res = linprog(-direction * slope[j], A_ub=A_ub, b_ub=b_ub, bounds=bounds, method="highs")
                    if res.status != 0:
                        continue
                    value = d0[j] + direction * res.fun  # d0 - slope xh at the optimum
                    lo[j], hi[j] = min(lo[j], value), max(hi[j], value)
                    corners.append(d0 - slope @ res.x)
        return lo, hi, corners


@dataclass
class _Point:
    """A rest state: its position, estimate, branch of the compensation and an objective's value."""

    x1: np.ndarray
    xh: np.ndarray
    sigma: tuple
    value: float


def _objectives(n: int):
    """(name, joint, sign): the error and the estimate of each joint, down (-1) and up (+1)."""
    return [(what, k, sign) for k in range(n) for what in ("error", "xh") for sign in (-1.0, 1.0)]


def _signs(xh) -> tuple:
    return tuple(1.0 if v >= 0.0 else -1.0 for v in xh)


class _Piece:
    """The set around one rest point: a grid of positions, then the refined extremes (module docstring)."""

    def __init__(self, rest: Rest, x1s: np.ndarray):
        self.rest, self.x1s = rest, np.asarray(x1s, dtype=float)
        n = rest.n
        zero = np.zeros(n)
        J0 = rest.jacobian_x1(self.x1s, zero)
        M, _, _ = rest.terms(self.x1s, zero)
        self.slope = np.linalg.solve(J0, M * rest.L[None, :] + np.diag(rest.n2 + rest.bo))  # -d x1 / d xh
        self.per_axis = int(min(MAX_AXIS, max(3, math.floor(GRID_POINTS ** (1.0 / n)))))
        coarse = int(min(MAX_AXIS, max(3, math.floor((GRID_POINTS / 4) ** (1.0 / n)))))
        lo, hi, corners = rest.linear_box(self.x1s, self.slope)
        d0 = self.x1s - rest.q_ref
        widest = max(float(np.max(hi - lo)), 1e-6)
        # the first box: a quarter more than the linear model on each side, at least 1e-3 of the widest side
        lo = d0 - np.maximum(1.25 * (d0 - lo), 1e-3 * widest)
        hi = d0 + np.maximum(1.25 * (hi - d0), 1e-3 * widest)
        self.grown = 0
        self.limited = False
        for grown in range(GROWTH + 1):
            first = self._grid(lo, hi, coarse)
            faces = self._faces(first, coarse)
            if not np.any(faces):
                break
            if grown == GROWTH:
                self.limited = True
                break
            # widen the sides the set reaches, doubling their distance from the rest point
            low_face, high_face = faces.T  # per joint: the set reaches the box's lower, upper side
            lo = np.where(low_face, d0 - 2.0 * (d0 - lo), lo)
            hi = np.where(high_face, d0 + 2.0 * (hi - d0), hi)
            self.grown = grown + 1
        self.lo, self.hi = lo, hi
        parts = [first]
        rays = self._rays()
        if rays is not None:
            parts.append(rays)
        if corners:
            parts.append(self._toward(np.array(corners), d0))
        ok = np.concatenate([p["ok"] for p in parts])
        errors = np.vstack([p["error"] for p in parts])
        if np.any(ok):  # the second grid: the first grid's feasible points' box, two of its cells wider each side
            cell = (hi - lo) / (coarse - 1)
            flo = np.maximum(errors[ok].min(axis=0) - 2.0 * cell, lo)
            fhi = np.minimum(errors[ok].max(axis=0) + 2.0 * cell, hi)
            parts.append(self._grid(flo, fhi, self.per_axis))
            self.cell = (fhi - flo) / (self.per_axis - 1)
        else:
            self.cell = (hi - lo) / (coarse - 1)
        self.error = np.vstack([p["error"] for p in parts])
        self.xh = np.vstack([p["xh"] for p in parts])
        self.ok = np.concatenate([p["ok"] for p in parts])
        self.unresolved = int(sum(np.count_nonzero(~np.isfinite(p["margin"])) for p in parts))
        self.scale = np.maximum(hi - lo, 1e-300) / 2.0
        feasible_xh = np.abs(self.xh[self.ok]) if np.any(self.ok) else np.abs(self.xh)
        self.xh_scale = np.maximum(np.max(feasible_xh, axis=0), 1e-12)
        self.face_tol = 1e-12 * float(np.max(self.xh_scale))  # rad/s: an estimate this close to 0 is on a face

    def _rays(self) -> dict | None:
        """Positions along the rays from the rest point into the cones of ``xh`` where (S) holds to first order
        though it is tight at the rest point (``r_i Fs_c,i = Fs_i``: exact compensation), which a grid can miss
        (module docstring, 'Computation'); None if there are none."""
        from scipy.optimize import linprog

        rest, n = self.rest, self.rest.n
        M, _, _ = rest.terms(self.x1s, np.zeros(n))
        K = M * rest.L[None, :] + np.diag(rest.bo)
        d0 = self.x1s - rest.q_ref
        errors = []
        for sigma in itertools.product((1.0, -1.0), repeat=n):
            sig = np.array(sigma)
            side = {1.0: 1, -1.0: -1}
            Fs_c = np.array([rest.comp[side[v]][0][i] for i, v in enumerate(sigma)])
            Fc_c = np.array([rest.comp[side[v]][1][i] for i, v in enumerate(sigma)])
            vs_c = np.array([rest.comp[side[v]][2][i] for i, v in enumerate(sigma)])
            beta = np.array([rest.comp[side[v]][3][i] for i, v in enumerate(sigma)])
            level = np.where(sig > 0, rest.fs_pos, rest.fs_neg)
            m0 = rest.r * Fs_c - level  # (S)'s margin at xh -> 0 on the branch (there h = fhat, with gravity too)
            if np.any(m0 > 1e-12 * level):
                continue
            tight = np.abs(m0) <= 1e-12 * level
            if not np.any(tight):
                continue  # every condition slack: a neighbourhood of the rest point is in the set, the grid sees it
            slope0 = np.where(beta == 1.0, rest.r * (Fs_c - Fc_c) / vs_c, 0.0)  # the branch's Stribeck slope at 0
            G = sig[:, None] * K * sig[None, :] - np.diag(slope0)  # sigma_i (K d)_i - s_i |d_i| in y = sigma d
            rows = np.flatnonzero(tight)
            # maximise t: (G y)_i + t <= 0 on the tight conditions, y >= 0, sum y = 1
            A_ub = np.hstack([G[rows], np.ones((len(rows), 1))])
            res = linprog(np.r_[np.zeros(n), -1.0], A_ub=A_ub, b_ub=np.zeros(len(rows)),
                          A_eq=np.r_[np.ones(n), 0.0][None, :], b_eq=[1.0],
                          bounds=[(0.0, None)] * n + [(None, 1.0)], method="highs")
            if res.status != 0 or -res.fun <= 0.0:
                continue
            direction = sig * res.x[:n]
            reach = float(np.min((self.hi - self.lo) / np.maximum(np.abs(self.slope @ direction), 1e-300)))
            for eps in np.geomspace(1e-9 * reach, reach, RAY_POINTS):
                errors.append(d0 - self.slope @ (eps * direction))
        if not errors:
            return None
        return self._points(np.array(errors))

    def _toward(self, corners, d0) -> dict:
        """The positions on the segments from the rest point to the linear model's extremes, at the fractions
        :data:`TOWARD` of the way (the first at rest on each is what matters: a seed where a coarse grid has none,
        as for six joints)."""
        return self._points(np.array([d0 + t * (c - d0) for c in corners for t in TOWARD]))

    def _grid(self, lo, hi, k) -> dict:
        """Every position of a grid of ``k`` errors per joint over ``[lo, hi]`` tested: ``error``, ``xh``,
        ``margin`` (``inf`` where (O) has no near root), ``ok``, ``index`` (the grid indices)."""
        n = self.rest.n
        axes = [np.linspace(lo[j], hi[j], k) for j in range(n)]
        index = np.array(list(itertools.product(range(k), repeat=n)))
        part = self._points(np.column_stack([axes[j][index[:, j]] for j in range(n)]))
        part["index"] = index
        return part

    def _points(self, errors) -> dict:
        """The positions ``q_ref + errors`` tested: ``error``, ``xh``, ``margin`` (``inf`` where (O) has no near
        root), ``ok``."""
        rest, n = self.rest, self.rest.n
        xh = np.zeros((len(errors), n))
        margin = np.full(len(errors), np.inf)
        for p, d in enumerate(errors):
            m, v = rest.member(rest.q_ref + d, GRID_RTOL)
            margin[p] = m
            if v is not None:
                xh[p] = v
        return {"error": errors, "xh": xh, "margin": margin, "ok": margin <= 0.0}

    @staticmethod
    def _faces(part: dict, k: int) -> np.ndarray:
        """``(n, 2)``: whether a feasible grid point lies on the box's low and high face of each joint."""
        ok, index = part["ok"], part["index"]
        return np.array([[bool(np.any(ok & (index[:, j] == 0))), bool(np.any(ok & (index[:, j] == k - 1)))]
                         for j in range(index.shape[1])])

    @property
    def empty(self) -> bool:
        """No rest state with ``xh != 0`` on the grid (nor, then, refined from it)."""
        return not bool(np.any(self.ok & np.any(self.xh != 0.0, axis=1)))

    @property
    def box_limited(self) -> bool:
        return self.limited

    def value(self, what, k, x1, xh) -> float:
        return float(x1[k] - self.rest.q_ref[k]) if what == "error" else float(xh[k])

    def point(self, x1, xh, sigma, what, k, sign) -> _Point:
        return _Point(np.array(x1, dtype=float), np.array(xh, dtype=float), tuple(sigma),
                      sign * self.value(what, k, x1, xh))

    def seeds(self, what, k, sign):
        """The best feasible grid points for an objective, one per branch ``sigma`` of the compensation (the
        signs of ``xh``), best first: ``[(value, index)]``."""
        col = self.error[:, k] if what == "error" else self.xh[:, k]
        best: dict = {}
        for i in np.flatnonzero(self.ok):
            s = _signs(self.xh[i])
            v = sign * col[i]
            if s not in best or v > best[s][0]:
                best[s] = (float(v), int(i))
        return sorted(best.values(), reverse=True)

    def cells(self, what, k) -> float:
        """How much an objective changes across two grid cells (which seeds are worth refining)."""
        cell = self.cell
        if what == "error":
            return 2.0 * float(cell[k])
        return 2.0 * 1.5 * float(np.sum(np.abs(np.linalg.solve(self.slope, np.diag(cell)))[k]))

    def refine(self, what, k, sign, index):
        """``(point, vertex)``: SLSQP from the grid point ``index`` on the conditions of its branch ``sigma``
        (``sigma_i xh_i >= 0`` and (S) with ``fhat`` on the branch), then Newton on the ``n`` active conditions
        where there are ``n`` (``vertex``)."""
        from scipy.optimize import minimize

        rest, n = self.rest, self.rest.n
        sigma = _signs(self.xh[index])
        sig = np.array(sigma)
        d_ref = self.error[index]
        cache: dict = {}

        def solve(z):
            key = z.tobytes()
            if key not in cache:
                x1 = rest.q_ref + d_ref + z * self.scale
                xh = rest.xh_of(x1)
                cache[key] = None if xh is None else (x1, xh, rest.holding(x1, xh, sig))
            return cache[key]

        spread = float(self.scale[k]) if what == "error" else float(self.xh_scale[k])

        def objective(z):
            s = solve(z)
            return 1e3 if s is None else -sign * self.value(what, k, s[0], s[1]) / spread

        def constraints(z):
            s = solve(z)
            if s is None:
                return -np.ones(3 * n)
            x1, xh, h = s
            return np.concatenate([sig * xh / self.xh_scale, (rest.fs_pos - h) / rest.fs_pos,
                                   (h + rest.fs_neg) / rest.fs_neg])

        start = self.point(rest.q_ref + d_ref, self.xh[index], sigma, what, k, sign)
        best = start
        try:
            width = self.hi - self.lo  # within the box widened by its width on each side
            bounds = list(zip((self.lo - width - d_ref) / self.scale, (self.hi + width - d_ref) / self.scale,
                              strict=True))
            res = minimize(objective, np.zeros(n), method="SLSQP", bounds=bounds,
                           constraints=[{"type": "ineq", "fun": constraints}], options={"ftol": 1e-15, "maxiter": 200})
        except (ValueError, np.linalg.LinAlgError):
            return best, False
        s = solve(res.x)
        if s is not None and self._holds(s[1], s[2], sig):
            cand = self.point(s[0], s[1], sigma, what, k, sign)
            if cand.value > best.value:
                best = cand
        polished = self._polish(rest.q_ref + d_ref + res.x * self.scale, sig, what, k, sign)
        if polished is not None and polished.value >= best.value - 1e-9 * spread:
            best = polished
        return best, polished is not None

    def _holds(self, xh, h, sig) -> bool:
        """On the branch (to rounding of the estimates) and within (S)."""
        return bool(np.all(sig * xh >= -self.face_tol) and np.max(self.rest.margins(h)) <= FEASIBLE_TOL)

    def _polish(self, x1, sig, what, k, sign):
        """Newton in ``x1`` on the ``n`` conditions active at ``x1`` (``xh_i = 0``, ``h_i`` at a level); None if
        fewer or more are active or the result leaves the branch."""
        rest, n = self.rest, self.rest.n
        xh = rest.xh_of(x1)
        if xh is None:
            return None
        h = rest.holding(x1, xh, sig)
        active = []  # (kind, joint, target): kind 0 an estimate at zero, 1 a holding torque at a level
        for i in range(n):
            if abs(xh[i]) <= 1e-7 * self.xh_scale[i]:
                active.append((0, i, 0.0))
            if rest.fs_pos[i] - h[i] <= 1e-7 * rest.fs_pos[i]:
                active.append((1, i, rest.fs_pos[i]))
            elif h[i] + rest.fs_neg[i] <= 1e-7 * rest.fs_neg[i]:
                active.append((1, i, -rest.fs_neg[i]))
        if len(active) != n:
            return None

        def equations(x):
            v = rest.xh_of(x)
            if v is None:
                return None, None
            hh = rest.holding(x, v, sig)
            return np.array([(v[i] if kind == 0 else hh[i]) - target for kind, i, target in active]), v

        x = np.array(x1, dtype=float)
        for _ in range(NEWTON):
            F, _ = equations(x)
            if F is None:
                return None
            J = np.empty((n, n))
            for j in range(n):
                step = 1e-7 * max(abs(x[j]), float(self.scale[j]))
                xp = x.copy()
                xp[j] += step
                Fp, _ = equations(xp)
                if Fp is None:
                    return None
                J[:, j] = (Fp - F) / step
            try:
                dx = np.linalg.solve(J, F)
            except np.linalg.LinAlgError:
                return None
            x = x - dx
            if np.max(np.abs(dx)) <= 4e-16 * max(1.0, float(np.max(np.abs(x)))):
                break
        v = rest.xh_of(x)
        if v is None:
            return None
        for kind, i, _ in active:  # an estimate polished to zero sits on the branch's face
            if kind == 0 and abs(v[i]) <= self.face_tol:
                v[i] = 0.0
        if not self._holds(v, rest.holding(x, v, sig), sig):
            return None
        return self.point(x, v, tuple(sig), what, k, sign)


def _joints(names, values) -> dict:
    return {name: float(v) for name, v in zip(names, values, strict=True)}


def equilibrium_set(cfg, map_points: int = MAP_POINTS) -> ArmRestSet:
    """The rest set of the arm of ``cfg`` (module docstring); for two joints with its map (``map_points`` per
    joint; 0: none). The map's arrays are kept on the result as ``arrays`` (not in :meth:`ArmRestSet.as_dict`)."""
    rest = Rest(cfg)
    n, names, q = rest.n, rest.names, rest.q_ref
    points, unique, stiffness = rest.rest_points()
    pieces = [_Piece(rest, x1s) for x1s in points]
    zero = np.zeros(n)
    best: dict = {}
    gain: dict = {}
    refined = vertices = 0
    for what, k, sign in _objectives(n):
        candidates = []  # (point, (piece, grid index) or None for a rest point)
        for piece in pieces:
            if np.all(rest.margins(rest.holding(piece.x1s, zero)) <= 0.0):  # (S) at the rest point, the loop's rule
                candidates.append((piece.point(piece.x1s, zero, _signs(zero), what, k, sign), None))
            for _, index in piece.seeds(what, k, sign)[:SEEDS]:
                candidates.append((piece.point(q + piece.error[index], piece.xh[index], _signs(piece.xh[index]), what,
                                               k, sign), (piece, index)))
        if not candidates:
            continue
        grid_value = max(c[0].value for c in candidates)
        top = max(candidates, key=lambda c: c[0].value)[0]
        for point, origin in candidates:
            if origin is None or point.value < grid_value - origin[0].cells(what, k):
                continue
            cand, vertex = origin[0].refine(what, k, sign, origin[1])
            refined += 1
            vertices += int(vertex)
            if cand.value > top.value:
                top = cand
        best[(what, k, sign)] = top
        gain[(what, k, sign)] = top.value - grid_value
    if not best:
        raise UserError(f"{cfg.source}: equilibrium-set: the arm has no rest state: (S) fails at every rest point "
                        "and around it (over-compensation against gravity)")

    def ext(what, k, sign):
        return sign * best[(what, k, sign)].value

    err_min = np.array([ext("error", k, -1.0) for k in range(n)])
    err_max = np.array([ext("error", k, 1.0) for k in range(n)])
    xh_min = [ext("xh", k, -1.0) for k in range(n)]
    xh_max = [ext("xh", k, 1.0) for k in range(n)]
    max_abs = np.maximum(np.abs(err_min), np.abs(err_max))
    worst = int(np.argmax(max_abs))
    empty = all(p.empty for p in pieces)
    set_margin, _ = rest.member(q)
    gravity = "none" if not rest.has_gravity else ("compensated" if rest.gcomp else "uncompensated")
    extreme_states = {}
    for k in range(n):
        extreme_states[names[k]] = {}
        for side, s in (("min", -1.0), ("max", 1.0)):
            p = best[("error", k, s)]
            extreme_states[names[k]][side] = {"x1": [float(v) for v in p.x1], "xh": [float(v) for v in p.xh],
                                              "branch": [float(v) for v in p.sigma]}
    piece_rows = []
    for piece in pieces:
        row = {"rest_point": _joints(names, piece.x1s), "empty": piece.empty, "positions": int(len(piece.ok)),
               "at_rest": int(np.count_nonzero(piece.ok)), "box_doublings": piece.grown,
               "unresolved": piece.unresolved,
               "box": {name: [float(a), float(b)] for name, a, b in zip(names, piece.lo, piece.hi, strict=True)}}
        if np.any(piece.ok):
            row["tested_error_min"] = _joints(names, piece.error[piece.ok].min(axis=0))
            row["tested_error_max"] = _joints(names, piece.error[piece.ok].max(axis=0))
        piece_rows.append(row)
    search = {
        "points_per_axis": pieces[0].per_axis,
        "positions": int(sum(len(p.ok) for p in pieces)),
        "at_rest": int(sum(np.count_nonzero(p.ok) for p in pieces)),
        "refined": refined, "vertices": vertices,
        "refinement_gain": {names[k]: {"min": float(gain.get(("error", k, -1.0), 0.0)),
                                 "max": float(gain.get(("error", k, 1.0), 0.0))} for k in range(n)},
        "box_limited": any(p.box_limited for p in pieces),
    }
    if empty:
        note = "the set is only its rest point" + ("s" if len(pieces) > 1 else "")
    else:
        note = f"steady-state position error up to {max_abs[worst]:.6g} ({names[worst]})"
    if not unique:
        note += (f"; {len(pieces)} rest point(s) of the PD against gravity (N1 + dg/dq is not positive definite at "
                 "every position)")
    if search["box_limited"]:
        note += "; the set reached the searched box's edge after its doublings: the extremes are lower bounds"
    res = ArmRestSet(
        empty=bool(empty), xh_min=_joints(names, xh_min), xh_max=_joints(names, xh_max),
        x1_min=_joints(names, q + err_min), x1_max=_joints(names, q + err_max),
        x1_per_xh=pieces[0].slope.tolist(), r=_joints(names, rest.r), L=_joints(names, rest.L),
        model=cfg.friction.label, note=note, error_min=_joints(names, err_min), error_max=_joints(names, err_max),
        max_abs_error=_joints(names, max_abs), worst_joint=names[worst], worst_error=float(max_abs[worst]),
        q_ref=_joints(names, q), gravity=gravity, rest_points=[_joints(names, p) for p in points],
        unique_rest_point=bool(unique), gravity_stiffness_margin=stiffness,
        contains_set_point=bool(set_margin <= 0.0), set_point_margin=float(set_margin),
        extreme_states=extreme_states, pieces=piece_rows, search=search)
    if n == 2 and map_points >= 2:
        res.map, res.arrays = error_map(rest, err_min, err_max, map_points)
    return res


def error_map(rest: Rest, err_min, err_max, points: int = MAP_POINTS):
    """``(summary, arrays)``: the two-joint set on a grid in the plane of the position errors (module docstring);
    ``arrays``: ``error0``, ``error1`` (the axes), ``inside`` (points x points, ``[i, j]`` at ``error0[i]``,
    ``error1[j]``), ``margin`` (Nm; ``inf`` where (O) has no near root) and ``xh`` (points x points x 2)."""
    axes = []
    for lo, hi in zip(err_min, err_max, strict=True):
        span = hi - lo
        pad = 0.15 * span if span > 0 else 1e-3
        axes.append(np.linspace(lo - pad, hi + pad, points))
    margin = np.empty((points, points))
    xh = np.full((points, points, 2), np.nan)
    for i, a in enumerate(axes[0]):
        for j, b in enumerate(axes[1]):
            m, v = rest.member(rest.q_ref + np.array([a, b]))
            margin[i, j] = m
            if v is not None:
                xh[i, j] = v
    inside = margin <= 0.0
    summary = {"joints": list(rest.names), "points": points,
               "error": {name: [float(ax[0]), float(ax[-1])] for name, ax in zip(rest.names, axes, strict=True)},
               "inside": inside.astype(int).tolist(), "fraction": float(np.mean(inside))}
    return summary, {"error0": axes[0], "error1": axes[1], "inside": inside, "margin": margin, "xh": xh}


def conditions(cfg, x1, xh):
    """``(residual of (O), margins of (S))`` of the state ``[x1, 0, xh]`` of the arm of ``cfg``: zero and at most
    zero at a rest state (module docstring)."""
    return Rest(cfg).conditions(x1, xh)
