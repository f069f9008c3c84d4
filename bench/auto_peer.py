#!/usr/bin/env python
"""The AUTO-07p side of the continuation benchmark (issue 22): the Table 5.2 branch in AUTO-07p through ``bifpy``.

Optional: ``bifpy`` (PyPI) builds the vendored AUTO-07p Fortran sources with
``gfortran``; ``make bench-peers`` installs both. Without it :func:`available`
is False and ``bench/continuation.py`` says so instead of reporting a ratio.

The same branch as ``fricobs continue configs/table-5.2.yaml``: the origin's
Hopf point r_b, the unstable cycles down to the fold r_Fold, the stable cycles
up to r = 1.01, Floquet multipliers at every point. AUTO is given the same
vector field and its analytic Jacobian (fricobs's compiled model kernels, called
back from Fortran through Python: that is how bifpy runs a Python model), the
same collocation degree (NCOL = 4) and an adaptive mesh (IAD = 3). Three AUTO
runs make the branch: the equilibrium in r up to its Hopf point (HB), the cycles
from there to the first fold (LP, STOP LP1), and from the fold on until r = 1.01
(UZSTOP). Every run is a subprocess of bifpy's; its wall time is counted.

``.venv/bin/python bench/auto_peer.py`` prints the AUTO branch's numbers.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

NTST = 128  # AUTO mesh intervals (adapted, IAD = 3): with 32 or 64 AUTO stops short of r = 1.01 past the fold
UNTIL = 1.01


def available() -> str | None:
    """None if bifpy (and so AUTO-07p) can be imported, else the reason."""
    try:
        import bifpy.auto  # noqa: F401
    except Exception as exc:  # not installed, or its Fortran library did not build
        return f"{type(exc).__name__}: {exc}"
    return None


@dataclass
class AutoBranch:
    points: int  # points of the periodic-orbit runs (Hopf -> fold -> UNTIL)
    wall_s: float  # the periodic-orbit runs
    wall_equilibrium_s: float  # the equilibrium run to the Hopf point
    hopf: float
    folds: list[float]
    last_r: float
    last_x1_max: float  # max x1 of the last cycle (the stable one at r = UNTIL)
    last_period: float
    trivial_error: float  # largest |mu - 1| of the multiplier nearest 1 over the branch
    ntst: int
    runs: list[str] = field(default_factory=list)

    @property
    def per_point_s(self) -> float:
        return self.wall_s / max(self.points, 1)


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


def _stable(point) -> bool:
    """Whether AUTO's point has every multiplier but the trivial one (the nearest 1) inside the unit circle."""
    mu = np.asarray(point.floquet_multipliers or (), complex)
    if mu.size == 0:
        return False
    rest = np.delete(mu, int(np.argmin(np.abs(mu - 1.0))))
    return bool(np.all(np.abs(rest) < 1.0))


def run(cfg, *, ntst: int = NTST, until: float = UNTIL) -> AutoBranch:
    """The branch of ``cfg`` (the loop of configs/table-5.2.yaml) in AUTO-07p."""
    from bifpy import auto
    from bifpy.results import PointType

    from fricobs import config as config_mod
    from fricobs.analysis.continuation.system import loop_system

    system = loop_system(config_mod.override(cfg, {"compensation.r": 1.04}), "compensation.r")
    func, jac, stpnt = _model(system)
    base = dict(ndim=system.n, npar=12, ncol=4, iad=3, isp=2, ilp=1, itmx=9, itnw=7, nwtn=3, jac=1, iplt=0,
                epsl=1e-10, epsu=1e-10, epss=1e-8, a0=0.0, a1=1e300, mxbf=0, iid=2)
    # 1. the equilibrium (the origin) in r, from 1.04 up to its Hopf point
    t0 = time.perf_counter()
    eq = auto.run(func, stpnt, dict(base, ips=auto.IPS_EQUILIBRIUM, nmx=50, ntst=ntst, ds=0.002, dsmin=1e-6,
                                    dsmax=0.01, rl0=0.9, rl1=1.2), icu=[1], jac=jac, stop=["HB1"])
    wall_eq = time.perf_counter() - t0
    hb = next(p for b in eq.branches for p in b.points if p.point_type == PointType.HOPF_BIFURCATION)
    po = dict(base, ips=auto.IPS_PERIODIC_ORBIT, ntst=ntst, ds=-1e-4, dsmin=1e-8, dsmax=0.05, rl0=0.9, rl1=1.2)
    # 2. the cycles from the Hopf point to the first fold
    t1 = time.perf_counter()
    down = auto.restart(func, dict(po, nmx=2000), hb, icu=[1, auto.PERIOD_INDEX], isw=auto.ISW_HOPF_TO_PERIODIC_ORBIT,
                        source_ips=auto.IPS_EQUILIBRIUM, jac=jac, stop=["LP1"])
    pts_down = [p for b in down.branches for p in b.points]
    lp = next(p for p in pts_down if p.point_type == PointType.FOLD)
    # 3. from the fold on, up to r = until (the stable side)
    up = auto.restart(func, dict(po, nmx=2000, ds=1e-3), lp, icu=[1, auto.PERIOD_INDEX], isw=1, jac=jac,
                      uzstop={1: until})
    wall = time.perf_counter() - t1
    pts_up = [p for b in up.branches for p in b.points]
    if not _stable(pts_up[-1]):  # went back along the unstable cycles: the other direction from the fold
        t2 = time.perf_counter()
        up = auto.restart(func, dict(po, nmx=2000, ds=-1e-3), lp, icu=[1, auto.PERIOD_INDEX], isw=1, jac=jac,
                          uzstop={1: until})
        wall += time.perf_counter() - t2
        pts_up = [p for b in up.branches for p in b.points]
        if not _stable(pts_up[-1]):
            raise RuntimeError("AUTO did not reach the stable cycles past the fold in either direction")
    pts = pts_down + pts_up
    triv = []
    for p in pts:
        mu = p.floquet_multipliers
        if mu:
            triv.append(float(np.min(np.abs(np.asarray(mu, complex) - 1.0))))
    folds = sorted({round(float(p.parameters[0]), 15) for p in pts if p.point_type == PointType.FOLD})
    return AutoBranch(points=len(pts), wall_s=wall, wall_equilibrium_s=wall_eq, hopf=float(hb.parameters[0]),
                      folds=folds, last_r=float(pts[-1].parameters[0]),
                      last_x1_max=float(np.max(np.asarray(pts[-1].periodic_orbit.state)[:, 0])),
                      last_period=float(pts[-1].periodic_orbit.period),
                      trivial_error=max(triv) if triv else math.nan, ntst=ntst,
                      runs=[f"equilibrium: {sum(len(b.points) for b in eq.branches)} points",
                            f"Hopf -> LP1: {len(pts_down)} points", f"LP1 -> r = {until:g}: {len(pts_up)} points"])


def main():
    from fricobs import config

    why = available()
    if why:
        print(f"AUTO-07p not available ({why}); make bench-peers installs bifpy")
        return
    res = run(config.load("configs/table-5.2.yaml", []))
    print(res)


if __name__ == "__main__":
    main()
