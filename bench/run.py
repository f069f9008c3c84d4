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
"""

from __future__ import annotations

import argparse
import datetime as dt
import math
import os
import platform
import signal
import subprocess
import sys
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numba
import numpy as np
import scipy
from scipy.integrate import solve_ivp

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import cases as cases_mod  # noqa: E402
from cases import BY_KEY, CASES, Case, make_scipy_problem  # noqa: E402

import fricobs  # noqa: E402
from fricobs import config, engine, params  # noqa: E402
from fricobs.model import loop as system  # noqa: E402

SCIPY_METHODS = ("RK45", "DOP853", "Radau", "BDF", "LSODA")
ALL_CASES = ",".join(c.key for c in CASES)
WITH_JAC = ("Radau", "BDF", "LSODA")
# skipped by --quick: the ones that run into the budget (measured with the full run)
SLOW = {"fig3.10": ("RK45", "DOP853"), "osc150": ("LSODA",)}


# ------------------------------------------------------------------ results


@dataclass
class Run:
    engine: str  # "fricobs" | "scipy"
    method: str
    coords: str
    time_s: float | None = None  # best integration time; None: failed or over budget
    status: str = "ok"  # ok | failed | over budget
    detail: str = ""
    steps: int = 0
    nfev: int = 0
    njev: int = 0
    nlu: int = 0
    y_end: np.ndarray | None = None
    y_mid: np.ndarray | None = None
    repeats: int = 0
    call_s: float | None = None  # fricobs: whole simulate() call (incl. post-processing)
    compile_s: float | None = None
    err_end: float | None = None
    err_mid: float | None = None
    extra: dict = field(default_factory=dict)

    @property
    def label(self) -> str:
        if self.engine == "fricobs":
            tol = self.extra.get("tol_label", "")
            internal = self.extra.get("internal")
            via = f" -> {internal}" if internal and internal != self.coords else ""
            return f"fricobs {self.method} ({self.coords}{via}{tol})"
        return f"scipy {self.method}" + (" + jac" if self.method in WITH_JAC else "")


@dataclass
class Reference:
    t: float
    y: np.ndarray
    label: str
    check_label: str = ""
    spread: float | None = None  # max abs difference to the cross-check


# ------------------------------------------------------------------ scipy side


class OverBudget(Exception):
    pass


def _on_alarm(signum, frame):
    raise OverBudget()


def _solver_time(exc) -> float | None:
    """The solver's current ``t`` where the alarm interrupted ``solve_ivp`` (from the traceback)."""
    tb, t = exc.__traceback__, None
    while tb is not None:
        solver = tb.tb_frame.f_locals.get("solver")
        if solver is not None and hasattr(solver, "t"):
            t = float(solver.t)
        tb = tb.tb_next
    return t


def scipy_once(case: Case, method: str, t_end: float, rtol: float, atol: float, budget: float):
    """One ``solve_ivp`` attempt: ``(seconds, sol)``, ``sol`` None when over budget (then
    ``seconds`` is the ``t`` reached)."""
    fun, jac = make_scipy_problem(case)
    kw = {"jac": jac} if method in WITH_JAC else {}
    y0 = list(case.x0)
    signal.signal(signal.SIGALRM, _on_alarm)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # scipy's "rtol too small" note for the tight references
        try:
            signal.setitimer(signal.ITIMER_REAL, budget)
            t0 = time.perf_counter()
            sol = solve_ivp(fun, (0.0, t_end), y0, method=method, rtol=rtol, atol=atol, **kw)
            elapsed = time.perf_counter() - t0
            signal.setitimer(signal.ITIMER_REAL, 0)
        except OverBudget as exc:
            signal.setitimer(signal.ITIMER_REAL, 0)
            return _solver_time(exc), None
    return elapsed, sol


