"""Stable limit cycles of the non-smooth loop (5.7) for over-compensation, r > 1, by shooting on
a Poincare section (thesis figures 5.9, 5.10).

Collocation needs a smooth field; the switch model (4.50) and the exact event treatment are
not. A stable cycle is a fixed point of the return map ``P`` of the section ``x2 = 0``,
crossed downwards: the state there is ``z = (x1, e)`` (``x2 = 0``, ``xh = -e``). ``P`` is
evaluated by the compiled Dormand-Prince kernel in error coordinates, which stops at the
zero crossings of ``x2`` located on its dense output; Newton's method on ``P(z) - z`` with a
finite-difference Jacobian converges to the cycle, and the eigenvalues of that Jacobian are its
non-trivial Floquet multipliers (the trivial one, 1, is removed by the section).

The branch is followed from ``r_start`` down towards ``r = 1`` at geometrically shrinking
``r - 1``, where the cycles shrink to zero amplitude (the thesis followed them to
``r - 1 = 1e-5``). Steps of the finite differences and the Newton tolerance are relative to
the cycle's size, so small cycles converge as well as large ones.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ... import config as config_mod
from ... import params as P
from ...integrate import common as C
from ...integrate import dopri5
from ...model import kernels, loop

NEVER = 1e300  # an output grid step beyond any run: no output rows
FD_STEP = 1e-4  # relative step of the finite-difference Jacobian of P (central: error O(step^2))


class ShootingFailure(Exception):
    """The return map could not be evaluated or Newton did not converge."""


@dataclass
class CyclePoint:
    r: float
    z: np.ndarray  # (x1, e) on the section
    period: float
    x1_max: float
    x2_max: float
    multipliers: np.ndarray  # complex, the two non-trivial ones
    iterations: int
    residual: float

    @property
    def stable(self) -> bool:
        return bool(np.all(np.abs(self.multipliers) < 1.0))


@dataclass
class NonsmoothBranch:
    points: list[CyclePoint]
    stop: str
    wall_s: float
    log: list[str] = field(default_factory=list)


ERR = loop.ERROR_STATES  # the kernels' [x1, x2, e]


def section_point(y) -> np.ndarray:
    """The section coordinates ``z = (x1, e)`` of a kernel state on ``x2 = 0``."""
    return np.array([ERR.column(y, "x1"), ERR.column(y, "e")])


class ReturnMap:
    """The return map of the section ``x2 = 0`` (downwards) of one config's loop."""

    def __init__(self, cfg, r: float, rtol: float = 1e-12, atol: float = 1e-14):
        cfg = config_mod.override(cfg, {"compensation.r": float(r)})
        self.p = P.frozen(P.from_config(cfg))
        self.model = kernels.loop_model(loop.ERROR, self.p[P.MODEL])
        # tight by default: the thesis used TOL = 1e-13 (section 5.2); P's noise sets how small a cycle converges
        self.rtol, self.atol = rtol, atol
        self.max_steps = cfg.simulation.step_budget
        self.t_max = cfg.simulation.t_end

    def _to_crossing(self, y, sign: float, record: bool):
        stats = np.zeros(C.NSTATS, np.int64)
        ts, ys = np.empty(64), np.empty((64, 3))
        ts[0], ys[0] = 0.0, y
        status, t, y1, h, nout, ts, ys, k = dopri5.integrate(
            np.asarray(y, float), 0.0, self.t_max, 0.0, self.p, self.model, 0.0, self.rtol, self.atol,
            self.max_steps, 0.0 if record else NEVER, 0.0, np.array([kernels.X2], np.int64), np.array([sign]),
            ts, ys, 1, stats, np.zeros(1), 0.0)
        if status != C.EVENT:
            raise ShootingFailure(f"no crossing of x2 = 0 within {self.t_max:g} s ({C.STATUS_MESSAGES.get(status)})")
        return t, y1, (ys[:nout] if record else None)

    def __call__(self, z, record: bool = False):
        """``(P(z), T, rows)``: the next downward crossing from the section point ``z = (x1, e)`` (the
        state ``(x1, 0, e)`` in error coordinates), the time to it."""
        y = ERR.vector(x1=z[0], x2=0.0, e=z[1])
        t1, y1, rows1 = self._to_crossing(y, -1.0, record)  # x2 < 0 until it comes back up through 0
        y1[ERR.index("x2")] = 0.0
        t2, y2, rows2 = self._to_crossing(y1, 1.0, record)  # x2 > 0 until it goes down through 0
        rows = np.vstack([rows1, rows2]) if record else None
        return section_point(y2), t1 + t2, rows


