#!/usr/bin/env python
"""Sweep benchmark: 1,000 points through ``fricobs.sweep`` against a plain scipy loop.

``.venv/bin/python bench/sweep.py`` runs the issue's sweep: 100 values of the
compensation scale ``r`` in [0.8, 1.1] x 10 seeded random initial states in
[-0.5, 0.5]^3, ``t_end = 200`` s, ``tail = 50`` s, on the packaged default
config (non-smooth friction, switch model, ``eta = 1e-9``, rtol 1e-10, atol
1e-12), with

* the in-process executor (``--workers 1``), the process pool with 2 workers
  and a Dask ``LocalCluster`` of 2 single-threaded workers: wall time of the
  whole :func:`fricobs.sweep.runner.run` call (lock, journal, executor start,
  every point, consolidation into HDF5 + CSV + Markdown), its start-up part,
  and a check that the three tables are identical;
* a plain Python loop of ``scipy.integrate.solve_ivp`` (RK45, the same
  tolerances, the hand-written right-hand side of ``bench/cases.py``) over a
  subsample of the points (``--scipy-points``, default 10, spread over ``r``
  and the initial states), extrapolated to all 1,000 points.

Prints a Markdown table; ``--output FILE`` also writes it.
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from cases import Case, make_scipy_problem  # noqa: E402

from fricobs import config, results  # noqa: E402
from fricobs.sweep import runner  # noqa: E402
from fricobs.sweep import spec as spec_mod  # noqa: E402

T_END, TAIL, N_R, N_IC = 200.0, 50.0, 100, 10
GOAL_WALL, GOAL_SCALING, GOAL_SCIPY = 5.0, 1.8, 100.0


def build():
    base = config.override(config.load(None), {"simulation.t_end": T_END})
    section = config.Section("sweep", {
        "axes": {"compensation.r": {"start": 0.8, "stop": 1.1, "num": N_R}},
        "initial_conditions": {"random": {"n": N_IC, "low": -0.5, "high": 0.5, "seed": 2024}},
        "tail": TAIL,
    }, "bench/sweep.py", {}, set())
    spec = spec_mod.parse(section, base)
    spec_mod.validate(base, spec)
    return base, spec


def run_fricobs(base, spec, folder: Path, label: str, repeats: int = 1, **kw) -> dict:
    """Best (lowest total) of ``repeats`` runs of the whole sweep, each into a fresh output."""
    runs = [_run_once(base, spec, folder, label, k, **kw) for k in range(max(repeats, 1))]
    best = min(runs, key=lambda r: r["total"])
    assert all(r["csv"] == best["csv"] for r in runs)  # the same table every time
    return best


def _run_once(base, spec, folder: Path, label: str, k: int, **kw) -> dict:
    out = folder / f"{label}-{k}.h5"

    def consolidate(table):
        attrs = {"axes": table.axes, "spec": spec.canonical(base), "points": len(table), "failed": table.failed}
        results.write_sweep(out, base, table.columns, table.arrays(), table.wall_s, attrs, "bench/sweep.py")
        table.write_csv(out.with_suffix(".csv"))
        table.write_markdown(out.with_suffix(".md"), label)

    t0 = time.perf_counter()
    outcome = runner.run(base, spec, out, consolidate=consolidate, **kw)
    total = time.perf_counter() - t0
    return {"label": label, "total": total, "startup": outcome.startup_s, "points_s": outcome.wall_s,
            "workers": outcome.workers, "executor": outcome.executor, "failed": outcome.failed,
            "csv": out.with_suffix(".csv").read_bytes(), "n": outcome.points,
            "classes": dict(zip(*np.unique(outcome.table.data["classification"], return_counts=True), strict=True))}


def run_scipy(base, spec, n: int) -> tuple[float, list[int]]:
    """Mean seconds per point of a plain solve_ivp (RK45) loop over ``n`` points spread over the sweep."""
    points = spec.points(base)
    total = len(points)
    picks = sorted({(k * (total // n) + k % N_IC) % total for k in range(n)})
    elapsed = []
    for i in picks:
        p = points[i]
        case = Case(f"p{i}", "sweep point", "switch", L=base.observer.L, x0=tuple(p["simulation.x0"]), t_end=T_END,
                    rtol=base.simulation.rtol, atol=base.simulation.atol, eta=base.friction.eta,
                    r=p["compensation.r"])
        fun, _ = make_scipy_problem(case)
        t0 = time.perf_counter()
        sol = solve_ivp(fun, (0.0, T_END), list(case.x0), method="RK45", rtol=case.rtol, atol=case.atol)
        elapsed.append(time.perf_counter() - t0)
        assert sol.success, sol.message
    return float(np.mean(elapsed)), picks


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--scipy-points", type=int, default=10, help="points of the scipy loop to time (default 10)")
    ap.add_argument("--no-dask", action="store_true", help="skip the Dask LocalCluster run")
    ap.add_argument("--repeats", type=int, default=2, help="runs per executor; the best total is reported (default 2)")
    ap.add_argument("--output", type=Path, help="also write the Markdown report here")
    args = ap.parse_args(argv)

    base, spec = build()
    rows = []
    with tempfile.TemporaryDirectory(prefix="fricobs-bench-") as tmp:
        folder = Path(tmp)
        rows.append(run_fricobs(base, spec, folder, "in-process", args.repeats, workers=1))
        rows.append(run_fricobs(base, spec, folder, "pool-2", args.repeats, workers=2))
        if not args.no_dask:
            rows.append(run_fricobs(base, spec, folder, "dask-local-2", args.repeats, workers=2, scheduler="local"))
    identical = all(r["csv"] == rows[0]["csv"] for r in rows)
    per_point, picks = run_scipy(base, spec, args.scipy_points)
    scipy_total = per_point * rows[0]["n"]
    one, two = rows[0], rows[1]

    lines = [f"# fricobs sweep benchmark ({time.strftime('%Y-%m-%d %H:%M')})", "",
             f"{one['n']} points: {N_R} values of r in [0.8, 1.1] x {N_IC} seeded random initial states in "
             f"[-0.5, 0.5]^3; t_end = {T_END:g} s, tail = {TAIL:g} s; packaged default config (non-smooth, "
             f"switch, eta = 1e-9, rtol = 1e-10, atol = 1e-12). Classes: "
             + ", ".join(f"{k} {v}" for k, v in one["classes"].items()) + ".",
             f"Machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, Python "
             f"{platform.python_version()}. Total = the whole `runner.run` call (lock, journal, executor start, "
             f"points, HDF5 + CSV + Markdown), best of {args.repeats} runs per executor.", "",
             "| executor | workers | total [s] | start-up [s] | points [s] | points/s | speed-up vs 1 worker | "
             "vs scipy loop |",
             "|---|---:|---:|---:|---:|---:|---:|---:|"]
    for r in rows:
        lines.append(f"| {r['executor']} | {r['workers']} | {r['total']:.2f} | {r['startup']:.2f} | "
                     f"{r['points_s']:.2f} | {r['n'] / r['total']:.0f} | {one['total'] / r['total']:.2f}x | "
                     f"{scipy_total / r['total']:.0f}x |")
    lines.append(f"| scipy solve_ivp RK45 loop (extrapolated) | 1 | {scipy_total:.0f} | - | - | "
                 f"{1 / per_point:.2f} | - | 1x |")
    lines += ["", f"scipy: {len(picks)} points timed (indices {', '.join(map(str, picks))}), "
              f"{per_point:.3f} s per point on average, extrapolated x {one['n']}.", "",
              "| goal | measured | verdict |", "|---|---:|---|",
              f"| 2 workers under {GOAL_WALL:g} s wall | {two['total']:.2f} s | "
              f"{'met' if two['total'] < GOAL_WALL else '**missed**'} |",
              f"| 2 workers >= {GOAL_SCALING:g}x 1 worker | {one['total'] / two['total']:.2f}x | "
              f"{'met' if one['total'] / two['total'] >= GOAL_SCALING else '**missed**'} |",
              f"| 2 workers >= {GOAL_SCIPY:g}x the scipy loop | {scipy_total / two['total']:.0f}x | "
              f"{'met' if scipy_total / two['total'] >= GOAL_SCIPY else '**missed**'} |",
              f"| identical tables (all executors) | {'yes' if identical else 'NO'} | "
              f"{'met' if identical else '**missed**'} |"]
    text = "\n".join(lines) + "\n"
    sys.stdout.write(text)
    if args.output:
        args.output.write_text(text)
    return 0 if identical and not any(r["failed"] for r in rows) and math.isfinite(scipy_total) else 1


if __name__ == "__main__":
    sys.exit(main())