def run_scipy(case: Case, method: str, budget: float, quick: bool) -> Run:
    run = Run("scipy", method, "estimate")
    best, sol = None, None
    first, sol = scipy_once(case, method, case.t_end, case.rtol, case.atol, budget)
    if sol is None:
        run.status = "over budget"
        reached = f", reached t = {first:.3g} s of {case.t_end:g}" if first is not None else ""
        run.detail = f"> {budget:g} s{reached}"
        return run
    best = first
    repeats = 1 if first > 5.0 else (3 if first > 1.0 else 5)
    if quick:
        repeats = 1 if first > 0.5 else 2
    for _ in range(repeats - 1):
        t_run, s2 = scipy_once(case, method, case.t_end, case.rtol, case.atol, budget)
        if s2 is not None:
            best = min(best, t_run)
    run.repeats = repeats
    run.steps, run.nfev, run.njev, run.nlu = len(sol.t) - 1, sol.nfev, sol.njev, sol.nlu
    if sol.status != 0:
        run.status = "failed"
        msg = "step size below spacing of t" if "spacing" in sol.message else sol.message
        run.detail = f"at t = {sol.t[-1]:.4g} s ({msg})"
        run.time_s = best
        return run
    run.time_s = best
    run.y_end = sol.y[:, -1].copy()
    if case.t_mid is not None:
        _, smid = scipy_once(case, method, case.t_mid, case.rtol, case.atol, budget)
        if smid is not None and smid.status == 0:
            run.y_mid = smid.y[:, -1].copy()
    return run


# ------------------------------------------------------------------ fricobs side


def fricobs_cfg(case: Case, coords: str, **kw):
    return config.loads(case.yaml(coords=coords, **kw), source=f"bench:{case.key}")


def run_fricobs(case: Case, coords: str, quick: bool, compile_seen: dict, scale: float = 1.0,
                accuracy: str = "relative") -> tuple[Run, object]:
    """fricobs on ``case`` (tolerances times ``scale``): warm-up call, then the best ``wall_s``."""
    rtol, atol = case.rtol * scale, case.atol * scale
    cfg = fricobs_cfg(case, coords, rtol=rtol, atol=atol, accuracy=accuracy)
    method = engine.choose_method(cfg)
    run = Run("fricobs", method, coords, extra={"rtol": rtol, "atol": atol})
    try:
        t0 = time.perf_counter()
        first = engine.simulate(cfg)  # warm-up: compiles, or loads the compiled kernels from the cache
        first_call = time.perf_counter() - t0
    except Exception as exc:  # RunError (solver failure) or anything the engine raises
        run.status = "failed"
        run.detail = str(exc).split(": ", 1)[-1]
        return run, None
    run.extra["internal"] = first.extra.get("internal_coordinates", coords)
    if method not in compile_seen:
        run.compile_s = compile_seen[method] = first.compile_s
    best, best_call, n = first, first_call, 0
    min_repeats, time_cap = (3, 0.3) if quick else (7, 2.0)
    spent = 0.0
    while n < min_repeats or (spent < time_cap and n < 50):
        t0 = time.perf_counter()
        tr = engine.simulate(cfg)
        call = time.perf_counter() - t0
        spent += call
        n += 1
        best_call = min(best_call, call)
        if tr.wall_s < best.wall_s:
            best = tr
    run.repeats = n
    run.time_s = best.wall_s
    run.call_s = best_call
    st = best.stats
    run.steps, run.nfev, run.njev, run.nlu = st["steps"], st["rhs_evals"], st["jacobian_evals"], st["lu_decompositions"]
    run.extra["restarts"] = best.restarts
    run.y_end = best.x[-1].copy()
    if case.t_mid is not None:
        try:
            mid_cfg = fricobs_cfg(case, coords, rtol=rtol, atol=atol, t_end=case.t_mid, accuracy=accuracy)
            run.y_mid = engine.simulate(mid_cfg).x[-1].copy()
        except Exception:
            run.y_mid = None
    return run, best


# ------------------------------------------------------------------ references


