"""From a config to a branch: start (Hopf point or simulation), continue, confirm the folds by shooting.

This is what ``fricobs continue`` calls (thesis section 5.1: figure 5.2, Table 5.2).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ... import config as config_mod
from ...errors import RunError, UserError
from ...model.layout import VELOCITY
from . import branch as B
from . import collocation as col
from . import shooting as SH
from .system import PARAMETERS, ArmSystem, System, known_parameter, loop_system, split_joint_key

STARTS = ("hopf", "simulation")

STABLE_SIDE_R = 1.01
"""Where a default branch in ``r`` from the Hopf point ends: past its fold, at the stable cycles of figure 5.4
(r = 1.01; thesis section 5.1)."""


def default_stop(param: str, start: str, settings: B.Settings, arm: bool = False) -> B.Settings:
    """The stop rule a run without ``--range`` gets: in ``compensation.r`` from the Hopf point, through the fold
    until the branch passes :data:`STABLE_SIDE_R` on the stable side (where the fold lies below it), then stop;
    otherwise (and as the outer bound) +/- 20 % around the start. ``max_points`` stays a cap.

    An arm (``arm``), in the common r or one joint's: five points past the first fold (its stable cycles beyond
    need not reach r = 1.01: the two-link arm's fold again near r = 1.0014, where they lose stability by period
    doubling).

    Settings that already carry bounds or a fold rule are returned unchanged.
    """
    if settings.bounds is not None or settings.stop_after_folds is not None:
        return settings
    if arm and split_joint_key(param)[0] == "compensation.r" and start == "hopf":  # the common r or a joint's
        settings.stop_after_folds = 1
        settings.points_after_fold = 5
    elif param == "compensation.r" and start == "hopf":
        settings.stop_after_folds = 1
        settings.points_after_fold = 1
        settings.until_after_fold = STABLE_SIDE_R
    return settings


@dataclass
class Result:
    branch: B.Branch
    parameter: str
    start: str
    hopf: list[dict]
    folds: list[dict]
    origin: dict  # the equilibrium branch: parameter values and whether the origin is stable
    messages: list[str] = field(default_factory=list)

    @property
    def points(self) -> int:
        return len(self.branch.points)

    def summary(self, output: str | None = None) -> dict:
        """The ``--json`` payload (docs/commands.md, 'fricobs continue': the documented keys first)."""
        br = self.branch
        poor = [i for i, p in enumerate(br.points) if p.multipliers.poor]
        others = [_special_dict(s) for s in br.special if s.kind not in ("hopf", "fold")]
        return {
            "output": output, "points": self.points, "hopf": self.hopf, "folds": self.folds,
            "parameter": self.parameter, "start": self.start, "stop": br.stop, "other_special_points": others,
            "value_range": [float(min(p.value for p in br.points)), float(max(p.value for p in br.points))],
            "last_value": float(br.points[-1].value),
            "stable_points": int(sum(p.stable for p in br.points)),
            "max_trivial_multiplier_error": float(max(p.multipliers.trivial_error for p in br.points)),
            "poor_points": poor, "wall_s": br.wall_s, "messages": self.messages + br.log,
        }


    def tables(self, stride: int = 5, samples: int = 200) -> tuple[dict, dict]:
        """``(groups, attrs)`` for :func:`fricobs.results.write_branch`: plain arrays, one row per point."""
        br = self.branch
        pts = br.points
        n = br.system.n
        col = br.system.index_of
        mult = np.array([[[z.real, z.imag] for z in p.multipliers.values] for p in pts]).reshape(len(pts), n, 2)
        branch = {"value": br.column("value"), "period": br.column("period"), "norm": br.column("norm")}
        for suffix in [f".{j}" for j in br.system.joints] or [""]:  # an arm's states per joint
            branch.update({
                f"x1_max{suffix}": np.array([p.maxima[col("x1" + suffix)] for p in pts]),
                f"x1_min{suffix}": np.array([p.minima[col("x1" + suffix)] for p in pts]),
                f"x2_max{suffix}": np.array([p.maxima[col("x2" + suffix)] for p in pts]),
                f"x2_min{suffix}": np.array([p.minima[col("x2" + suffix)] for p in pts]),
                f"xh_max{suffix}": np.array([p.maxima[col("xh" + suffix)] for p in pts])})
            if suffix:
                branch[f"amplitude{suffix}"] = 0.5 * (branch[f"x1_max{suffix}"] - branch[f"x1_min{suffix}"])
        branch.update({
            "multipliers": mult,
            "trivial_error": np.array([p.multipliers.trivial_error for p in pts]),
            "stable": np.array([p.stable for p in pts]), "unstable": np.array([p.multipliers.unstable for p in pts]),
            "intervals": np.array([p.orbit.N for p in pts]), "newton_iterations": br.column("iterations"),
            "tangent_value": br.column("tangent_value"),
        })
        sp = br.special
        special = {
            "kind": np.array([x.kind for x in sp], dtype=object), "value": np.array([x.value for x in sp]),
            "period": np.array([x.period for x in sp]), "x1_max": np.array([x.x1_max for x in sp]),
            "index": np.array([x.index for x in sp], dtype=np.int64),
            "converged": np.array([x.converged for x in sp]),
        }
        idx = sorted(set(range(0, len(pts), max(stride, 1))) | {len(pts) - 1}
                     | {x.index for x in sp if 0 <= x.index < len(pts)})
        tau = np.linspace(0.0, 1.0, samples)
        orbits = {"index": np.array(idx, dtype=np.int64), "tau": tau,
                  "period": np.array([pts[i].period for i in idx]), "value": np.array([pts[i].value for i in idx]),
                  "x": np.array([pts[i].orbit(tau) for i in idx])}
        for x in sp:  # the refined fold orbits themselves
            if "orbit" in x.details:
                orbits.setdefault("fold_x", []).append(x.details["orbit"](tau))
        if "fold_x" in orbits:
            orbits["fold_x"] = np.array(orbits["fold_x"])
        origin = {"values": self.origin["values"], "stable": self.origin["stable"]}
        summary = self.summary()
        attrs = {
            "branch": {"parameter": self.parameter, "start": self.start, "stop": br.stop, "wall_s": br.wall_s,
                       "columns": list(branch), "states": list(br.system.layout.names)},
            "special": {"hopf": summary["hopf"], "folds": summary["folds"]},
            "orbits": {"stride": stride, "states": list(br.system.layout.names)},
            "origin": {"parameter": self.parameter},
        }
        if isinstance(br.system, ArmSystem):  # the positions of an arm's branch are measured from its set point
            for group in ("branch", "orbits"):
                attrs[group].update(positions="from the set point (x1 - q_ref)", q_ref=list(br.system.q_ref))
        return {"branch": branch, "special": special, "orbits": orbits, "origin": origin}, attrs


def _special_dict(s: B.SpecialPoint) -> dict:
    return {"kind": s.kind, "r": s.value, "value": s.value, "period": s.period, "x1_max": s.x1_max, "index": s.index}


def hopf_start_value(cfg, system: System) -> float:
    """The Hopf value of the origin in the continuation parameter: (5.6) for ``r``, else a root search."""
    from ...model.assemble import is_thesis_loop

    if system.name == "compensation.r" and isinstance(system, ArmSystem):
        from ..arm_stability import stability

        r_b = stability(cfg).r_hopf
        if r_b is None:
            raise RunError(f"{cfg.source}: the set point has no Hopf point in the common r in [0, 5] "
                           "(fricobs stability); use --from simulation")
        return float(r_b)
    if system.name == "compensation.r" and not is_thesis_loop(cfg):
        from ..stability import loop_stability

        r_b = loop_stability(cfg).r_hopf
        if r_b is None:
            raise RunError(f"{cfg.source}: the origin has no Hopf point in r in [0, 5] (fricobs stability); "
                           "use --from simulation")
        return float(r_b)
    if system.name == "compensation.r":
        from ..stability import hopf_value

        try:
            return float(hopf_value(cfg))
        except ValueError as exc:
            raise UserError(f"{cfg.source}: friction: {exc}") from None
    try:
        return B.hopf_value(system, system.value)
    except ValueError as exc:
        raise RunError(f"{cfg.source}: {system.name}: {exc}; use --from simulation") from None


def orbit_from_simulation(cfg, system: System, settings: B.Settings) -> col.Orbit:
    """The attracting cycle the config's simulation ends on, as an orbit (one period, adapted mesh)."""
    from ... import engine

    sim_cfg = config_mod.override(cfg, {"simulation.method": "radau5", "simulation.coordinates": "estimate"})
    traj = engine.simulate(sim_cfg)
    t, x2 = traj.t, traj.state(system.layout.by_role(VELOCITY).name)
    # downward zero crossings of x2: maxima of x1
    s = np.sign(x2)
    idx = np.nonzero((s[:-1] > 0) & (s[1:] <= 0))[0]
    if idx.size < 4:
        raise RunError(f"{cfg.source}: --from simulation: the simulation (t_end = {cfg.simulation.t_end:g} s) "
                       f"shows {idx.size} oscillations; a periodic attractor needs more (raise simulation.t_end)")
    w = x2[idx] / (x2[idx] - x2[idx + 1])
    tc = t[idx] + w * (t[idx + 1] - t[idx])
    periods = np.diff(tc)
    T = float(periods[-1])
    if abs(periods[-2] - T) > 1e-3 * T or abs(periods[-3] - T) > 1e-3 * T:
        raise RunError(f"{cfg.source}: --from simulation: the oscillation has not settled to a periodic orbit "
                       f"(last periods {periods[-3]:.6g}, {periods[-2]:.6g}, {T:.6g} s); raise simulation.t_end")
    t0 = tc[-2]
    fine = 400
    grid = t0 + np.linspace(0.0, T, 8 * fine + 1)
    y = np.column_stack([np.interp(grid, t, traj.state(name)) for name in system.layout.names])
    if isinstance(system, ArmSystem):  # about the set point
        y[:, :len(system.q_ref)] -= np.asarray(system.q_ref)
    orb = col.from_samples(grid - t0, y, T, system.value, fine, settings.degree)
    return col.adapt(orb, settings.intervals)


