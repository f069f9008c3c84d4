"""Robust design under friction drift: the thesis's second research question as a computation.

The config's friction is the *model* the compensation uses (``r`` times it, (5.7)); the plant's actual
friction levels may differ from it: each of ``Fs`` and ``Fc`` of each side by a factor in ``[1 - D, 1 + D]``
(the drift box; the Stribeck velocity, shape and viscous coefficient are kept). Over a grid of
``(L, n1, n2, r)`` each point gets the worst case over the box of:

* the critical observer gain (3.13) of the actual friction, ``L_c = (eta_beta (Fs - Fc)/vs - b_obs)/J``:
  linear in ``(Fs, Fc)``, so the worst case is the corner ``Fs (1 + D)``, ``Fc (1 - D)``
  (:func:`~fricobs.analysis.critical_gain.critical_gain` on that corner's config). Above it the observer
  error is globally asymptotically stable and, with ``r`` not over-compensating, the origin or the
  equilibrium set attracts (sections 4.3-4.5); at or below it an unstable observer error is possible.
* whether over-compensation is possible: ``r g_model(v) > g_actual(v)`` at some velocity. With
  ``g = (1 - w) Fc + w Fs``, ``w = exp(-(|v|/vs)^beta)`` in ``(0, 1]``, the ratio ``g_actual / g_model``
  is a convex combination of the two factors, so its minimum over the box and all ``v`` is ``1 - D``:
  over-compensation (and the limit cycle it brings, sections 5.1-5.2) is possible exactly when
  ``r > r_safe = 1 - D``.
* the steady-state error bound: ``max |x1*|`` of the equilibrium set (5.8)-(5.10) with the model's
  compensation ``r g_model`` against the *actual* static level: ``(b_obs + L J)|xh| + r g_model(xh) <= Fs_a``
  (the actual ``Fc`` does not enter: at rest ``x2 = 0``). The set grows with ``Fs_a``, so the worst
  case is ``Fs_a = (1 + D) Fs`` on both sides. It is evaluated by
  :func:`~fricobs.analysis.equilibria.max_abs_x1_grid` on the equivalent side ``(Fs_a, Fc Fs_a/Fs, vs,
  b, beta)`` with ``r' = r Fs/Fs_a`` (``r' g'(v) = r g_model(v)`` exactly).

The recommended point has the smallest worst-case error bound among the points where no limit cycle
is possible (``r <= r_safe``) and ``L`` exceeds the worst-case ``L_c``.

Verification (:func:`verify_points`): the recommended point is simulated with the plant's friction levels
drawn in the whole box (:func:`box_levels`: ``Fs`` and ``Fc`` of each side each by its own factor, seeded,
``Fc`` kept at most ``Fs``; the first two levels are the corners holding the worst cases above, ``Fs (1 + D)``
with ``Fc (1 - D)`` (the worst-case ``L_c`` and the largest equilibrium set) and every level ``(1 - D)`` (the
closest approach to over-compensation)), while the compensation keeps the config's nominal friction
(``compensation.model`` = the model, ``compensation.r`` = the recommended ``r``). The event treatment's exact
stick/slip compensates with the plant's own friction only, so a config with ``treatment: event`` is verified
on the box's diagonal instead (one factor ``a`` for every level, ``compensation.r = r / a``: the same loop).

Smooth friction (3.1), ``f(v) = (2/pi) g(v) atan(eps v)`` with the compensation ``r (2/pi) g_model(xh) atan(eps
xh)`` (the same ``eps``), gets the same grid, exactly (the quantities are computed from the friction levels,
``J``, ``b_obs`` and the gains only, never from ``eps``), read as the limit ``eps -> inf``:

* the error bound. The smooth loop's only equilibrium is the origin: ``x2 = 0`` gives ``f(0) = 0``, then
  ``x2' = 0`` gives ``u = 0`` and ``xh' = 0`` gives ``n1 x1 = -(L J + b_obs + n2) xh``, so ``u = (L J + b_obs) xh
  + r f_model(xh) = 0``, both terms of the sign of ``xh``: ``xh = 0``, ``x1 = 0``. But inside the non-smooth
  set (5.8)-(5.10) the torque is below the static level, and the smooth friction balances it on its steep
  rising branch, at a velocity of order ``1/eps``: the loop comes to near rest there and creeps towards the
  origin (measured on the default config's recommendation, 12 levels of the box x 4 initial states: 2e-4 to
  2e-3 rad/s at ``eps = 1e4``, at the origin within 290 s; 4e-6 to 3e-4 rad/s at ``1e6``). So the bound is
  that of the non-smooth model, the set where the loop can come to (near) rest, and a note says so. A
  quasi-static state of the creep
  (``x2' = xh' = 0`` at the creep velocity ``v``; ``v``, ``xh``, ``u`` of one sign) has ``n1 |x1| = c |xh| -
  L J |v|`` and ``k |xh| + r f_model(xh) = f(v) + (b + L J) |v|``, ``k = L J + b_obs``, ``c = k + n2``. With
  ``f(v) <= Fs``, ``r (g_model - f_model)(xh) <= r Fs_model (2/pi) atan(1 / (eps |xh|)) <= B / |xh|``, ``B = 2 r
  Fs_model / (pi eps)``, and the slope of ``m(y) = k y + r g_model(y) - Fs`` at least ``mu = k - r eta_beta
  (Fs_model - Fc_model) / vs`` (> 0 above L_c, r <= 1), a state with ``y = |xh|`` beyond the set's edge ``X``
  (``m(X) = 0``; ``X = 0`` when the set is the origin alone) has ``mu (y - X) <= m(y) <= (b + L J) |v| + B / y``:
  ``y`` is at most the positive root ``y*`` of ``mu y^2 - (mu X + (b + L J) |v|) y - B``, and

      |x1| <= (c y* - L J |v|) / n1      (L J |v| / n1 where c |xh| < L J |v|)

  with ``|v|`` at most ``v_peak``, the first maximum of ``f(v) + b v`` (beyond it the friction falls with the
  velocity: slip). :func:`creep_tolerance` is the excess over the bound ``c X / n1``, ``O(eps^-1/2)`` as
  ``v_peak`` is (the atan's deficit ``2 Fs / (pi eps v)`` against the Stribeck fall ``(Fs - Fc) v / vs``).
* ``L_c``. The observer error's condition is ``b_obs + L J + f'(v) > 0``; ``f'(v) = (2/pi) (g'(v) atan(eps v) +
  g(v) eps / (1 + (eps v)^2)) >= g'(v) sgn(v)`` (the second term is positive, ``|(2/pi) atan| < 1`` and
  ``g'(v) sgn(v) <= 0``), so the closed form (3.13) is sufficient for the smooth model too. The design keeps it as
  its worst case: it is linear in the levels (the corner is exact), it is the limit ``eps -> inf`` of the
  exact smooth bound from ``inf f'`` (:func:`~fricobs.analysis.critical_gain.critical_gain`'s ``L_c_exact``),
  the limit the error bound is too, and it does not depend on ``eps``, a modelling parameter rather than a
  measured one. The exact bound is lower (92.6 against 120.8 1/s at the default's worst corner at ``eps =
  1e4``, 114.5 at ``1e6``), and a note gives it (:func:`worst_exact_critical_gain`).
* ``r_safe = 1 - D``. ``r f_model(v) > f_actual(v)`` if and only if ``r g_model(v) > g_actual(v)``: both are
  ``(2/pi) |atan(eps v)|`` (the same ``eps``, not drifted) times their Stribeck curves, of the sign of ``v``.
  The measured cycles begin right above it (``r = 0.905`` at the corner ``(1 - D)`` of the default's
  recommendation with ``D = 0.1``, ``eps = 1e4``: a cycle of 0.009 rad, inside the error bound).

Verification on smooth friction (:func:`check_table`): the levels, initial states and horizon are the
non-smooth ones; a run passes when it comes to rest, or when it creeps: ``unresolved`` with the reason
"still converging to rest" or "too few periods in the tail" with at most one crossing of the mid-level of
``x1`` (the position has not swung back over the tail), its final speed at most ``v_peak`` and its largest
``|x1|`` over the tail within the bound plus :func:`creep_tolerance`. A periodic run never passes, whatever its
amplitude; nor does an unresolved run that swings (two or more crossings), grows or is aperiodic.
:func:`level_bound` evaluates the non-smooth limit of the config (:func:`nonsmooth_limit`).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field

import numpy as np

from .. import config
from ..errors import UserError
from ..model.friction import stribeck_curve
from ..model.layout import thesis_loop_only
from . import critical_gain as cg
from .equilibria import equilibrium_set, max_abs_x1_grid

AXES = ("observer.L", "controller.n1", "controller.n2", "compensation.r")
MAX_POINTS = 200_000


def check_drift(D: float) -> float:
    if not (isinstance(D, (int, float)) and math.isfinite(D) and 0.0 <= D < 1.0):
        raise UserError(f"--drift {D}: expected a fraction from 0 to below 1 (0.1: the friction levels may be 10 % "
                        "off)")
    return float(D)


def sides_of(cfg) -> tuple[tuple, tuple]:
    pos, neg = cfg.friction.sides()
    return pos.as_tuple(), neg.as_tuple()


def drifted(side: tuple, a_s: float, a_c: float) -> tuple:
    """One side with ``Fs`` scaled by ``a_s`` and ``Fc`` by ``a_c`` (Fc kept at most Fs)."""
    Fs, Fc, vs, b, beta = side
    return (Fs * a_s, min(Fc * a_c, Fs * a_s), vs, b, beta)


def with_friction(cfg, pos: tuple, neg: tuple, extra: dict | None = None):
    """``cfg`` with the asymmetric friction sets ``pos``, ``neg`` (and further overrides)."""
    from .. import config

    keys = ("Fs", "Fc", "vs", "b", "beta")
    values = {f"friction.{k}": None for k in keys}
    values["friction.positive"] = dict(zip(keys, map(float, pos), strict=True))
    values["friction.negative"] = dict(zip(keys, map(float, neg), strict=True))
    if cfg.observer.b is None:  # keep the model's observer b (the mean of the nominal sides)
        values["observer.b"] = cfg.observer_b()
    return config.override(cfg, {**values, **(extra or {})})


def worst_critical_gain(cfg, D: float) -> tuple[float, float, float]:
    """``(L_c, L_c+, L_c-)`` at the box corner ``Fs (1 + D)``, ``Fc (1 - D)`` (the maximum: L_c is linear)."""
    pos, neg = sides_of(cfg)
    res = cg.critical_gain(with_friction(cfg, drifted(pos, 1 + D, 1 - D), drifted(neg, 1 + D, 1 - D)))
    return res.L_c, res.L_c_positive, res.L_c_negative


def worst_exact_critical_gain(cfg, D: float) -> float:
    """The smooth model's exact bound from ``inf f'`` (``L_c_exact``) at its worst over the drift box, 1/s.

    At a fixed ``v`` the slope ``f'(v)`` is linear in ``(Fs, Fc)``, so ``inf f'`` is concave in them and
    ``L_c_exact`` convex: its maximum over the box is at a corner. ``df'/dFc = (2/pi) (-w'(v) atan(eps v)
    + (1 - w) eps / (1 + (eps v)^2)) >= 0`` (``v > 0``; mirrored for ``v < 0``), so ``Fc (1 - D)`` is the worst
    and only the two corners ``Fs (1 +- D)`` remain (the same corner for both sides: the sides are
    independent)."""
    pos, neg = sides_of(cfg)
    return max(cg.critical_gain(with_friction(cfg, drifted(pos, a, 1 - D), drifted(neg, a, 1 - D))).L_c_exact
               for a in (1 + D, 1 - D))


def error_bound(cfg, L, n1, n2, r, a_pos: float, a_neg: float) -> np.ndarray:
    """``max |x1*|`` (5.9)-(5.10) over the gains (broadcast) with the actual static levels ``a Fs`` per side
    and the model's compensation ``r g_model``, rad."""
    pos, neg = sides_of(cfg)
    J, bo = cfg.plant.J, cfg.observer_b()
    r = np.asarray(r, float)
    out = None
    # the two sides are independent in max_abs_x1_grid except through r': evaluate each side on its own
    for side, a in ((pos, a_pos), (neg, a_neg)):
        Fs, Fc, vs, b, beta = side
        equivalent = (Fs * a, Fc * a, vs, b, beta)
        x = max_abs_x1_grid(J, L, n1, n2, bo, r / a, equivalent, equivalent)
        out = x if out is None else np.maximum(out, x)
    return out