def reference(case: Case, t: float, cross_check: bool, budget: float) -> Reference:
    """Tight reference at ``t``: fricobs (error coordinates) at the tightest tolerance that runs,
    cross-checked by scipy (Radau + jac for the smooth model, DOP853 for the switch model)."""
    if case.model == "smooth":
        f_tols = [(1e-14, 1e-14), (1e-13, 1e-13)]
        s_method, s_tols = "Radau", [(1e-14, 1e-14), (1e-13, 1e-13)]
    else:
        f_tols = [(1e-13, 1e-15), (1e-12, 1e-14), (1e-12, 1e-13), (1e-11, 1e-13)]
        s_method, s_tols = "DOP853", [(1e-13, 1e-15), (1e-12, 1e-14), (1e-11, 1e-13), (1e-10, 1e-12)]
    ref = None
    for rtol, atol in f_tols:
        try:
            tr = engine.simulate(fricobs_cfg(case, "error", rtol=rtol, atol=atol, t_end=t))
        except Exception:
            continue
        internal = tr.extra.get("internal_coordinates", "error")
        ref = Reference(t, tr.x[-1].copy(), f"fricobs {tr.method} ({internal} coords) rtol={rtol:g}, atol={atol:g}")
        break
    if ref is None:
        raise SystemExit(f"{case.key}: no fricobs reference run succeeded at t = {t:g}")
    if cross_check:
        for rtol, atol in s_tols:
            _, sol = scipy_once(case, s_method, t, rtol, atol, budget)
            if sol is not None and sol.status == 0:
                jac = " + jac" if s_method in WITH_JAC else ""
                eff = max(rtol, 100 * np.finfo(float).eps)
                ref.check_label = f"scipy {s_method}{jac} rtol={eff:.2g}, atol={atol:g}"
                ref.spread = float(np.max(np.abs(sol.y[:, -1] - ref.y)))
                break
        else:
            ref.check_label = f"scipy {s_method}: no tolerance of {s_tols} reached t = {t:g}"
    return ref


def max_err(y, ref: Reference | None):
    if y is None or ref is None:
        return None
    return float(np.max(np.abs(np.asarray(y) - ref.y)))


# ------------------------------------------------------------------ per-step cost


@numba.njit
def _rhs_loop(states, p, coords, mode, nrep, out):
    acc = 0.0
    for _ in range(nrep):
        for i in range(states.shape[0]):
            system.rhs(states[i], p, coords, mode, out)
            acc += out[1]
    return acc