def _jacobian(pmap: ReturnMap, z, scale):
    jac = np.empty((2, 2))
    for j in range(2):
        d = FD_STEP * max(abs(z[j]), scale[j])
        zp, zm = z.copy(), z.copy()
        zp[j] += d
        zm[j] -= d
        jac[:, j] = (pmap(zp)[0] - pmap(zm)[0]) / (2 * d)
    return jac


def cycle(cfg, r: float, z0, tol: float = 1e-6, max_iter: int = 12) -> CyclePoint:
    """Newton on ``P(z) = z`` at compensation scale ``r`` from the guess ``z0``."""
    pmap = ReturnMap(cfg, r)
    z = np.asarray(z0, float).copy()
    size = max(abs(z[0]), 1e-300)
    scale = np.array([size, max(abs(z[1]), 1e-3 * size)])
    for it in range(1, max_iter + 1):
        fz, T, _ = pmap(z)
        g = fz - z
        res = float(np.max(np.abs(g) / scale))
        if res < tol:
            jac = _jacobian(pmap, z, scale)
            _, T, rows = pmap(z, record=True)
            x = loop.to_layout(rows, loop.ERROR, pmap.p)[0]
            return CyclePoint(r, z, T, float(np.max(np.abs(loop.LAYOUT.column(x, "x1")))),
                              float(np.max(np.abs(loop.LAYOUT.column(x, "x2")))),
                              np.linalg.eigvals(jac), it, res)
        jac = _jacobian(pmap, z, scale)
        try:
            dz = np.linalg.solve(jac - np.eye(2), -g)
        except np.linalg.LinAlgError:
            raise ShootingFailure(f"r = {r}: singular Newton matrix") from None
        step = np.max(np.abs(dz) / scale)
        if step > 0.5:  # damped: stay near the cycle
            dz *= 0.5 / step
        z = z + dz
    raise ShootingFailure(f"r = {r}: Newton did not converge in {max_iter} iterations (residual {res:.3g})")


def start_from_simulation(cfg, r: float, t_settle: float = 150.0) -> np.ndarray:
    """A point on the section near the stable cycle at ``r``: simulate, then go to the section."""
    from ... import engine

    sim = config_mod.override(cfg, {"compensation.r": float(r), "simulation.t_end": t_settle})
    traj = engine.simulate(sim, detail=False)
    # error coordinates, e as integrated
    y = ERR.vector(x1=traj.state("x1")[-1], x2=traj.state("x2")[-1], e=traj.e[-1])
    pmap = ReturnMap(cfg, r)
    if ERR.column(y, "x2") <= 0.0:  # go up through 0 first
        _, y, _ = pmap._to_crossing(y, -1.0, False)
        y[ERR.index("x2")] = 0.0
    _, y, _ = pmap._to_crossing(y, 1.0, False)
    return section_point(y)


