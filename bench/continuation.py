#!/usr/bin/env python
"""Continuation benchmark (issue 12): the branch of Table 5.2's first row from the Hopf point through the fold.

``.venv/bin/python bench/continuation.py`` continues the limit cycles of the
smooth loop (5.1) with eps = 1e4, n1 = 0.4, n2 = 0.02, L = 73.5 and the average
friction of Table 2.1 in ``r``: from the Hopf point r_b (5.6) (orbits of L2 size
1e-9 rad upwards) through the fold r_Fold, stopping 5 points after it; the fold
is refined by collocation (Brent's method on the tangent) and confirmed by
shooting. The first run (untimed) loads the compiled kernels from numba's
cache; then ``--repeat`` timed runs, best and median reported. Prints a Markdown
table; ``--output FILE`` also writes it.
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import time
from pathlib import Path

from fricobs import config
from fricobs.analysis.continuation import branch as B
from fricobs.analysis.continuation import driver
from fricobs.analysis.continuation import shooting as SH
from fricobs.analysis.continuation.system import loop_system

SETS = ["friction.model=smooth", "friction.treatment=", "friction.eta=", "friction.eps=1e4", "observer.L=73.5",
        "controller.n2=0.02"]


def one_run(cfg):
    settings = B.Settings(stop_after_folds=1, points_after_fold=5)
    t0 = time.perf_counter()
    res = driver.run(cfg, settings=settings, confirm=False)
    t_branch = time.perf_counter() - t0
    fold = res.branch.of_kind("fold")[0]
    t1 = time.perf_counter()
    sf = SH.fold(loop_system(cfg), *SH.from_orbit(fold.details["orbit"]))
    t_shoot = time.perf_counter() - t1
    return res, fold, sf, t_branch, t_shoot


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--output", type=Path)
    args = ap.parse_args(argv)
    cfg = config.load(None, SETS)
    t0 = time.perf_counter()
    one_run(cfg)  # warm-up: numba cache load (or compilation)
    warm = time.perf_counter() - t0
    runs = [one_run(cfg) for _ in range(args.repeat)]
    res, fold, sf, _, _ = runs[-1]
    tb = [r[3] for r in runs]
    ts = [r[4] for r in runs]
    hopf = res.hopf[0]
    lines = [
        "| quantity | value |",
        "| --- | --- |",
        f"| branch points (Hopf point -> fold + 5) | {res.points} |",
        f"| continuation wall time, best / median of {args.repeat} | {min(tb):.2f} s / {statistics.median(tb):.2f} s |",
        f"| fold check by shooting, best / median | {min(ts):.2f} s / {statistics.median(ts):.2f} s |",
        f"| first run (cache load or compile, + both) | {warm:.2f} s |",
        f"| r_b (thesis 1.05282) | {hopf['r']:.7f} |",
        f"| r_Fold collocation (thesis 1.000612) | {fold.value:.10f} |",
        f"| r_Fold shooting | {sf.value:.10f} (differs {abs(sf.value - fold.value):.1e}) |",
        f"| machine | {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
        f"Python {platform.python_version()} |",
    ]
    text = "\n".join(lines)
    print(text)
    if args.output:
        args.output.write_text(text + "\n")


if __name__ == "__main__":
    main()
