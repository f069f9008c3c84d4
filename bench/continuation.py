#!/usr/bin/env python
"""Continuation benchmark (issues 12, 22): the Table 5.2 branch as a user runs it, beside AUTO-07p.

``.venv/bin/python bench/continuation.py`` times the full default command

    fricobs continue configs/table-5.2.yaml -o <tmp>/t52.h5 --json

as a separate process (start-up, compiled-kernel cache load, the branch from the
Hopf point r_b through the fold r_Fold to the stable cycles at r = 1.01 with
the Floquet multipliers of every point, the shooting check of the fold, the HDF5
file and the figure) and, where AUTO-07p is installed (``bifpy``: ``make
bench-peers``), the same branch in AUTO-07p (``bench/auto_peer.py``) in the same
run, alternating with it, ``--repeat`` times each after one untimed warm-up of
each. Reports medians, the ratio per point and per branch, and how closely the
two agree (folds, trivial multipliers). Without AUTO it says so and compares the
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


def fricobs_run(tmp: Path) -> dict:
    exe = Path(sys.executable).with_name("fricobs")
    cmd = [str(exe), "continue", CONFIG, "-o", str(tmp / "t52.h5"), "--json"]
    t0 = time.perf_counter()
    out = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, check=False)
    wall = time.perf_counter() - t0
    if out.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} failed ({out.returncode}):\n{out.stderr[-2000:]}")
    payload = json.loads(out.stdout)
    payload["command_wall_s"] = wall
    return payload


def auto_run(cfg):
    t0 = time.perf_counter()
    res = auto_peer.run(cfg)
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
    why = "left out (--no-auto)" if args.no_auto else auto_peer.available()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        fricobs_run(tmp)  # warm-up: numba cache load (or compilation); AUTO's Fortran needs none
        fr, au = [], []
        for _ in range(args.repeat):  # alternating, so that the load of the shared machine hits both alike
            fr.append(fricobs_run(tmp))
            if why is None:
                try:
                    au.append(auto_run(cfg))
                except Exception as exc:  # AUTO installed but failing: say so, no ratio
                    why = f"installed, but the AUTO run failed: {type(exc).__name__}: {exc}"
    last = fr[-1]
    points = last["points"]
    cmd_wall = med([r["command_wall_s"] for r in fr])
    branch_wall = med([r["wall_s"] for r in fr])
    fold = last["folds"][0] if last["folds"] else {}
    lines = [
        f"`fricobs continue {CONFIG}` (the full command as a user runs it) against AUTO-07p on the same branch: "
        f"Hopf point -> fold -> stable cycles at r = 1.01, Floquet multipliers at every point. Medians of "
        f"{args.repeat} alternating runs (fricobs after one warm-up run: its compiled-kernel cache).",
        "",
        "| quantity | fricobs | AUTO-07p |",
        "| --- | --- | --- |",
    ]
    if why is None:
        a = au[-1]
        a_wall = med([x.wall_s for x in au])
        a_total = med([x.total_wall_s for x in au])
        a_pp = med([x.per_point_s for x in au])
        lines += [
            f"| branch points | {points} | {a.points} (NTST = {a.ntst}, NCOL = 4, adaptive mesh) |",
            f"| last r | {last['last_value']:.6f} | {a.last_r:.6f} |",
            f"| wall per branch: full command / AUTO's three runs | {cmd_wall:.2f} s | {a_total:.2f} s |",
            f"| wall per branch: the continuation alone (fricobs wall_s; AUTO: the cycle runs) | "
            f"{branch_wall:.2f} s | {a_wall:.2f} s |",
            f"| wall per point: continuation alone | {1e3 * branch_wall / points:.1f} ms | {1e3 * a_pp:.1f} ms |",
            f"| ratio AUTO / fricobs per branch (full command; continuation alone) | "
            f"{a_total / cmd_wall:.2f}x; {a_wall / branch_wall:.2f}x | |",
            f"| ratio AUTO / fricobs per point (continuation alone) | {a_pp / (branch_wall / points):.2f}x | |",
            f"| r_b | {last['hopf'][0]['r']:.10f} | {a.hopf:.10f} |",
            f"| r_Fold | {fold.get('r', float('nan')):.12f} | {', '.join(f'{v:.10f}' for v in a.folds)} "
            f"(AUTO writes 11 digits) |",
            f"| r_Fold fricobs - AUTO | {fold.get('r', float('nan')) - a.folds[0]:.1e} | |" if a.folds else
            "| r_Fold fricobs - AUTO | AUTO found no fold | |",
            f"| largest trivial-multiplier error | {last['max_trivial_multiplier_error']:.1e} | "
            f"{a.trivial_error:.1e} |",
        ]
    else:
        lines += [
            f"| branch points | {points} | AUTO-07p not run: {why} (make bench-peers installs it) |",
            f"| wall per branch: full command | {cmd_wall:.2f} s | not side by side |",
            f"| wall per branch: the continuation alone (wall_s) | {branch_wall:.2f} s | |",
            f"| wall per point: continuation alone | {1e3 * branch_wall / points:.1f} ms | stored figure "
            f"{1e3 * STORED_AUTO_PER_POINT:.0f} ms (issue 22), NOT side by side |",
            f"| ratio stored AUTO / fricobs per point (NOT side by side) | "
            f"{STORED_AUTO_PER_POINT / (branch_wall / points):.2f}x | |",
            f"| r_b | {last['hopf'][0]['r']:.10f} | |",
            f"| r_Fold | {fold.get('r', float('nan')):.12f} | |",
            f"| largest trivial-multiplier error | {last['max_trivial_multiplier_error']:.1e} | |",
        ]
    if fold.get("shooting_r") is not None:
        lines.append(f"| r_Fold by shooting (the second method), differs by | {fold['methods_differ']:.1e} | |")
    lines += [f"| stop | {last['stop']} | |",
              f"| machine | {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
              f"Python {platform.python_version()} | |"]
    text = "\n".join(lines)
    print(text)
    if args.output:
        args.output.write_text(text + "\n")


if __name__ == "__main__":
    main()
