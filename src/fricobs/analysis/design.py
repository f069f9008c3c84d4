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
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .. import config
from ..errors import UserError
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


def design(cfg, D: float, axes: list[tuple[str, list]] | None = None) -> Design:
    """Worst cases over the drift box at every grid point, and the recommendation (see the module notes)."""
    thesis_loop_only(cfg, "the robust design (3.13), (5.8)-(5.10)")
    if cfg.friction.model != "nonsmooth":
        raise UserError(f"{cfg.source}: friction.model: the design's error bound is the equilibrium set (5.10) of "
                        "the non-smooth model; expected model: nonsmooth")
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
    else:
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
    f = np.broadcast_to(np.asarray(level, float), (4,))
    worst = 0.0
    for side, a in zip(sides_of(cfg), (f[0], f[2]), strict=True):
        equivalent = drifted(side, a, a)
        point = with_friction(cfg, equivalent, equivalent,
                              {"observer.L": rec["L"], "controller.n1": rec["n1"], "controller.n2": rec["n2"],
                               "compensation.r": rec["r"] / a})
        worst = max(worst, equilibrium_set(point).x1_max_abs)
    return worst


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

    def as_dict(self) -> dict:
        return dict(self.__dict__)


REST = ("rest_origin", "rest_set")
BOUND_TOL = 1e-6  # rad: the switch model rests within its band eta of x2 = 0, x1 within about 1e-9 of the set


def check_table(cfg, rec: dict, levels: list, table) -> Verification:
    """Read the verification sweep's table: no oscillation, every final error within the bound."""
    data = table.data
    n = len(data["index"])
    n_ic = len({int(i) for i in data["ic"]})
    bounds = [level_bound(cfg, rec, a) for a in levels]
    offenders = []
    osc = unres = fail = above = 0
    worst = 0.0
    for k in range(n):
        cls = data["classification"][k]
        level = int(data["index"][k]) // n_ic
        x1 = abs(float(data["x1_final"][k])) if data["x1_final"][k] not in ("", None) else float("nan")
        worst = max(worst, x1) if math.isfinite(x1) else worst
        problem = None
        if cls == "periodic":
            osc += 1
            problem = "oscillates (periodic)"
        elif cls == "unresolved":
            unres += 1
            problem = "did not come to rest (unresolved)"
        elif cls not in REST:
            fail += 1
            problem = f"failed ({data.get('message', [''] * n)[k]})"
        elif not x1 <= rec["error_bound"] + BOUND_TOL or not x1 <= bounds[level] + BOUND_TOL:
            above += 1
            problem = (f"|x1| = {x1:.6g} rad above the bound {min(rec['error_bound'], bounds[level]):.6g} rad")
        if problem:
            offenders.append({"index": int(data["index"][k]), "drift_factor": levels[level], "problem": problem})
    ok = not offenders
    return Verification(list(levels), n, osc, unres, fail, above, worst, rec["error_bound"], ok, offenders[:20])