@dataclass
class Design:
    """The grid, its worst-case quantities and the recommendation."""

    drift: float
    axes: list  # [(key, values)]
    error: np.ndarray  # worst-case max |x1*|, rad, shape of the grid
    error_nominal: np.ndarray  # the same without drift
    limit_cycle_possible: np.ndarray  # bool: r > r_safe
    observer_unstable_possible: np.ndarray  # bool: L <= worst-case L_c
    L_c: float
    L_c_positive: float
    L_c_negative: float
    L_c_nominal: float
    r_safe: float
    recommended: dict | None
    notes: list = field(default_factory=list)

    @property
    def shape(self):
        return self.error.shape

    def as_dict(self) -> dict:
        return {"drift": self.drift, "axes": {k: list(map(float, v)) for k, v in self.axes},
                "points": int(self.error.size), "L_c_worst": self.L_c, "L_c_worst_positive": self.L_c_positive,
                "L_c_worst_negative": self.L_c_negative, "L_c_nominal": self.L_c_nominal, "r_safe": self.r_safe,
                "feasible": int(np.sum(~self.limit_cycle_possible & ~self.observer_unstable_possible)),
                "recommended": self.recommended, "notes": self.notes}


def default_axes(cfg, D: float) -> list[tuple[str, np.ndarray]]:
    """Axes around the config: L and the gains from half to twice their values, r from 1 - 2D to 1 + D
    (with r_safe = 1 - D on the grid)."""
    L, n1, n2 = cfg.observer.L, cfg.controller.n1, cfg.controller.n2
    lo, hi = max(0.0, 1.0 - max(2 * D, 0.1)), 1.0 + max(D, 0.05)
    r = np.unique(np.round(np.r_[np.linspace(lo, hi, 13), 1.0 - D], 12))  # no near-duplicates of r_safe
    return [("observer.L", np.linspace(0.5 * L, 2.0 * L, 13)), ("controller.n1", np.linspace(0.5 * n1, 2.0 * n1, 7)),
            ("controller.n2", np.linspace(0.5 * n2, 2.0 * n2, 7)), ("compensation.r", r)]