def run(cfg, param: str = "compensation.r", start: str = "hopf", settings: B.Settings | None = None, *,
        confirm: bool = True, progress=None) -> Result:
    """Continue the branch of periodic orbits of the smooth loop (5.1) of ``cfg`` in ``param``.

    ``start``: ``hopf`` (the Hopf point of the origin, (5.6) and its critical
    eigenvector) or ``simulation`` (the cycle the config's simulation settles on).
    ``confirm``: re-locate every fold by shooting (:func:`.shooting.fold`).
    """
    check_parameter(param)
    if start not in STARTS:
        raise UserError(f"--from {start!r}: expected one of {', '.join(STARTS)}")
    try:
        system = loop_system(cfg, param)
    except KeyError as exc:
        raise UserError(f"--param {exc.args[0]}") from None
    except ValueError as exc:
        raise UserError(f"{cfg.source}: friction.model: {exc}") from None
    settings = settings or B.Settings()
    messages = []
    try:
        if start == "hopf":
            v_h = hopf_start_value(cfg, system)
            if settings.bounds is None:
                settings.bounds = (v_h - 0.2 * abs(v_h), v_h + 0.2 * abs(v_h))
            eps = cfg.friction.eps or cfg.compensation.eps or 1.0
            branch = B.from_hopf(system, v_h, 1e-2 / eps, settings, progress=progress)
        else:
            orbit = orbit_from_simulation(cfg, system, settings)
            if settings.bounds is None:
                v = system.value
                settings.bounds = (v - 0.2 * abs(v), v + 0.2 * abs(v))
            branch = B.from_orbit(system, orbit, settings, progress=progress)
    except col.NewtonFailure as exc:
        raise RunError(f"{cfg.source}: continuation could not start: {exc}") from None
    hopf = [{"r": s.value, "value": s.value, "period": s.period, "omega": s.details.get("omega"),
             "source": s.details.get("source"), "branch_limit": s.details.get("branch_limit"),
             "subcritical": s.details.get("subcritical")} for s in branch.of_kind("hopf")]
    folds = []
    for s in branch.of_kind("fold"):
        entry = {"r": s.value, "value": s.value, "x1_max": s.x1_max, "period": s.period, "index": s.index,
                 "converged": s.converged}
        if system.joints and "orbit" in s.details:
            entry["joints"] = joint_extremes(system, s.details["orbit"])
        if confirm and "orbit" in s.details:
            try:
                y0, T, v = SH.from_orbit(s.details["orbit"])
                sf = SH.fold(system, y0, T, v)
                entry.update(shooting_r=sf.value, shooting_x1_max=sf.x1_max, shooting_period=sf.period,
                             methods_differ=abs(sf.value - s.value))
            except SH.ShootingFailure as exc:
                messages.append(f"fold at {s.value:.9g}: shooting check failed: {exc}")
        folds.append(entry)
    return Result(branch, param, start, hopf, folds, origin_branch(system, branch), messages)