def compiled_rhs_ns(case: Case, traj, coords: int = system.ERROR) -> float:
    """Nanoseconds per compiled ``system.rhs`` call (mode 0) in coordinates ``coords``, called in
    a numba-jitted loop over the states of the fricobs trajectory ``traj``."""
    p = params.from_config(fricobs_cfg(case, "error"))
    if coords == system.ERROR:
        states = np.column_stack([traj.x[:, 0], traj.x[:, 1], traj.e])
    elif coords == system.ESTIMATE:
        states = np.array(traj.x)
    else:  # log-error coordinates [x1, x2, w], e = sign(e0) exp(w)
        p[params.ESIGN] = np.sign(case.x0[1] - case.x0[2])
        states = np.column_stack([traj.x[:, 0], traj.x[:, 1], traj.log10_abs_e * np.log(10.0)])
    idx = np.linspace(0, states.shape[0] - 1, min(states.shape[0], 1000)).astype(np.int64)
    states = np.ascontiguousarray(states[idx])
    p = params.frozen(p)  # the record as the engine passes it
    out = np.empty(3)
    nrep = max(1, 2_000_000 // states.shape[0])
    _rhs_loop(states, p, coords, 0, 1, out)
    best = math.inf
    for _ in range(5):
        t0 = time.perf_counter()
        _rhs_loop(states, p, coords, 0, nrep, out)
        best = min(best, time.perf_counter() - t0)
    return best / (nrep * states.shape[0]) * 1e9


@numba.njit
def _hand_loop(kernel, states, q, nrep, out):
    acc = 0.0
    for _ in range(nrep):
        for i in range(states.shape[0]):
            kernel(states[i], q, out)
            acc += out[1]
    return acc


_HAND = None


def hand_rhs_ns(case: Case, traj) -> float:
    """Nanoseconds per call of the hand-written njit rhs of :mod:`cases` (estimate coordinates)."""
    global _HAND
    if _HAND is None:
        _HAND = cases_mod._hand_kernels()
    kernel = _HAND[0] if case.model == "smooth" else _HAND[1]
    idx = np.linspace(0, traj.x.shape[0] - 1, min(traj.x.shape[0], 1000)).astype(np.int64)
    states = np.ascontiguousarray(traj.x[idx])
    q, out = cases_mod.hand_params(case), np.empty(3)
    nrep = max(1, 2_000_000 // states.shape[0])
    _hand_loop(kernel, states, q, 1, out)
    best = math.inf
    for _ in range(5):
        t0 = time.perf_counter()
        _hand_loop(kernel, states, q, nrep, out)
        best = min(best, time.perf_counter() - t0)
    return best / (nrep * states.shape[0]) * 1e9


def python_rhs_us(case: Case, traj) -> float:
    """Microseconds per call of the plain-Python scipy right-hand side, on the same states."""
    fun, _ = make_scipy_problem(case)
    xs = traj.x if traj is not None else np.array([case.x0])
    idx = np.linspace(0, xs.shape[0] - 1, min(xs.shape[0], 1000)).astype(np.int64)
    states = [np.array(xs[i]) for i in idx]  # solve_ivp passes numpy arrays
    nrep = max(1, 100_000 // len(states))
    best = math.inf
    for _ in range(3):
        t0 = time.perf_counter()
        for _ in range(nrep):
            for y in states:
                fun(0.0, y)
        best = min(best, time.perf_counter() - t0)
    return best / (nrep * len(states)) * 1e6


# ------------------------------------------------------------------ formatting


def fmt_t(s: float | None) -> str:
    if s is None:
        return "—"
    if s < 1e-3:
        return f"{s * 1e6:.0f} µs"
    if s < 1.0:
        return f"{s * 1e3:.3g} ms"
    return f"{s:.3g} s"


def fmt_e(e: float | None) -> str:
    return "—" if e is None else f"{e:.1e}"


def fmt_ratio(x: float | None) -> str:
    if x is None:
        return "—"
    return f"{x:.0f}x" if x >= 10 else f"{x:.2g}x"


def case_table(case: Case, runs: list[Run], ref_f: Run) -> list[str]:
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
        why.append(f"less accurate: {note}")
        for rung in ladder:
            if rung.time_s is not None and acc_ok(rung, s, refs, atol)[0]:
                r2 = s.time_s / rung.time_s
                why.append(f"as accurate at rtol={rung.extra['rtol']:g}, atol={rung.extra['atol']:g}: "
                           f"{fmt_ratio(r2)} ({'met' if r2 >= target else 'missed'})")
                break
        else:
            why.append("no tighter fricobs run as accurate")
    elif note:
        why.append(note)
    return f"{speed}: {mark}" + (f" ({'; '.join(why)})" if why else "")


# ------------------------------------------------------------------ main


def _repo_relative(path: Path) -> str:
    """``path`` relative to the repository (no machine paths in the report)."""
    try:
        return str(path.relative_to(HERE.parent))
    except ValueError:
        return path.name


def machine() -> dict:
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    git = {}
    env = dict(os.environ, GIT_OPTIONAL_LOCKS="0")  # read-only: no index refresh
    try:
        root = HERE.parent
        git["head"] = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=root, env=env,
                                     capture_output=True, text=True, check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--", "src"], cwd=root, env=env,
                               capture_output=True, text=True, check=True).stdout
        git["src_dirty"] = ", ".join(line[3:] for line in dirty.splitlines() if line.strip())
    except (OSError, subprocess.CalledProcessError):
        pass
    return {
        "cpu": cpu,
        "cores": os.cpu_count(),
        "load": os.getloadavg() if hasattr(os, "getloadavg") else None,
        "python": platform.python_version(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "numba": numba.__version__,
        "fricobs": getattr(fricobs, "__version__", "?"),
        "fricobs_path": _repo_relative(Path(fricobs.__file__).resolve().parent),
        **git,
    }


def main(argv=None) -> int:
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
        for ref in refs.values():
            spread = f"; cross-check {ref.check_label}: differs by {ref.spread:.1e}" if ref.spread is not None else (
                f"; {ref.check_label}" if ref.check_label else "")
            ref_notes.append(f"* {case.key}, t = {ref.t:g}: {ref.label}{spread}; "
                             f"max |state| there {np.max(np.abs(ref.y)):.1e}")

        # tables
        lines = [f"### {case.title}", "",
                 f"x0 = {list(case.x0)}, t_end = {case.t_end:g} s, rtol = {case.rtol:g}, atol = {case.atol:g}"
                 + (f", r = {case.r:g}" if case.r != 1.0 else "")
                 + (f"; the whole fricobs `simulate()` call (incl. torques and modes on every output row) takes "
                    f"{fmt_t(f_err.call_s)}" if f_err.call_s else ""), ""]
        lines += [f"{n}" for n in case.notes] + ([""] if case.notes else [])
        lines += case_table(case, [f_err, f_est] + extra_f + ladder + s_runs, f_err)
        sections.append("\n".join(lines))
        print("\n" + "\n".join(lines), flush=True)

        ok_runs = [r for r in s_runs if r.status == "ok" and r.time_s is not None]
        fastest = min(ok_runs, key=lambda r: r.time_s) if ok_runs else None
        big = next((r for r in s_runs if r.method == ("Radau" if case.stiff else "RK45")), None)
        summary.append((case, f_err, big, fastest, refs, ladder))
        if f_abs is not None and f_abs.status == "ok":
            summary.append((case, f_abs, big, fastest, refs, ladder))

        # per-step cost
        if traj is not None:
            ns_err = compiled_rhs_ns(case, traj)
            ns_est = compiled_rhs_ns(case, traj, system.ESTIMATE)
            internal = f_err.extra.get("internal", "error")
            code = getattr(system, "COORDINATES", {}).get(internal, system.ERROR)
            ns = compiled_rhs_ns(case, traj, code) if code not in (system.ERROR, system.ESTIMATE) else (
                ns_err if code == system.ERROR else ns_est)
            py_us = python_rhs_us(case, traj)
            hand = hand_rhs_ns(case, traj)
            per_step = f_err.time_s / f_err.steps * 1e9
            evals = f_err.nfev / f_err.steps
            sc = [r for r in s_runs if r.time_s and r.steps and r.status == "ok"]
            sc_cost = ", ".join(f"{r.method} {r.time_s / r.steps * 1e6:.0f}" for r in sc)
            costs.append(f"| {case.key} | {f_err.method} ({internal}) | {f_err.steps} | {evals:.1f} | "
                         f"{per_step / 1e3:.2f} | {ns_err:.0f} | {ns_est:.0f} | {ns:.0f} | {hand:.0f} | "
                         f"{evals * ns / per_step * 100:.0f}% | {py_us:.2f} | {sc_cost} |")
            scipy_cost = {r.method: (r.time_s / r.steps * 1e6, r.nfev / r.steps) for r in sc}
            obs.append({"per_step_us": per_step / 1e3, "ns": ns, "hand": hand, "py_us": py_us,
                        "share": evals * ns / per_step, "scipy": scipy_cost,
                        "fastest": fastest.method if fastest else None})

    # summary
    sum_lines = ["| case | fricobs (error coords) | 100x target: scipy " "RK45 (switch) / Radau (stiff smooth)"
                 " | 10x target: fastest scipy | fastest scipy method |", "|---|---|---|---|---|"]
    for case, f, big, fastest, refs, ladder in summary:
        big_txt = f"{big.method}: {verdict(f, big, 100, refs, case.atol, ladder)}" if big is not None else "—"
        fast_txt = (verdict(f, fastest, 10, refs, case.atol, ladder) if fastest is not None
                    else "no scipy method succeeded")
        fast_name = f"{fastest.label}, {fmt_t(fastest.time_s)}" if fastest is not None else "—"
        variant = " (error_accuracy: absolute)" if f.extra.get("tol_label", "").endswith("absolute") else ""
        sum_lines.append(f"| {case.key}{variant} | {fmt_t(f.time_s)} | {big_txt} | {fast_txt} | {fast_name} |")

    cost_lines = ["| case | method (integrated coords) | steps | rhs evals / step | fricobs µs / step "
                  "| compiled rhs ns: error coords | estimate coords | integrated coords | hand-written njit rhs ns "
                  "| rhs share of a step | pure-Python rhs µs / call | scipy µs / step |",
                  "|---|---|---|---|---|---|---|---|---|---|---|---|"] + costs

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
        "ratio of the loosest tighter-tolerance fricobs run that is as accurate is given too.",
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
* scipy script: `bench/cases.py::make_scipy_problem`, the model of DESIGN.md section 2 in estimate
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


if __name__ == "__main__":
    sys.exit(main())