def check_axes(axes: list[tuple[str, list]]) -> None:
    for key, values in axes:
        if key not in AXES:
            raise UserError(f"--axis {key}: the design grid spans {', '.join(AXES)}; {key} is not one of them")
        vals = np.asarray(values)
        if vals.dtype.kind not in "fi" or not np.all(np.isfinite(vals)):
            raise UserError(f"--axis {key}: expected finite numbers")
        if key == "compensation.r" and np.any(vals < 0):
            raise UserError(f"--axis {key}: expected values >= 0")
        if key != "compensation.r" and np.any(vals <= 0):
            raise UserError(f"--axis {key}: expected values > 0")
    n = int(np.prod([len(v) for _, v in axes]))
    if n > MAX_POINTS:
        raise UserError(f"--axis: the grid has {n} points, more than {MAX_POINTS}; use fewer values per axis")


def adaptive_alternative(cfg, L: float, D: float) -> dict:
    """The adaptive alternative to a safe ``r`` at the observer gain ``L`` (docs/adaptive.md): ``r = 1`` with
    ``compensation.adapt`` bounded to ``[1 - D, 1]`` (the factors can follow the friction down to the drift
    box's low end and never raise the compensation above the configured levels, so a rise of the friction
    leaves it under-compensated, never over) and the default gain of the loop at ``L``."""
    pos, neg = cfg.friction.sides()
    cpos, cneg = cfg.compensation.sides(pos, neg)
    gain = config.adapt_gain(cfg.plant.J, L, cfg.observer_b(), 0.5 * (cpos.Fs + cneg.Fs), 1.0)
    return {"r": 1.0, "gain": gain, "lower": max(0.0, 1.0 - D), "upper": 1.0,
            "yaml": f"compensation: {{r: 1.0, adapt: {{gain: {gain:.4g}, lower: {max(0.0, 1.0 - D):g}, upper: 1}}}}"}


