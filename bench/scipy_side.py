"""The scipy side: ``solve_ivp`` on the pure-Python right-hand side, each attempt under a SIGALRM budget."""

from __future__ import annotations

import signal
import time
import warnings

from cases import Case, make_scipy_problem
from records import WITH_JAC, Run
from scipy.integrate import solve_ivp

SCIPY_METHODS = ("RK45", "DOP853", "Radau", "BDF", "LSODA")
# skipped by --quick: the ones that run into the budget (measured with the full run)
SLOW = {"fig3.10": ("RK45", "DOP853"), "osc150": ("LSODA",)}


class OverBudget(Exception):
    """Raised by the SIGALRM handler when a ``solve_ivp`` attempt passes its budget."""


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
    """scipy ``method`` on ``case`` at the case's tolerances: best of a few attempts, plus the mid-time state."""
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