def follow(cfg, r_start: float = 1.05, r_min_offset: float = 1e-7, ratio: float = 0.5, progress=None
           ) -> NonsmoothBranch:
    """Stable cycles from ``r_start`` towards ``r = 1`` (``r - 1`` shrinking by ``ratio`` a step)."""
    t0 = time.perf_counter()
    points: list[CyclePoint] = []
    log: list[str] = []
    z = start_from_simulation(cfg, r_start)
    r = r_start
    stop = f"r - 1 below {r_min_offset:g}"
    while r - 1.0 >= r_min_offset:
        if len(points) >= 2:  # predictor: z scales like a power of (r - 1), fitted on the last two points
            a, b = points[-2], points[-1]
            lr = np.log((r - 1.0) / (b.r - 1.0)) / np.log((b.r - 1.0) / (a.r - 1.0))
            with np.errstate(divide="ignore", invalid="ignore"):
                growth = np.where(a.z * b.z > 0, np.abs(b.z / a.z), 1.0)
            z = b.z * growth**lr
        try:
            pt = cycle(cfg, r, z)
        except ShootingFailure as exc:
            stop = f"shooting failed at r - 1 = {r - 1.0:.3g}: {exc}"
            break
        points.append(pt)
        if progress is not None:
            progress(len(points), r)
        z = pt.z
        r = 1.0 + (r - 1.0) * ratio
    return NonsmoothBranch(points, stop, time.perf_counter() - t0, log)


@dataclass
class NonsmoothResult:
    """``fricobs continue`` on a non-smooth config: the stable branch for r > 1 (figures 5.9, 5.10)."""

    branch: NonsmoothBranch
    parameter: str = "compensation.r"

    @property
    def points(self) -> int:
        return len(self.branch.points)

    def summary(self, output: str | None = None) -> dict:
        pts = self.branch.points
        return {
            "output": output, "points": self.points, "hopf": [], "folds": [], "parameter": self.parameter,
            "start": "simulation", "method": "shooting on the section x2 = 0 (switch model)",
            "stop": self.branch.stop,
            "value_range": [float(min(p.r for p in pts)), float(max(p.r for p in pts))] if pts else [],
            "closest_to_1": float(min(p.r for p in pts) - 1.0) if pts else None,
            "stable_points": int(sum(p.stable for p in pts)), "wall_s": self.branch.wall_s,
            "messages": self.branch.log,
        }

    def tables(self, stride: int = 1, samples: int = 0) -> tuple[dict, dict]:
        pts = self.branch.points
        mult = np.array([[[m.real, m.imag] for m in p.multipliers] for p in pts]).reshape(len(pts), 2, 2)
        branch = {
            "value": np.array([p.r for p in pts]), "period": np.array([p.period for p in pts]),
            "x1_max": np.array([p.x1_max for p in pts]), "x2_max": np.array([p.x2_max for p in pts]),
            "section_x1": np.array([p.z[0] for p in pts]), "section_e": np.array([p.z[1] for p in pts]),
            "multipliers": mult, "stable": np.array([p.stable for p in pts]),
            "newton_iterations": np.array([p.iterations for p in pts]),
            "residual": np.array([p.residual for p in pts]),
        }
        attrs = {"branch": {"parameter": self.parameter, "start": "simulation", "stop": self.branch.stop,
                            "wall_s": self.branch.wall_s, "columns": list(branch),
                            "method": "Poincare shooting, section x2 = 0 downwards, state (x1, e)"}}
        return {"branch": branch}, attrs


def run(cfg, r_start: float = 1.05, r_min_offset: float = 1e-7, progress=None) -> NonsmoothResult:
    """The stable branch of the non-smooth loop (switch treatment) from ``r_start`` towards 1."""
    from ...errors import UserError

    if cfg.friction.model != "nonsmooth" or cfg.friction.treatment != "switch":
        raise UserError(f"{cfg.source}: friction.treatment: shooting on the non-smooth loop uses the switch model "
                        "(4.50); set friction.treatment: switch with eta")
    if not r_start > 1.0:
        raise UserError(f"{cfg.source}: compensation.r: the non-smooth branch starts at r > 1 (over-compensation)")
    return NonsmoothResult(follow(cfg, r_start, r_min_offset, progress=progress))