def nonsmooth_limit(cfg):
    """The limit ``eps -> inf`` of a smooth-friction config: the same friction levels with the non-smooth model
    (4.1) (the thesis's switch treatment, ``eta = 1e-9``); a non-smooth config as it is. What the design's
    equilibrium sets are evaluated on (:func:`level_bound`); they read the levels, ``J``, ``b_obs`` and the
    gains only, so the treatment does not enter."""
    if cfg.friction.model != "smooth":
        return cfg
    return config.override(cfg, {"friction.model": "nonsmooth", "friction.eps": None, "friction.treatment": "switch",
                                 "friction.eta": 1e-9})


def smooth_notes(cfg, D: float, Lc: float) -> list[str]:
    """What the design's numbers mean on smooth friction (the module notes)."""
    eps = cfg.friction.eps
    exact = worst_exact_critical_gain(cfg, D)
    return [f"smooth friction (eps = {eps:g} s/rad): the loop's only equilibrium is the origin; the error bound is "
            "that of the non-smooth limit eps -> inf, the set (5.10) in which the smooth loop comes to near rest "
            "and creeps towards the origin at a velocity of order 1/eps (its near-rest states lie within the "
            "bound plus an allowance of order eps^-1/2: docs/identify-and-design.md)",
            f"smooth friction: L_c (worst case) = {Lc:.6g} 1/s is the closed form (3.13), sufficient for the smooth "
            f"model and its limit eps -> inf; the exact smooth bound (inf f') is {exact:.6g} 1/s at its worst over "
            "the drift box"]


