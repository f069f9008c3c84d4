#!/usr/bin/env python
"""The AUTO-07p side of the continuation benchmark (issues 22, 31): the Table 5.2 branch in AUTO-07p through ``bifpy``.

Optional: ``bifpy`` (PyPI) builds the vendored AUTO-07p Fortran sources with
``gfortran``; ``make bench-peers`` installs both. Without it :func:`available`
says why and ``bench/continuation.py`` and ``bench/peers.py`` report that
instead of a ratio.

The same branch as ``fricobs continue configs/table-5.2.yaml``: the origin's
Hopf point r_b, the unstable cycles down to the fold r_Fold, the stable cycles
up to r = 1.01, Floquet multipliers at every point. AUTO gets the same vector
field with its analytic Jacobian, the same collocation degree (NCOL = 4) and an
adaptive mesh (IAD = 3). Three AUTO runs make the branch: the equilibrium in r
up to its Hopf point (HB), the cycles from there to the first fold (LP, STOP
LP1), and from the fold on, in the same direction along the branch, until
r = 1.01 (UZSTOP; should that end on an unstable cycle, the other direction is
run too and counted). Every run is a subprocess of bifpy's; its wall time is
counted.

Two ways to give AUTO the model (``run(..., transpile=...)``):

* callbacks (``transpile=False``): fricobs's compiled kernels called back from
  AUTO's Fortran through Python (that is how bifpy runs a Python model), the
  analytic Jacobian too;
* natively compiled (``transpile=True``, the way bifpy's docs recommend for
  speed): the loop (5.1) written out in plain Python arithmetic from
  docs/model.md (:func:`native_model`), which bifpy traces with sympy into a
  Fortran equation file, compiles with gfortran and links into a standalone
  AUTO-07p executable, with the analytic Jacobian traced the same way. Each run
  traces, compiles, links and runs its own executable: :class:`AutoBranch`
  keeps the executables' own time (``exe_s``) beside the whole calls'
  (``wall_s``). The written-out field and Jacobian are checked against
  fricobs's kernels at a few states before AUTO runs.

AUTO's constants (:data:`CONSTANTS`) are the fastest of those tried on the four
Table 5.2 rows that give the same folds as the tight EPSL = EPSU = 1e-10 of
issue 22 to the 11 digits AUTO writes: EPSL = EPSU = EPSS = 1e-8, DS = 1e-3 to the
fold and 1e-2 after it, DSMAX = 0.5. EPSL = EPSU = 1e-10 takes 1.5-2.5x the points
for the same folds; EPSL = EPSU = 1e-7 (EPSS = 1e-5) is up to 1.5x faster but moves
a fold by up to 8e-10; larger steps, a larger ITNW, NTST 64 or NCOL 3 make AUTO
stop short of r = 1.01 (no convergence at the minimum step, MX) past r = 1.005.
With eps = 1e6 AUTO stops (MX) near r = 1.00023 at NTST 128 with any of these.

``.venv/bin/python bench/auto_peer.py [--transpile] [--set key=value ...]`` prints the AUTO branch's numbers.
"""

from __future__ import annotations

import contextlib
import math
import shutil
import time
from dataclasses import dataclass, field

import numpy as np

NTST = 128  # AUTO mesh intervals (adapted, IAD = 3): with 32 or 64 AUTO stops short of r = 1.01 past the fold
UNTIL = 1.01
CONSTANTS = dict(ncol=4, iad=3, isp=2, ilp=1, itmx=9, itnw=7, nwtn=3, jac=1, iplt=0, epsl=1e-8, epsu=1e-8,
                 epss=1e-8, a0=0.0, a1=1e300, mxbf=0, iid=2)
DS_TO_FOLD, DS_AFTER_FOLD, DSMAX = 1e-3, 1e-2, 0.5


def available(transpile: bool = False) -> str | None:
    """None if bifpy (and so AUTO-07p) can be imported (and, for ``transpile``, gfortran is on PATH), else why
    not."""
    try:
        import bifpy.auto  # noqa: F401
    except Exception as exc:  # not installed, or its Fortran library did not build
        return f"{type(exc).__name__}: {exc}"
    if transpile and shutil.which("gfortran") is None:
        return "gfortran is not on PATH (bifpy's transpile=True compiles the model with it)"
    return None


