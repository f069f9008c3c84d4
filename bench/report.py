"""Formatting, verdicts and the Markdown of ``bench/RESULTS.md``: per-case tables, the targets summary,
the notes, and :func:`render` that puts them together."""

from __future__ import annotations

import numpy as np
from cases import CASES, Case
from records import Run

ALL_CASES = ",".join(c.key for c in CASES)


def fmt_t(s: float | None) -> str:
    """A duration in µs, ms or s with three significant digits; "—" for None."""
    if s is None:
        return "—"
    if s < 1e-3:
        return f"{s * 1e6:.0f} µs"
    if s < 1.0:
        return f"{s * 1e3:.3g} ms"
    return f"{s:.3g} s"


def fmt_e(e: float | None) -> str:
    """An error in one-decimal scientific notation; "—" for None."""
    return "—" if e is None else f"{e:.1e}"


def fmt_ratio(x: float | None) -> str:
    """A time ratio as ``12x`` or ``1.5x``; "—" for None."""
    if x is None:
        return "—"
    return f"{x:.0f}x" if x >= 10 else f"{x:.2g}x"


def case_table(case: Case, runs: list[Run], ref_f: Run) -> list[str]:
    """The per-case table of ``runs``: time, status, counters, errors and the ratio to ``ref_f``."""
    mid = f"err @ t={case.t_mid:g}" if case.t_mid is not None else None
    head = ["method", "time", "status", "steps", "rhs evals", "µs/step", f"err @ t={case.t_end:g}"]
    head += [mid] if mid else []
    head += ["scipy / fricobs"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    base = ref_f.time_s
    for r in runs:
        status = r.status if not r.detail else f"{r.status}: {r.detail}"
        if r.engine == "fricobs" and r.extra.get("restarts"):
            status += f" ({r.extra['restarts']} e=0 restarts)"
        per_step = f"{r.time_s / r.steps * 1e6:.3g}" if r.time_s and r.steps else "—"
        if r.engine == "scipy" and base:
            if r.time_s is not None and r.status == "ok":
                ratio = fmt_ratio(r.time_s / base)
            elif r.time_s is not None:
                ratio = f"({fmt_ratio(r.time_s / base)}, failed)"
            elif r.status == "over budget":
                budget = float(r.detail.split()[1])
                ratio = f"> {fmt_ratio(budget / base)}"
            else:
                ratio = "—"
        else:
            ratio = "1x" if r is ref_f else "—"
        row = [r.label, fmt_t(r.time_s) if r.status != "over budget" else r.detail.split(",")[0], status,
               str(r.steps or "—"), str(r.nfev or "—"), per_step, fmt_e(r.err_end)]
        if mid:
            row.append(fmt_e(r.err_mid))
        row.append(ratio)
        lines.append("| " + " | ".join(row) + " |")
    return lines


def acc_ok(f: Run, s: Run, refs: dict, atol: float) -> tuple[bool, str]:
    """fricobs at equal or better accuracy than ``s``: at every check time, fricobs's error is
    at most max(scipy's error, the reference's own uncertainty, the requested atol)."""
    notes, ok, unresolved = [], True, []
    for which, fe, se in (("end", f.err_end, s.err_end), ("mid", f.err_mid, s.err_mid)):
        ref = refs.get(which)
        if ref is None or fe is None or se is None:
            continue
        floor = max(ref.spread or 0.0, atol)
        if fe > max(se, floor):
            ok = False
            notes.append(f"t={ref.t:g}: {fe:.1e} vs {se:.1e}")
        if ref.spread is not None and max(fe, se) <= ref.spread:
            unresolved.append(f"t={ref.t:g}")
    if ok and unresolved:
        notes.append(f"errors at {', '.join(unresolved)} below the reference's uncertainty")
    return ok, "; ".join(notes)


def verdict(f: Run, s: Run | None, target: float, refs: dict, atol: float, ladder: list[Run]) -> str:
    """Speed ratio and accuracy against ``s``; when fricobs at the case's tolerance is less
    accurate, also the ratio of the loosest tighter-tolerance fricobs run that is as accurate."""
    if f.time_s is None:
        return "fricobs failed"
    if s is None:
        return "—"
    if s.time_s is None and s.status == "over budget":
        budget = float(s.detail.split()[1])
        ratio = budget / f.time_s
        speed = f"> {fmt_ratio(ratio)}"
        fast = ratio >= target
        acc, note = True, "scipy over budget"
    else:
        ratio = s.time_s / f.time_s
        speed = fmt_ratio(ratio)
        fast = ratio >= target
        acc, note = acc_ok(f, s, refs, atol) if s.status == "ok" else (True, "scipy failed")
    mark = "met" if (fast and acc) else "**missed**"
    why = []
    if not fast:
        why.append(f"speed {speed} < {target:g}x")
    if not acc:
        why.append(f"less accurate at the case's tolerance: {note}")
        for rung in ladder:
            if rung.time_s is not None and acc_ok(rung, s, refs, atol)[0]:
                r2 = s.time_s / rung.time_s
                if r2 >= target:
                    mark = "met at matched accuracy"
                why.append(f"as accurate at rtol={rung.extra['rtol']:g}, atol={rung.extra['atol']:g}: "
                           f"{fmt_ratio(r2)} ({'met' if r2 >= target else 'missed'})")
                break
        else:
            why.append("no tighter fricobs run as accurate")
    elif note:
        why.append(note)
    return f"{speed}: {mark}" + (f" ({'; '.join(why)})" if why else "")



def case_section(case: Case, runs: list[Run], f_err: Run) -> str:
    """The Markdown section of one case: heading, set-up line, the case's notes and :func:`case_table`."""
    lines = [f"### {case.title}", "",
             f"x0 = {list(case.x0)}, t_end = {case.t_end:g} s, rtol = {case.rtol:g}, atol = {case.atol:g}"
             + (f", r = {case.r:g}" if case.r != 1.0 else "")
             + (f"; the whole fricobs `simulate()` call (incl. torques and modes on every output row) takes "
                f"{fmt_t(f_err.call_s)}" if f_err.call_s else ""), ""]
    lines += [f"{n}" for n in case.notes] + ([""] if case.notes else [])
    lines += case_table(case, runs, f_err)
    return "\n".join(lines)


def reference_notes(case: Case, refs: dict) -> list[str]:
    """One line per reference of ``case`` for the References section."""
    notes = []
    for ref in refs.values():
        spread = f"; cross-check {ref.check_label}: differs by {ref.spread:.1e}" if ref.spread is not None else (
            f"; {ref.check_label}" if ref.check_label else "")
        notes.append(f"* {case.key}, t = {ref.t:g}: {ref.label}{spread}; "
                     f"max |state| there {np.max(np.abs(ref.y)):.1e}")
    return notes


def summary_table(summary: list[tuple]) -> list[str]:
    """The Targets table: one row per ``(case, fricobs run, big-target scipy run, fastest scipy run, refs,
    ladder)``."""
    sum_lines = ["| case | fricobs (error coords) | 100x target: scipy " "RK45 (switch) / Radau (stiff smooth)"
                 " | 10x target: fastest scipy | fastest scipy method |", "|---|---|---|---|---|"]
    for case, f, big, fastest, refs, ladder in summary:
        big_txt = f"{big.method}: {verdict(f, big, 100, refs, case.atol, ladder)}" if big is not None else "—"
        fast_txt = (verdict(f, fastest, 10, refs, case.atol, ladder) if fastest is not None
                    else "no scipy method succeeded")
        fast_name = f"{fastest.label}, {fmt_t(fastest.time_s)}" if fastest is not None else "—"
        variant = " (error_accuracy: absolute)" if f.extra.get("tol_label", "").endswith("absolute") else ""
        sum_lines.append(f"| {case.key}{variant} | {fmt_t(f.time_s)} | {big_txt} | {fast_txt} | {fast_name} |")
    return sum_lines


def observations(obs: list[dict]) -> list[str]:
    """A few measured facts of this run, for the notes."""
    if not obs:
        return []

    def rng(vals, fmt):
        lo, hi = min(vals), max(vals)
        return fmt.format(lo) if fmt.format(lo) == fmt.format(hi) else f"{fmt.format(lo)}-{fmt.format(hi)}"

    out = [
        f"* fricobs costs {rng([o['per_step_us'] for o in obs], '{:.2f}')} µs per step, "
        f"{rng([o['share'] * 100 for o in obs], '{:.0f}')}% of it in the right-hand side "
        f"({rng([o['ns'] for o in obs], '{:.0f}')} ns per compiled evaluation); the same field hand-written for "
        f"numba (estimate coordinates, beta = 1 specialised) costs {rng([o['hand'] for o in obs], '{:.0f}')} ns. "
        "The pure-Python rhs costs " + rng([o['py_us'] for o in obs], '{:.1f}') + " µs per call.",
    ]
    for m in ("LSODA", "RK45", "DOP853", "Radau", "BDF"):
        vals = [o["scipy"][m] for o in obs if m in o["scipy"]]
        if vals:
            n_fast = sum(1 for o in obs if o["fastest"] == m)
            fast = f"; fastest scipy method on {n_fast} of {len(obs)} cases" if n_fast else ""
            out.append(f"* scipy {m}: {rng([v[0] for v in vals], '{:.0f}')} µs per step, "
                       f"{rng([v[1] for v in vals], '{:.1f}')} rhs evaluations per step{fast}.")
    return out


def render(info, date, args, budget, total, comp, sum_lines, sections, cost_lines, ref_notes, obs_lines) -> str:
    """The whole of ``bench/RESULTS.md``: header, Targets, Per case, References, Per-step cost, Notes."""
    dirty = info.get("src_dirty")
    src = f"git {info.get('head', '?')}" + (f", with uncommitted changes in {dirty}" if dirty else ", clean src/")
    flags = (" --quick" if args.quick else "") + (f" --cases {args.cases}" if args.cases != ALL_CASES else "")
    cmd = ("`make bench` (= `.venv/bin/python bench/run.py`)" if not flags
           else f"`.venv/bin/python bench/run.py{flags}`")
    notes = NOTES.format(budget=budget)
    out = [
        "# fricobs vs plain scipy solve_ivp",
        "",
        f"* command: {cmd}",
        f"* date: {date}; total benchmark time {total:.0f} s",
        f"* machine: {info['cpu']}, {info['cores']} cores (one in use by other work; "
        f"load average at start {', '.join(f'{x:.2f}' for x in info['load']) if info['load'] else '?'}); "
        f"Python {info['python']}, numpy {info['numpy']}, scipy {info['scipy']}, numba {info['numba']}",
        f"* fricobs {info['fricobs']} from `{info['fricobs_path']}` ({src})",
        f"* compile (or load from numba's cache) of the fricobs kernels, first call: {comp or '—'}",
        "",
        "## Targets",
        "",
        "Ratios are scipy time / fricobs time (fricobs = `method: auto`, error coordinates, `traj.wall_s`). "
        "\"met\" needs both the speed ratio and equal or better accuracy: fricobs's error at every check time "
        "at most max(scipy's error, the reference's own uncertainty, the requested atol). \"Fastest scipy\" is the "
        "fastest method that reached t_end (status 0). When fricobs is less accurate at the case's tolerance, the "
        "ratio of the loosest tighter-tolerance fricobs run that is as accurate is given too; \"met at "
        "matched accuracy\" means that run reaches the target (the fair comparison: the same accuracy for "
        "both).",
        "",
        *sum_lines,
        "",
        "## Per case",
        "",
        "Errors: max abs over `[x1, x2, xh]` against the reference (below), at t_end and, where given, at an "
        "earlier time from a separate run that ends there. \"scipy / fricobs\" is the time ratio against fricobs "
        "in error coordinates.",
        "",
        "\n\n".join(sections),
        "",
        "## References",
        "",
        *ref_notes,
        "",
        "## Per-step cost of fricobs",
        "",
        "Compiled rhs: `fricobs.model.loop.rhs(y, p, coords, 0, out)` (mode 0) in a `numba.njit` loop over up to "
        "1000 states of the fricobs trajectory, 2e6 calls, best of 5: coords 0 (error), 1 (estimate) and the "
        "coordinates the kernel actually integrates (`method: auto` with `coordinates: error` switches to "
        "log-error coordinates `[x1, x2, log|e|]` for the smooth r = 1 cases). Pure-Python rhs: the scipy "
        "script's `fun(t, y)` on the same states. \"rhs share\" = rhs evals per step x compiled rhs cost (in the "
        "integrated coordinates) / fricobs cost per step; the rest is integrator overhead (for radau5 also "
        "Jacobians and LU factorizations).",
        "",
        *cost_lines,
        "",
        "## Notes",
        "",
        *obs_lines,
        notes,
    ]
    return "\n".join(out) + "\n"


NOTES = """\
* scipy script: `bench/cases.py::make_scipy_problem`, the model of docs/model.md ('The thesis's loop') in estimate
  coordinates `[x1, x2, xh]`, plain Python on floats (`math.atan`, `math.exp`, a list returned), the switch
  model as (4.50)/(4.52) with `|u| <= Fs`. Radau, BDF and LSODA get the analytic Jacobian (also plain
  Python); RK45 and DOP853 need none. `t_eval` is not used (every step is stored, as fricobs does).
* Timing: fricobs `traj.wall_s` (integration only) is the best of >= 7 runs after a warm-up call; the
  compile time is listed above. scipy: the `solve_ivp` call, best of 5 (runs < 1 s), 3 (< 5 s) or 1.
  Each scipy attempt has a {budget:g} s wall-clock budget (SIGALRM); "> {budget:g} s" rows were cut off and the
  ratio is a lower bound. The reached time is read from the interrupted solver.
* Errors below the reference's own uncertainty (the cross-check difference listed under References) are not
  resolved; accuracy verdicts treat errors below it, or below the requested atol, as equal.
* References: fricobs in error coordinates (log-error for the smooth r = 1 cases, as `method: auto` picks)
  at the tightest tolerance that runs, cross-checked against an independent scipy run (Radau + analytic
  Jacobian in estimate coordinates for the smooth model, DOP853 for the switch model). For the switch
  model the reference is the switch model (4.50)/(4.52) itself with eta = 1e-9, not the exact stick/slip
  solution. Tolerances much tighter than atol = 1e-14 make both fricobs dopri5 and scipy DOP853 stop with
  "step size too small" in the band on the 150 s case.
* fig3.3 (L = 5 < L_c) and osc150 (L = 35 < L_c): e = 0 is repelling in the Stribeck region, so
  differences at the 1e-12 level are amplified enormously (fig3.3 by about 1e6 around t = 2-3 s; osc150 by
  more than 1e5 within the first second). On osc150 no run resolves the state beyond about 1e-3 at t = 10
  s, and at t = 150 s all runs differ by the size of the oscillation: errors there are meaningless, and
  only the speed ratios mean something.
* Timings vary by up to 2x between runs on this shared machine (another process uses one of the two
  cores); best-of-N absorbs most of it.
"""