def design(cfg, D: float, axes: list[tuple[str, list]] | None = None) -> Design:
    """Worst cases over the drift box at every grid point, and the recommendation (see the module notes)."""
    thesis_loop_only(cfg, "the robust design (3.13), (5.8)-(5.10)")
    if cfg.friction.model not in ("nonsmooth", "smooth"):
        raise UserError(f"{cfg.source}: friction.model: the design covers static friction; expected model: "
                        "nonsmooth or smooth")
    D = check_drift(D)
    grid = {k: v for k, v in default_axes(cfg, D)}
    for key, values in axes or []:
        grid[key] = np.asarray(values, float)
    check_axes(list(grid.items()))
    ordered = [(k, np.asarray(grid[k], float)) for k in AXES]
    L, n1, n2, r = np.meshgrid(*(v for _, v in ordered), indexing="ij")
    Lc, Lcp, Lcn = worst_critical_gain(cfg, D)
    Lc_nominal = cg.critical_gain(cfg).L_c
    err = error_bound(cfg, L, n1, n2, r, 1 + D, 1 + D)
    err_nominal = error_bound(cfg, L, n1, n2, r, 1.0, 1.0)
    r_safe = 1.0 - D
    tol = 1e-12
    cycle = r > r_safe + tol
    unstable = L <= Lc
    feasible = ~cycle & ~unstable
    notes = []
    rec = None
    if feasible.any():
        masked = np.where(feasible, err, np.inf)
        i = np.unravel_index(int(np.argmin(masked)), err.shape)
        point = {k: float(v[i[j]]) for j, (k, v) in enumerate(ordered)}
        rec = {"L": point["observer.L"], "n1": point["controller.n1"], "n2": point["controller.n2"],
               "r": point["compensation.r"], "error_bound": float(err[i]), "error_bound_nominal": float(err_nominal[i]),
               "L_margin": point["observer.L"] - Lc, "r_margin": r_safe - point["compensation.r"],
               "L_c_worst": Lc, "r_safe": r_safe, "index": [int(x) for x in i],
               "adapt": adaptive_alternative(cfg, point["observer.L"], D)}
        edges = [k for j, (k, v) in enumerate(ordered) if len(v) > 1 and i[j] in (0, len(v) - 1)
                 and k != "compensation.r"]
        if edges:
            notes.append("the recommendation lies on the grid's edge in " + ", ".join(edges) + ": the error bound "
                         "keeps falling beyond it (larger L and n1, smaller n2, section 5.2); widen --axis to look "
                         "further, within what the hardware allows")
    if cfg.friction.model == "smooth":
        notes.extend(smooth_notes(cfg, D, Lc))
    if rec is None:
        notes.append(f"no grid point has r <= r_safe = {r_safe:.6g} and L > L_c (worst case) = {Lc:.6g} 1/s: "
                     "widen --axis observer.L or compensation.r")
    return Design(D, ordered, err, err_nominal, cycle, unstable, Lc, Lcp, Lcn, Lc_nominal, r_safe, rec, notes)


# ------------------------------------------------------------------ verification


FACTORS = ("Fs+", "Fc+", "Fs-", "Fc-")
"""The order of a verification level's four drift factors."""


def box_levels(D: float, n: int, seed: int = 0) -> np.ndarray:
    """``n`` levels of drift factors ``(Fs+, Fc+, Fs-, Fc-)``, shape ``(n, 4)``: the corner ``Fs (1 + D)``,
    ``Fc (1 - D)`` (worst-case ``L_c`` and error bound), the corner ``(1 - D)`` everywhere (closest to
    over-compensation), then uniform draws in the box (seeded)."""
    if n < 1:
        raise UserError(f"--verify {n}: expected a number of friction levels >= 1")
    corners = np.array([[1 + D, 1 - D, 1 + D, 1 - D], [1 - D] * 4])[:n]
    rest = np.random.default_rng(seed).uniform(1.0 - D, 1.0 + D, (max(n - 2, 0), 4))
    return np.vstack([corners, rest])


def diagonal_levels(D: float, n: int, seed: int = 0) -> np.ndarray:
    """The levels the verification draws (:func:`box_levels`; the name the command uses). A config with the
    event treatment is verified on the diagonal: :func:`verify_points` keeps the first factor of each level."""
    return box_levels(D, n, seed)