@dataclass
class AutoBranch:
    points: int  # points of the periodic-orbit runs (Hopf -> fold -> until)
    wall_s: float  # the periodic-orbit runs, whole calls
    wall_equilibrium_s: float  # the equilibrium run to the Hopf point
    hopf: float
    folds: list[float]
    last_r: float
    last_x1_max: float  # max x1 of the last cycle (the stable one at r = until)
    last_period: float
    trivial_error: float  # largest |mu - 1| of the multiplier nearest 1 over the branch
    ntst: int
    until: float = UNTIL
    runs: list[str] = field(default_factory=list)
    transpile: bool = False
    exe_s: float | None = None  # transpile: the AUTO executables' own time in the periodic-orbit runs
    exe_equilibrium_s: float | None = None  # ... and in the equilibrium run
    build_s: float | None = None  # transpile: gfortran compiling and linking, all runs

    @property
    def per_point_s(self) -> float:
        return self.wall_s / max(self.points, 1)

    @property
    def total_s(self) -> float:
        """The three runs, whole calls."""
        return self.wall_s + self.wall_equilibrium_s

    @property
    def exe_total_s(self) -> float | None:
        """transpile: the executables alone, all runs."""
        return None if self.exe_s is None else self.exe_s + (self.exe_equilibrium_s or 0.0)

    @property
    def reached(self) -> bool:
        """Whether the branch got to r = until (else AUTO stopped short: no convergence at the minimum step)."""
        return self.last_r >= self.until - 1e-7


def _model(system):
    """func and jac in bifpy's conventions for the loop system (parameter r in PAR(1))."""
    n = system.n

    def func(state, par):
        return system.field(np.asarray(state[:n], float), float(par[0]))

    def jac(state, par):
        y = np.asarray(state[:n], float)
        v = float(par[0])
        dp = system.fd_step(v)
        dfdp = (system.field(y, v + dp) - system.field(y, v - dp)) / (2 * dp)
        # one column per free parameter (icu): r, then the period and any other, whose columns AUTO does
        # not read from the model
        return system.jacobian(y, v), np.column_stack([dfdp, np.zeros(n), np.zeros(n)])

    def stpnt(state, par, t):
        state[:n] = 0.0
        par[0] = system.value

    return func, jac, stpnt


def native_model(cfg, r0: float):
    """func, stpnt and jac for bifpy's ``transpile=True``: the smooth loop (5.1) of docs/model.md in estimate
    coordinates ``[x1, x2, xh]``, r in PAR(1), the config's other parameters as literals.

    Plain arithmetic and ``math`` functions only, so that bifpy can trace it into Fortran; symmetric smooth
    friction (3.1), the thesis's loop without further blocks. ``jac(nicu)`` is the analytic Jacobian with
    ``nicu`` parameter columns (r, then the period's, which the field does not depend on). It is written by
    hand because bifpy's own ``AUTO_JACOBIAN`` differentiates ``|v|`` into sympy's ``sign``, which it prints
    as Fortran that gfortran rejects (a complex ``merge``); written with ``sign(v) atan(eps v) =
    atan(eps |v|)`` the derivative needs no sign at all."""
    fr = cfg.friction
    if fr.model != "smooth" or fr.positive is not None or fr.negative is not None:
        raise ValueError("the native AUTO model is the thesis's loop with symmetric smooth friction (3.1)")
    Jm, n1, n2, L = float(cfg.plant.J), float(cfg.controller.n1), float(cfg.controller.n2), float(cfg.observer.L)
    Fs, Fc, vs, b, beta, eps = (float(v) for v in (fr.Fs, fr.Fc, fr.vs, fr.b, fr.beta, fr.eps))
    b_obs = float(cfg.observer.b) if cfg.observer.b is not None else b
    b1, b4, k, dF = n1 / Jm, (L * Jm + b_obs + n2) / Jm, 2.0 / math.pi, Fs - Fc

    def stribeck_exp(v):  # exp(-(|v| / vs)^beta), the Stribeck term of (2.2)
        s = abs(v) / vs
        return math.exp(-(s if beta == 1.0 else s**beta))

    def phi(v):  # the smooth friction (3.1) without its viscous part
        return k * (Fc + dF * stribeck_exp(v)) * math.atan(eps * v)

    def dphi(v):
        s = abs(v) / vs
        slope = dF / vs * (1.0 if beta == 1.0 else beta * s ** (beta - 1.0)) * stribeck_exp(v)
        return k * ((Fc + dF * stribeck_exp(v)) * eps / (1.0 + (eps * v) ** 2) - slope * math.atan(eps * abs(v)))

    def func(state, par):
        x1, x2, xh = state[0], state[1], state[2]
        uc = -n1 * x1 - n2 * xh
        return [x2, (uc + par[0] * phi(xh) - b * x2 - phi(x2)) / Jm, -b1 * x1 + L * x2 - b4 * xh]

    def jac(nicu: int):
        def jacobian(state, par):
            x2, xh = state[1], state[2]
            dfdu = [[0.0, 1.0, 0.0], [-n1 / Jm, (-b - dphi(x2)) / Jm, (-n2 + par[0] * dphi(xh)) / Jm],
                    [-b1, L, -b4]]
            dfdp = [[0.0] * nicu, [phi(xh) / Jm] + [0.0] * (nicu - 1), [0.0] * nicu]
            return dfdu, dfdp

        return jacobian

    def stpnt(state, par, t):
        state[0] = 0.0
        state[1] = 0.0
        state[2] = 0.0
        par[0] = r0

    return func, stpnt, jac


