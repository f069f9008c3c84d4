"""Per-step cost: the compiled fricobs rhs, the hand-written njit rhs of :mod:`cases` and the pure-Python rhs,
each timed on the states of the fricobs trajectory, against fricobs's and scipy's cost per step."""

from __future__ import annotations

import math
import time

import cases as cases_mod
import numba
import numpy as np
from cases import Case, make_scipy_problem
from fricobs_side import fricobs_cfg
from records import Run

from fricobs import params
from fricobs.model import loop as system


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


COST_HEADER = [
    "| case | method (integrated coords) | steps | rhs evals / step | fricobs µs / step "
    "| compiled rhs ns: error coords | estimate coords | integrated coords | hand-written njit rhs ns "
    "| rhs share of a step | pure-Python rhs µs / call | scipy µs / step |",
    "|---|---|---|---|---|---|---|---|---|---|---|---|",
]


def cost_row(case: Case, f_err: Run, traj, s_runs: list[Run], fastest: Run | None) -> tuple[str, dict]:
    """One row of the per-step cost table for ``case`` (fricobs in error coordinates with its trajectory
    ``traj``, the scipy runs ``s_runs``) and the measured facts :func:`report.observations` summarises."""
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
    row = (f"| {case.key} | {f_err.method} ({internal}) | {f_err.steps} | {evals:.1f} | "
           f"{per_step / 1e3:.2f} | {ns_err:.0f} | {ns_est:.0f} | {ns:.0f} | {hand:.0f} | "
           f"{evals * ns / per_step * 100:.0f}% | {py_us:.2f} | {sc_cost} |")
    scipy_cost = {r.method: (r.time_s / r.steps * 1e6, r.nfev / r.steps) for r in sc}
    obs = {"per_step_us": per_step / 1e3, "ns": ns, "hand": hand, "py_us": py_us,
           "share": evals * ns / per_step, "scipy": scipy_cost,
           "fastest": fastest.method if fastest else None}
    return row, obs