def _diagonal(cfg) -> bool:
    """Whether ``cfg``'s verification runs on the box's diagonal (the event treatment cannot take a separate
    ``compensation.model``)."""
    return cfg.friction.law == "event"


def _model_keys(pos: tuple, neg: tuple) -> dict:
    keys = ("Fs", "Fc", "vs", "b", "beta")
    return {name: dict(zip(keys, map(float, side), strict=True)) for name, side in (("positive", pos),
                                                                                    ("negative", neg))}


HORIZON = 4.0
"""The verification runs each point for this many times the config's ``t_end``: a run counts as at rest only
if the second half of it is (:func:`fricobs.analysis.steady_state.classify`), and levels off the diagonal
settle later (measured at the default config's recommendation, 200 box levels x 4 initial states: the last
``|x2| > 1e-6`` at up to 22.5 s, 42 of 800 runs after 10 s; on the diagonal at most 8.6 s)."""


def verification_config(cfg, rec: dict):
    """The recommended point's config, with asymmetric friction keys (the sweep's axes name the sides), the
    compensation's model fixed at the nominal friction (``compensation.model``; the event treatment: none) and
    ``t_end`` :data:`HORIZON` times the config's."""
    pos, neg = sides_of(cfg)
    extra = {"observer.L": rec["L"], "controller.n1": rec["n1"], "controller.n2": rec["n2"],
             "compensation.r": rec["r"], "simulation.t_end": HORIZON * cfg.simulation.t_end}
    if not _diagonal(cfg):
        extra["compensation.model"] = _model_keys(pos, neg)
    return with_friction(cfg, pos, neg, extra)


def verify_points(cfg, rec: dict, levels: np.ndarray) -> tuple[list, list]:
    """Sweep axes (zipped) of the verification: the plant's friction levels, each drifted by its own factor of
    ``levels`` (rows ``(Fs+, Fc+, Fs-, Fc-)``, or one factor per level for all four; ``Fc`` kept at most
    ``Fs``), and the factors as run (rows of four). The
    compensation is the base config's (:func:`verification_config`). The event treatment: the diagonal, each
    level's first factor ``a`` on every level and ``compensation.r = r / a``."""
    pos, neg = sides_of(cfg)
    levels = np.asarray(levels, float)
    if levels.ndim == 1:  # one factor per level: the diagonal
        levels = np.repeat(levels[:, None], 4, axis=1)
    if _diagonal(cfg):
        levels = np.repeat(levels[:, :1], 4, axis=1)
    plants = [(drifted(pos, f[0], f[1]), drifted(neg, f[2], f[3])) for f in levels]
    axes = [(f"friction.{name}.{key}", [float(pl[j][i]) for pl in plants])
            for j, name in enumerate(("positive", "negative")) for i, key in ((0, "Fs"), (1, "Fc"))]
    if _diagonal(cfg):
        # r <= r_safe <= a: the plant is never over-compensated, r / a <= 1 (min() removes a rounding above 1)
        a = levels.T[0]  # the first factor of each level
        safe = rec["r"] <= 1.0 - float(np.max(np.abs(a - 1.0))) + 1e-12
        axes.append(("compensation.r", [min(rec["r"] / x, 1.0) if safe else rec["r"] / x for x in a]))
    return axes, [[float(x) for x in f] for f in levels]


def initial_states(cfg) -> list[list[float]]:
    """Several initial states: the config's, its mirror, a moving start and one with an observer error."""
    x0 = [float(x) for x in cfg.simulation.x0]
    scale = max(abs(x0[0]), 0.2)
    return [x0, [-x for x in x0], [0.0, scale, 0.0], [-0.5 * scale, 0.0, scale]]


def level_bound(cfg, rec: dict, level) -> float:
    """The exact equilibrium-set bound of the simulated plant at one verification level (drift factors
    ``(Fs+, Fc+, Fs-, Fc-)``, or one factor for all four), with the compensation at the nominal model, rad: an
    independent computation (:func:`~fricobs.analysis.equilibria.equilibrium_set`, brentq on (5.10)). At rest
    only the plant's static level ``a Fs`` enters; each side is the equilibrium set of the equivalent loop
    whose friction is that side's model times ``a`` (``Fs`` and ``Fc``) with ``r / a`` (``(r / a) a g_model =
    r g_model`` exactly), that side on both sides."""
    return max(_side_sets(cfg, rec, level))[0]