def _check_native(func, jac, system, value: float):
    """The written-out field and Jacobian against fricobs's kernels at a few states (the same model)."""
    rng = np.random.default_rng(5)
    for y in rng.normal(scale=[0.05, 0.05, 0.05], size=(8, 3)):
        a = np.asarray(func(y, [value]), float)
        ref = system.field(y, value)
        if not np.allclose(a, ref, rtol=1e-12, atol=1e-12 * np.max(np.abs(ref))):
            raise RuntimeError(f"the native AUTO field differs from fricobs's at {y}: {a} vs {ref}")
        dfdu = np.asarray(jac(1)(y, [value])[0], float)
        ref = system.jacobian(y, value)
        if not np.allclose(dfdu, ref, rtol=1e-9, atol=1e-9 * np.max(np.abs(ref))):
            raise RuntimeError(f"the native AUTO Jacobian differs from fricobs's at {y}: {dfdu} vs {ref}")


class _TimedSubprocess:
    """Stands in for the ``subprocess`` module in bifpy's native path: times its ``run`` calls, gfortran
    (compiling and linking the equation file) apart from the AUTO executable itself."""

    def __init__(self, module, times: dict):
        self._module, self._times = module, times

    def __getattr__(self, name):
        return getattr(self._module, name)

    def run(self, cmd, *args, **kwargs):
        t0 = time.perf_counter()
        try:
            return self._module.run(cmd, *args, **kwargs)
        finally:
            key = "build" if str(cmd[0]) == "gfortran" else "exe"
            self._times[key] = self._times.get(key, 0.0) + time.perf_counter() - t0


@contextlib.contextmanager
def _timed_subprocesses(times: dict):
    from bifpy.auto import _process

    module = _process.subprocess
    _process.subprocess = _TimedSubprocess(module, times)
    try:
        yield times
    finally:
        _process.subprocess = module


def _stable(point) -> bool:
    """Whether AUTO's point has every multiplier but the trivial one (the nearest 1) inside the unit circle."""
    mu = np.asarray(point.floquet_multipliers or (), complex)
    if mu.size == 0:
        return False
    rest = np.delete(mu, int(np.argmin(np.abs(mu - 1.0))))
    return bool(np.all(np.abs(rest) < 1.0))


