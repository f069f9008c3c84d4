#!/usr/bin/env python
"""fricobs against a plain ``scipy.integrate.solve_ivp`` script, side by side.

``make bench`` (= ``.venv/bin/python bench/run.py``) runs every case of
:mod:`cases` with

* fricobs: ``fricobs.engine.simulate(cfg)`` on a config built from YAML text,
  ``method: auto``, in error coordinates (the default) and in estimate
  coordinates; time = ``traj.wall_s`` (integration only), best of several
  runs after one warm-up call; compile time reported separately;
* scipy: ``solve_ivp`` with RK45, DOP853, Radau, BDF and LSODA on the
  pure-Python right-hand side of :func:`cases.make_scipy_problem` (estimate
  coordinates; Radau, BDF and LSODA get the analytic Jacobian), same
  tolerances; time = the ``solve_ivp`` call, best of a few runs; each attempt
  has a wall-clock budget (SIGALRM) and is reported as ``> budget`` past it;

and reports the time ratios and each method's error against a tight
reference, the per-step cost of fricobs against one compiled right-hand-side
evaluation, and writes ``bench/RESULTS.md``.

``--quick``: fewer repeats, a 5 s budget, the slowest scipy methods skipped,
no scipy cross-check of the references; prints only (``--output`` to write).

The parts, by job: :mod:`scipy_side` (``solve_ivp`` under a SIGALRM budget),
:mod:`fricobs_side` (``engine.simulate``), :mod:`references` (tight references
and errors), :mod:`step_cost` (compiled, hand-written and pure-Python rhs
costs), :mod:`report` (formatting, verdicts, the Markdown), :mod:`machine`
(machine and version facts); the cases are in :mod:`cases`, the records
passed between the parts in :mod:`records`. This file runs them in order.
"""

from __future__ import annotations

import argparse
import datetime as dt
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from cases import BY_KEY, CASES  # noqa: E402
from fricobs_side import run_fricobs  # noqa: E402
from machine import machine  # noqa: E402
from references import max_err, reference  # noqa: E402
from report import (  # noqa: E402
    ALL_CASES,
    case_section,
    fmt_t,
    observations,
    reference_notes,
    render,
    summary_table,
)
from scipy_side import SCIPY_METHODS, SLOW, run_scipy  # noqa: E402
from step_cost import COST_HEADER, cost_row  # noqa: E402


def main(argv=None) -> int:
    """Run the cases, print every table as it is measured and write the Markdown report."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="fewer repeats, 5 s budget, skip the slowest scipy methods")
    ap.add_argument("--cases", default=ALL_CASES,
                    help="comma-separated case keys (" + ", ".join(c.key for c in CASES) + ")")
    ap.add_argument("--budget", type=float, default=None,
                    help="wall-clock seconds per scipy attempt (default 30; quick 5)")
    ap.add_argument("--output", default=None, help="markdown file to write (default bench/RESULTS.md; quick: none)")
    args = ap.parse_args(argv)
    budget = args.budget if args.budget is not None else (5.0 if args.quick else 30.0)
    out_path = args.output if args.output is not None else (None if args.quick else str(HERE / "RESULTS.md"))
    keys = [k.strip() for k in args.cases.split(",") if k.strip()]
    unknown = [k for k in keys if k not in BY_KEY]
    if unknown:
        ap.error(f"unknown case(s) {', '.join(unknown)}")

    started = time.perf_counter()
    info = machine()
    date = dt.datetime.now().astimezone().strftime("%Y-%m-%d %H:%M %Z")
    print(f"fricobs bench {'(quick) ' if args.quick else ''}{date}; budget {budget:g} s per scipy attempt", flush=True)

    compile_seen: dict[str, float] = {}  # method -> compile_s of its first simulate() in this process
    sections, summary, costs, ref_notes, obs = [], [], [], [], []
    for key in keys:
        case = BY_KEY[key]
        print(f"\n== {case.key}: {case.title}", flush=True)
        f_err, traj = run_fricobs(case, "error", args.quick, compile_seen)
        f_est, _ = run_fricobs(case, "estimate", args.quick, compile_seen)
        f_abs = None
        if f_err.extra.get("internal") == "log-error":
            # the same tolerance semantics as scipy: atol + rtol |e| on the physical e
            f_abs, _ = run_fricobs(case, "error", args.quick, compile_seen, accuracy="absolute")
            f_abs.extra["tol_label"] = ", error_accuracy: absolute"
        for r in [f_err, f_est] + ([f_abs] if f_abs else []):
            print(f"  {r.label}: {fmt_t(r.time_s)} {r.status} {r.detail}", flush=True)
        ladder = []  # fricobs, error coordinates, tolerances 10x (and 100x) tighter, looser than the reference
        for scale in ((0.1,) if case.model == "smooth" else (0.1, 0.01)):
            r, _ = run_fricobs(case, "error", True, compile_seen, scale)
            r.extra["tol_label"] = f", rtol={r.extra['rtol']:g}, atol={r.extra['atol']:g}"
            print(f"  {r.label}: {fmt_t(r.time_s)} {r.status} {r.detail}", flush=True)
            ladder.append(r)
        s_runs = []
        for m in SCIPY_METHODS:
            if args.quick and m in SLOW.get(case.key, ()):
                continue
            r = run_scipy(case, m, budget, args.quick)
            print(f"  {r.label}: {fmt_t(r.time_s)} {r.status} {r.detail}", flush=True)
            s_runs.append(r)
        refs = {"end": reference(case, case.t_end, not args.quick, budget)}
        if case.t_mid is not None:
            refs["mid"] = reference(case, case.t_mid, not args.quick, budget)
        extra_f = [f_abs] if f_abs else []
        for r in [f_err, f_est] + extra_f + ladder + s_runs:
            r.err_end = max_err(r.y_end, refs["end"])
            r.err_mid = max_err(r.y_mid, refs.get("mid"))
        ref_notes += reference_notes(case, refs)

        section = case_section(case, [f_err, f_est] + extra_f + ladder + s_runs, f_err)
        sections.append(section)
        print("\n" + section, flush=True)

        ok_runs = [r for r in s_runs if r.status == "ok" and r.time_s is not None]
        fastest = min(ok_runs, key=lambda r: r.time_s) if ok_runs else None
        big = next((r for r in s_runs if r.method == ("Radau" if case.stiff else "RK45")), None)
        summary.append((case, f_err, big, fastest, refs, ladder))
        if f_abs is not None and f_abs.status == "ok":
            summary.append((case, f_abs, big, fastest, refs, ladder))

        if traj is not None:
            row, facts = cost_row(case, f_err, traj, s_runs, fastest)
            costs.append(row)
            obs.append(facts)

    sum_lines = summary_table(summary)
    cost_lines = COST_HEADER + costs

    total = time.perf_counter() - started
    comp = ", ".join(f"{m} {s:.2f} s" for m, s in compile_seen.items())
    md = render(info, date, args, budget, total, comp, sum_lines, sections, cost_lines, ref_notes, observations(obs))
    print("\n" + "\n".join(sum_lines))
    print("\n" + "\n".join(cost_lines))
    print(f"\ntotal {total:.0f} s", flush=True)
    if out_path:
        Path(out_path).write_text(md)
        print(f"wrote {out_path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