def _side_sets(cfg, rec: dict, level) -> list[tuple[float, float]]:
    """Per side (positive, negative): ``(max |x1*|, max |xh*|)`` of the equilibrium set of :func:`level_bound`."""
    f = np.broadcast_to(np.asarray(level, float), (4,))
    limit = nonsmooth_limit(cfg)  # smooth friction: its limit eps -> inf (the same numbers; module notes)
    out = []
    for side, a in zip(sides_of(limit), (f[0], f[2]), strict=True):
        equivalent = drifted(side, a, a)
        point = with_friction(limit, equivalent, equivalent,
                              {"observer.L": rec["L"], "controller.n1": rec["n1"], "controller.n2": rec["n2"],
                               "compensation.r": rec["r"] / a})
        eq = equilibrium_set(point)
        out.append((eq.x1_max_abs, max(abs(eq.xh_min), abs(eq.xh_max))))
    return out


def peak_velocity(side: tuple, eps: float) -> float | None:
    """``v_peak``: the first local maximum over ``v > 0`` of the smooth friction plus its viscous part,
    ``(2/pi) g(v) atan(eps v) + b v``, of one side (``side`` = (Fs, Fc, vs, b, beta)), rad/s; None where it
    rises throughout ``(0, 10 vs]`` (no near-rest branch apart from slip). Below it the friction grows with the
    velocity (the near-rest branch of the creep); beyond it, up to the Stribeck curve's minimum, it falls
    (slip)."""
    from scipy.optimize import minimize_scalar

    Fs, Fc, vs, b, beta = side

    def total(v):
        return 2.0 / math.pi * stribeck_curve(v, Fs, Fc, vs, beta) * np.arctan(eps * v) + b * v

    v = np.geomspace(1e-3 / eps, 10.0 * vs, 4001)
    falls = np.diff(total(v)) < 0.0
    if not falls.any():
        return None
    i = int(np.argmax(falls))
    lo, hi = math.log(v[max(i - 1, 0)]), math.log(v[min(i + 1, len(v) - 1)])
    res = minimize_scalar(lambda x: -float(total(math.exp(x))), bounds=(lo, hi), method="bounded",
                          options={"xatol": 1e-12})
    return float(math.exp(res.x))


def creep_tolerance(cfg, rec: dict, level) -> float | None:
    """How far above :func:`level_bound` a near-rest (creeping) state of the smooth loop can lie at one
    verification level, rad (the module notes: a quasi-static state of the creep with ``|v| <= v_peak`` of the
    plant's drifted side, against the model's compensation). None where the argument does not hold: a side
    without ``v_peak``, or ``mu = k - r eta_beta (Fs_model - Fc_model) / vs <= 0`` (the margin of (5.10) need
    not grow beyond the set's edge). A non-smooth config: 0."""
    if cfg.friction.model != "smooth":
        return 0.0
    eps = cfg.friction.eps
    f = np.broadcast_to(np.asarray(level, float), (4,))
    J, bo = cfg.plant.J, cfg.observer_b()
    L, n1, n2, r = rec["L"], rec["n1"], rec["n2"], rec["r"]
    k = L * J + bo
    c = k + n2
    worst = 0.0
    for side, (a_s, a_c), (bound, X) in zip(sides_of(cfg), (f[:2], f[2:]), _side_sets(cfg, rec, level),
                                            strict=True):
        Fs_m, Fc_m, vs, _, beta = side
        actual = drifted(side, a_s, a_c)
        v_peak = peak_velocity(actual, eps)
        mu = k - r * cg.eta_beta(beta) * (Fs_m - Fc_m) / vs
        if v_peak is None or not mu > 0.0:
            return None
        b = actual[3]
        B = 2.0 * r * Fs_m / (math.pi * eps)  # r (g_model - f_model)(y) <= B / y

        def x1_beyond(v, X=X, b=b, mu=mu, B=B):
            # mu (y - X) <= (b + L J) v + B / y: y at most the positive root of mu y^2 - (mu X + A) y - B
            A = (b + L * J) * v
            y = ((mu * X + A) + math.sqrt((mu * X + A) ** 2 + 4.0 * mu * B)) / (2.0 * mu)
            return (c * y - L * J * v) / n1

        # x1_beyond is convex in v (so is the root): its largest value on [0, v_peak] is at an end; a quasi-static
        # state with c |xh| < L J |v| has |x1| = (L J |v| - c |xh|) / n1 <= L J v_peak / n1
        worst = max(worst, max(x1_beyond(0.0), x1_beyond(v_peak), L * J * v_peak / n1) - bound)
    return worst