def run(cfg, *, ntst: int = NTST, until: float = UNTIL, transpile: bool = False) -> AutoBranch:
    """The branch of ``cfg`` (the loop of configs/table-5.2.yaml) in AUTO-07p, from the Hopf point through the
    fold to r = ``until``: through Python callbacks into fricobs's kernels, or (``transpile``) natively compiled
    from :func:`native_model`."""
    from bifpy import auto
    from bifpy.results import PointType

    from fricobs import config as config_mod
    from fricobs.analysis.continuation.system import loop_system

    r0 = 1.04
    system = loop_system(config_mod.override(cfg, {"compensation.r": r0}), "compensation.r")
    if transpile:
        func, stpnt, jac_of = native_model(cfg, r0)
        _check_native(func, jac_of, system, r0)
        jac_eq, jac, kw = jac_of(1), jac_of(2), {"transpile": True}
    else:
        func, jac, stpnt = _model(system)
        jac_eq, kw = jac, {}
    base = dict(CONSTANTS, ndim=system.n, npar=12)
    times: dict = {}
    with _timed_subprocesses(times) if transpile else contextlib.nullcontext():
        # 1. the equilibrium (the origin) in r, from r0 up to its Hopf point
        t0 = time.perf_counter()
        eq = auto.run(func, stpnt, dict(base, ips=auto.IPS_EQUILIBRIUM, nmx=50, ntst=ntst, ds=0.002, dsmin=1e-6,
                                        dsmax=0.01, rl0=0.9, rl1=1.2), icu=[1], jac=jac_eq, stop=["HB1"], **kw)
        wall_eq = time.perf_counter() - t0
        exe_eq = times.get("exe")
        hb = next(p for b in eq.branches for p in b.points if p.point_type == PointType.HOPF_BIFURCATION)
        po = dict(base, ips=auto.IPS_PERIODIC_ORBIT, ntst=ntst, nmx=3000, dsmin=1e-8, dsmax=DSMAX, rl0=0.9, rl1=1.2)
        # 2. the cycles from the Hopf point (down in r) to the first fold
        t1 = time.perf_counter()
        down = auto.restart(func, dict(po, ds=-DS_TO_FOLD), hb, icu=[1, auto.PERIOD_INDEX],
                            isw=auto.ISW_HOPF_TO_PERIODIC_ORBIT, source_ips=auto.IPS_EQUILIBRIUM, jac=jac,
                            stop=["LP1"], **kw)
        pts_down = [p for b in down.branches for p in b.points]
        lp = next(p for p in pts_down if p.point_type == PointType.FOLD)
        # 3. from the fold on, in the same direction along the branch (the larger, stable cycles), to r = until
        pts_up, tried = [], []
        for sign in (-1.0, 1.0):
            up = auto.restart(func, dict(po, ds=sign * DS_AFTER_FOLD), lp, icu=[1, auto.PERIOD_INDEX], isw=1,
                              jac=jac, uzstop={1: until}, **kw)
            pts_up = [p for b in up.branches for p in b.points]
            tried.append(len(pts_up))
            if _stable(pts_up[-1]):
                break
        else:
            raise RuntimeError("AUTO did not reach the stable cycles past the fold in either direction")
        wall = time.perf_counter() - t1
    pts = pts_down + pts_up
    triv = []
    for p in pts:
        mu = p.floquet_multipliers
        if mu:
            triv.append(float(np.min(np.abs(np.asarray(mu, complex) - 1.0))))
    folds = sorted({round(float(p.parameters[0]), 15) for p in pts if p.point_type == PointType.FOLD})
    after = f"LP1 -> r = {until:g}: {len(pts_up)} points" + (
        f" (after {tried[0]} points back along the unstable cycles)" if len(tried) > 1 else "")
    res = AutoBranch(points=len(pts), wall_s=wall, wall_equilibrium_s=wall_eq, hopf=float(hb.parameters[0]),
                     folds=folds, last_r=float(pts[-1].parameters[0]),
                     last_x1_max=float(np.max(np.asarray(pts[-1].periodic_orbit.state)[:, 0])),
                     last_period=float(pts[-1].periodic_orbit.period),
                     trivial_error=max(triv) if triv else math.nan, ntst=ntst, until=until,
                     runs=[f"equilibrium: {sum(len(b.points) for b in eq.branches)} points",
                           f"Hopf -> LP1: {len(pts_down)} points", after], transpile=transpile)
    if transpile:
        res.exe_equilibrium_s = exe_eq
        res.exe_s = times.get("exe", 0.0) - (exe_eq or 0.0)
        res.build_s = times.get("build", 0.0)
    return res


def main(argv=None):
    import argparse

    from fricobs import config

    ap = argparse.ArgumentParser(description="The Table 5.2 branch in AUTO-07p through bifpy")
    ap.add_argument("--transpile", action="store_true", help="natively compiled (bifpy transpile=True)")
    ap.add_argument("--set", action="append", default=[], help="a config override, key=value (as fricobs --set)")
    ap.add_argument("--ntst", type=int, default=NTST)
    ap.add_argument("--until", type=float, default=UNTIL)
    args = ap.parse_args(argv)
    why = available(args.transpile)
    if why:
        print(f"AUTO-07p not available ({why}); make bench-peers installs bifpy")
        return
    t0 = time.perf_counter()
    res = run(config.load("configs/table-5.2.yaml", args.set), ntst=args.ntst, until=args.until,
              transpile=args.transpile)
    print(res)
    print(f"whole: {time.perf_counter() - t0:.2f} s; reached r = {args.until:g}: {res.reached}")


if __name__ == "__main__":
    main()