def origin_branch(system: System, branch: B.Branch, count: int = 201) -> dict:
    """The equilibrium (origin) over the branch's parameter range, with its stability (figure 5.2, III)."""
    lo = min(p.value for p in branch.points)
    hi = max(p.value for p in branch.points)
    pad = 0.05 * (hi - lo) if hi > lo else 0.01 * max(abs(lo), 1e-3)
    values = np.linspace(lo - pad, hi + pad, count)
    zero = np.zeros(system.n)
    stable = np.array([np.max(np.linalg.eigvals(system.jacobian(zero, v)).real) < 0 for v in values])
    return {"values": values, "stable": stable}


def check_parameter(param: str) -> None:
    if not known_parameter(param):
        raise UserError(f"--param {param!r}: expected one of {', '.join(PARAMETERS)} (an arm: also "
                        "<section>.joints.<name>.<key> of one of them, e.g. observer.joints.elbow.L)")


def joint_extremes(system: System, orbit: col.Orbit) -> dict:
    """Per joint of an arm's orbit (about the set point): the extremes of its position error ``x1 - q_ref`` over
    the period and the amplitude, half their distance."""
    n = len(system.joints)
    out = {}
    for i, name in enumerate(system.joints):
        lo, hi = orbit.extremes(i)
        vlo, vhi = orbit.extremes(n + i)
        out[name] = {"x1_max": hi, "x1_min": lo, "amplitude": 0.5 * (hi - lo), "x2_max": vhi, "x2_min": vlo}
    return out


__all__ = ["run", "Result", "STARTS", "PARAMETERS", "check_parameter"]