REST = ("rest_origin", "rest_set")
BOUND_TOL = 1e-6  # rad: the switch model rests within its band eta of x2 = 0, x1 within about 1e-9 of the set


@dataclass
class Verification:
    levels: list
    points: int
    oscillating: int
    unresolved: int
    failed: int
    above_bound: int
    max_error: float
    bound: float
    ok: bool
    offenders: list
    creeping: int = 0  # smooth friction: runs near rest and creeping towards the origin, counted as at rest
    tolerance: float = BOUND_TOL  # rad: the largest allowance above the bound the runs were checked against

    def as_dict(self) -> dict:
        return dict(self.__dict__)


CREEP_REASONS = (re.compile(r"still converging to rest\b"),
                 re.compile(r"too few periods in the tail: [01] crossings? of the mid-level of x1\b"))
"""The classifier's reasons (:func:`fricobs.analysis.steady_state.classify`) of an unresolved run that may be
creeping: its speed falling towards rest, or a position that has crossed its mid-level at most once over the
tail (moving one way, not swinging back)."""


def creeping(reason: str) -> bool:
    """Whether an unresolved run's ``reason`` is one a creeping run gets (:data:`CREEP_REASONS`)."""
    return any(pat.match(reason or "") for pat in CREEP_REASONS)


def _cell(data, name: str, k: int) -> float:
    value = data.get(name, [None] * (k + 1))[k]
    return abs(float(value)) if value not in ("", None) else float("nan")


def check_table(cfg, rec: dict, levels: list, table) -> Verification:
    """Read the verification sweep's table: no oscillation, every final error within the bound. Smooth
    friction: a creeping run (unresolved with a :func:`creeping` reason, final speed at most ``v_peak``) counts
    as at rest if its largest ``|x1|`` over the tail is within the bound plus :func:`creep_tolerance`; runs at
    rest get the same allowance (module notes)."""
    data = table.data
    n = len(data["index"])
    n_ic = len({int(i) for i in data["ic"]})
    bounds = [level_bound(cfg, rec, a) for a in levels]
    smooth = cfg.friction.model == "smooth"
    if smooth:
        allowance = [creep_tolerance(cfg, rec, a) for a in levels]
        peaks = [max(peak_velocity(drifted(side, *f), cfg.friction.eps) or 0.0
                     for side, f in zip(sides_of(cfg), (a[:2], a[2:]), strict=True))
                 for a in (np.broadcast_to(np.asarray(x, float), (4,)) for x in levels)]
    else:
        allowance, peaks = [BOUND_TOL] * len(levels), [0.0] * len(levels)
    offenders = []
    osc = unres = fail = above = creep = 0
    worst = 0.0
    for k in range(n):
        cls = data["classification"][k]
        level = int(data["index"][k]) // n_ic
        x1 = _cell(data, "x1_final", k)
        tol = allowance[level]
        moving = (smooth and cls == "unresolved" and tol is not None and creeping(data.get("reason", [""] * n)[k])
                  and _cell(data, "x2_final", k) <= peaks[level])
        if moving:
            x1 = _cell(data, "x1_max_abs", k)  # the tail's largest |x1|: where the creep began
        worst = max(worst, x1) if math.isfinite(x1) else worst
        tol = BOUND_TOL if tol is None else max(tol, BOUND_TOL)
        problem = None
        if cls == "periodic":
            osc += 1
            problem = "oscillates (periodic)"
        elif cls == "unresolved" and not moving:
            unres += 1
            problem = "did not come to rest (unresolved)"
        elif cls not in REST and not moving:
            fail += 1
            problem = f"failed ({data.get('message', [''] * n)[k]})"
        else:
            creep += moving
            if not x1 <= rec["error_bound"] + tol or not x1 <= bounds[level] + tol:
                above += 1
                what = "largest |x1| over the tail of a creeping run" if moving else "|x1|"
                problem = f"{what} = {x1:.6g} rad above the bound {min(rec['error_bound'], bounds[level]):.6g} rad"
                if tol > BOUND_TOL:
                    problem += f" + {tol:.3g} rad"
        if problem:
            offenders.append({"index": int(data["index"][k]), "drift_factor": levels[level], "problem": problem})
    ok = not offenders
    used = max((max(t, BOUND_TOL) for t in allowance if t is not None), default=BOUND_TOL)
    return Verification(list(levels), n, osc, unres, fail, above, worst, rec["error_bound"], ok, offenders[:20],
                        creep, used)
