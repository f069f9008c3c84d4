#!/usr/bin/env python
"""Continuation benchmark (issues 12, 22, 31): the Table 5.2 branch as a user runs it, beside AUTO-07p.

``.venv/bin/python bench/continuation.py`` times the full default command

    fricobs continue configs/table-5.2.yaml -o <tmp>/t52.h5 --json

as a separate process (start-up, compiled-kernel cache load, the branch from the
Hopf point r_b through the fold r_Fold to the stable cycles at r = 1.01 with
the Floquet multipliers of every point, what the command does by default besides
(the shooting check of the fold; the figure only with ``--plot`` since issue 31)
and the HDF5 file) and, where AUTO-07p is installed (``bifpy``: ``make
bench-peers``), the same branch in AUTO-07p (``bench/auto_peer.py``) in the same
run, alternating with it, ``--repeat`` times each after one untimed warm-up of
fricobs: AUTO natively compiled (bifpy ``transpile=True``, the model traced into
Fortran: the executables alone and the whole calls) and AUTO through Python
callbacks into fricobs's kernels. Reports medians, the ratio per point and per
branch, and how closely they agree (folds, trivial multipliers). The four Table
5.2 rows side by side: ``bench/peers.py``. Without AUTO it says so and compares the
per-point time with the stored AUTO figure of issue 22 (0.08 s a point), flagged
as not side by side. Prints a Markdown table; ``--output FILE`` also writes it.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
CONFIG = "configs/table-5.2.yaml"
STORED_AUTO_PER_POINT = 0.08  # s, issue 22: AUTO-07p via bifpy, 400 points through the fold in 31 s
sys.path.insert(0, str(HERE))

import auto_peer  # noqa: E402


def fricobs_run(tmp: Path, sets=()) -> dict:
    """``fricobs continue CONFIG [--set s ...] -o ... --json`` as a process: its JSON, plus ``command_wall_s``."""
    exe = Path(sys.executable).with_name("fricobs")
    cmd = [str(exe), "continue", CONFIG, "-o", str(tmp / "t52.h5"), "--json"]
    for s in sets:
        cmd += ["--set", s]
    t0 = time.perf_counter()
    out = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, check=False)
    wall = time.perf_counter() - t0
    if out.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} failed ({out.returncode}):\n{out.stderr[-2000:]}")
    payload = json.loads(out.stdout)
    payload["command_wall_s"] = wall
    return payload


def auto_run(cfg, transpile: bool = False):
    t0 = time.perf_counter()
    res = auto_peer.run(cfg, transpile=transpile)
    res.total_wall_s = time.perf_counter() - t0
    return res


def med(values):
    return statistics.median(values)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--output", type=Path)
    ap.add_argument("--no-auto", action="store_true", help="leave AUTO-07p out even if it is installed")
    args = ap.parse_args(argv)
    from fricobs import config

    cfg = config.load(str(ROOT / CONFIG), [])
    why = {}
    for name, transpile in (("native", True), ("callbacks", False)):
        why[name] = "left out (--no-auto)" if args.no_auto else auto_peer.available(transpile)
    runs: dict = {"native": [], "callbacks": []}
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        fricobs_run(tmp)  # warm-up: numba cache load (or compilation); AUTO's Fortran needs none
        fr = []
        for _ in range(args.repeat):  # alternating, so that the load of the shared machine hits all alike
            fr.append(fricobs_run(tmp))
            for name, transpile in (("native", True), ("callbacks", False)):
                if why[name] is None:
                    try:
                        runs[name].append(auto_run(cfg, transpile))
                    except Exception as exc:  # AUTO installed but failing: say so, no ratio
                        why[name] = f"installed, but the AUTO run failed: {type(exc).__name__}: {exc}"
    last = fr[-1]
    points = last["points"]
    cmd_wall = med([r["command_wall_s"] for r in fr])
    branch_wall = med([r["wall_s"] for r in fr])
    fold = last["folds"][0] if last["folds"] else {}
    names = [n for n in ("native", "callbacks") if why[n] is None and runs[n]]
    titles = {"native": "AUTO-07p natively compiled (bifpy transpile=True)",
              "callbacks": "AUTO-07p through Python callbacks"}
    lines = [
        f"`fricobs continue {CONFIG}` (the full command as a user runs it) against AUTO-07p on the same branch: "
        f"Hopf point -> fold -> stable cycles at r = 1.01, Floquet multipliers at every point. Medians of "
        f"{args.repeat} alternating runs (fricobs after one warm-up run: its compiled-kernel cache). AUTO: NTST = "
        f"{auto_peer.NTST}, NCOL = 4, adaptive mesh, analytic Jacobian, EPSL = EPSU = EPSS = 1e-8 "
        "(bench/auto_peer.py); natively compiled, its whole calls include tracing the model with sympy and "
        "gfortran, the executables alone do not.",
        "",
        "| quantity | fricobs | " + " | ".join(titles[n] for n in names) + " |",
        "| --- | --- |" + " --- |" * len(names),
    ]
    missing = [f"{titles[n]} not run: {why[n]} (make bench-peers installs it)" for n in ("native", "callbacks")
               if n not in names]
    if names:
        au = {n: runs[n][-1] for n in names}
        total = {n: med([x.total_wall_s for x in runs[n]]) for n in names}
        alone = {n: med([x.exe_total_s if n == "native" else x.wall_s for x in runs[n]]) for n in names}
        per_point = {n: med([(x.exe_s if n == "native" else x.wall_s) / max(x.points, 1) for x in runs[n]])
                     for n in names}

        def row(label, f_cell, fn):
            return f"| {label} | {f_cell} | " + " | ".join(fn(n) for n in names) + " |"

        lines += [
            row("branch points", str(points), lambda n: f"{au[n].points}" + (
                "" if au[n].reached else f" (stopped short of r = {au[n].until:g}: no convergence, MX)")),
            row("last r", f"{last['last_value']:.6f}", lambda n: f"{au[n].last_r:.6f}"),
            row("wall per branch: full command / AUTO's three calls", f"{cmd_wall:.2f} s",
                lambda n: f"{total[n]:.2f} s"),
            row("wall per branch: the continuation alone (fricobs wall_s; AUTO native: its executables; "
                "callbacks: the cycle runs)", f"{branch_wall:.2f} s", lambda n: f"{alone[n]:.2f} s"),
            row("wall per point: continuation alone (AUTO: the cycle runs)", f"{1e3 * branch_wall / points:.1f} ms",
                lambda n: f"{1e3 * per_point[n]:.1f} ms"),
            row("ratio AUTO / fricobs per branch (full command; continuation alone)", "",
                lambda n: f"{total[n] / cmd_wall:.2f}x; {alone[n] / branch_wall:.2f}x"),
            row("ratio AUTO / fricobs per point (continuation alone)", "",
                lambda n: f"{per_point[n] / (branch_wall / points):.2f}x"),
            row("r_b", f"{last['hopf'][0]['r']:.10f}", lambda n: f"{au[n].hopf:.10f}"),
            row("r_Fold", f"{fold.get('r', float('nan')):.12f}",
                lambda n: f"{', '.join(f'{v:.10f}' for v in au[n].folds)} (AUTO writes 11 digits)"),
            row("r_Fold AUTO - fricobs", "", lambda n: f"{au[n].folds[0] - fold.get('r', float('nan')):.1e}"
                if au[n].folds else "AUTO found no fold"),
            row("largest trivial-multiplier error", f"{last['max_trivial_multiplier_error']:.1e}",
                lambda n: f"{au[n].trivial_error:.1e}"),
        ]
    else:
        lines += [
            f"| branch points | {points} |",
            f"| wall per branch: full command | {cmd_wall:.2f} s |",
            f"| wall per branch: the continuation alone (wall_s) | {branch_wall:.2f} s |",
            f"| wall per point: continuation alone | {1e3 * branch_wall / points:.1f} ms (stored AUTO figure, "
            f"callbacks, issue 22, NOT side by side: {1e3 * STORED_AUTO_PER_POINT:.0f} ms) |",
            f"| r_b | {last['hopf'][0]['r']:.10f} |",
            f"| r_Fold | {fold.get('r', float('nan')):.12f} |",
            f"| largest trivial-multiplier error | {last['max_trivial_multiplier_error']:.1e} |",
        ]
    pad = " |" * len(names)
    if fold.get("shooting_r") is not None:
        lines.append(f"| r_Fold by shooting (the second method), differs by | {fold['methods_differ']:.1e} |{pad}")
    lines += [f"| stop | {last['stop']} |{pad}",
              f"| machine | {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
              f"Python {platform.python_version()} |{pad}"]
    lines += [""] + [f"* {m}" for m in missing] if missing else []
    text = "\n".join(lines)
    print(text)
    if args.output:
        args.output.write_text(text + "\n")


if __name__ == "__main__":
    main()
