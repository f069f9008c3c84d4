#!/usr/bin/env python
"""The peers of ``make bench`` side by side in one run (issue 31): compiled ODE solvers and native AUTO-07p.

Optional peers, bench-only (``make bench-peers`` installs them into the venv; none is a dependency of fricobs).
A peer that is not installed, or fails, is reported as such with the reason, and the rest still runs.

Simulation, on the cases of :mod:`cases` (fig 3.3, 3.10, 4.13, r = 0.9, osc150; the parameters and the
scipy script's model of docs/model.md, estimate coordinates ``[x1, x2, xh]``):

* fricobs: ``engine.simulate(cfg)`` at the case's tolerances, ``method: auto``, error coordinates, as
  bench/run.py runs it (:func:`fricobs_side.run_fricobs`): the integration alone (``traj.wall_s``) and the
  whole call, best of >= 7 after a warm-up;
* numbalsoda ``lsoda`` and ``dop853`` with the loop as a ``numba.cfunc`` right-hand side (the way its docs
  recommend: the field compiled, passed to the C solvers by address): the whole call a user makes from
  Python (the arrays set up, the jitted ``lsoda``/``dop853`` called, the states at the check times
  returned), and the integration alone (the same call from inside a numba-compiled loop, no dispatch);
* CasADi CVODES (BDF, Newton with the AD Jacobian, the field as SX expressions): the whole
  ``F(x0=...)`` call and the integration alone (CasADi's own ``t_wall_total``); building the
  integrator is reported apart.

Matched accuracy: each peer's tolerance is walked from 1e4 x the case's to 1e-4 x, down to rtol 1e-14
(atol / rtol kept as the case's, half-decade steps; two failures in a row end the walk) and the loosest at
which its error is at most fricobs's at every check time (max abs over the state at t_end and, where the
case has one, at t_mid, against the tight reference of bench/references.py; errors below the reference's own
uncertainty or the case's atol count as equal, the rule of bench/run.py) is the one timed. Where the
reference resolves no error (osc150: its cross-check differs by more than 1e-6) the peer runs at the case's
own tolerance. Ratios are peer time / fricobs time, both measured in this run.

Continuation: the four Table 5.2 rows (eps 1e4 and 1e6, n2 0.02 and 0.2): ``fricobs continue
configs/table-5.2.yaml [--set ...]`` as a command (its ``wall_s`` and the whole command), against AUTO-07p
natively compiled through bifpy (``transpile=True``, :mod:`auto_peer`: the executables alone and the whole
calls, tracing and compiling included), alternating, ``--repeat`` times each after one untimed warm-up; AUTO
through Python callbacks as a second row (on the first Table 5.2 row, once: ``--callback-rows``). AUTO is
asked for the same stretch of branch as fricobs went (to r = 1.01, or where fricobs stopped); the fold must
agree to 1e-9.

``.venv/bin/python bench/peers.py [--output bench/RESULTS-peers.md]``; ``--quick``: fewer repeats, only the
first continuation row.
"""

from __future__ import annotations

import argparse
import contextlib
import ctypes
import datetime as dt
import math
import os
import statistics
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

# numbalsoda's DOP853 is Hairer's Fortran: unbuffered, so that what it prints lands where c_output() catches it
# (read by libgfortran when it loads, with numbalsoda, after this)
os.environ.setdefault("GFORTRAN_UNBUFFERED_PRECONNECTED", "y")

import numpy as np  # noqa: E402

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import auto_peer  # noqa: E402
from cases import BY_KEY, CASES, Case, hand_params, make_scipy_problem  # noqa: E402
from fricobs_side import run_fricobs  # noqa: E402
from machine import machine  # noqa: E402
from records import Run  # noqa: E402
from references import max_err, reference  # noqa: E402
from report import acc_ok, fmt_e, fmt_t  # noqa: E402

SCALES = (1e4, 3e3, 1e3, 3e2, 1e2, 30.0, 10.0, 3.0, 1.0, 0.3, 0.1, 0.03, 0.01, 3e-3, 1e-3, 3e-4, 1e-4)
"""Tolerance ladder of the peers, times the case's rtol and atol, loosest first."""
MIN_RTOL = 1e-14
MXSTEP = 10**6
"""numbalsoda's and CVODES's step limit per output interval: their defaults (1e4) stop the long cases; a run that
needs more than 1e6 steps takes 100x fricobs's time or more on every case and is reported as failed."""
ROWS = [
    ("eps 1e4, n2 0.02", []),
    ("eps 1e4, n2 0.2", ["controller.n2=0.2"]),
    ("eps 1e6, n2 0.02", ["friction.eps=1e6"]),
    ("eps 1e6, n2 0.2", ["friction.eps=1e6", "controller.n2=0.2"]),
]
"""The four Table 5.2 rows as ``fricobs --set`` overrides of configs/table-5.2.yaml."""
SAME_FOLD = 1e-9


def _why_not(module: str) -> str | None:
    try:
        __import__(module)
    except Exception as exc:
        return f"{type(exc).__name__}: {exc} (make bench-peers installs it)"
    return None


def best_of(fn, min_repeats: int, cap_s: float) -> tuple[float, int]:
    """The best wall time of ``fn()`` over at least ``min_repeats`` calls (more while under ``cap_s``)."""
    best, n, spent = math.inf, 0, 0.0
    while n < min_repeats or (spent < cap_s and n < 200):
        t0 = time.perf_counter()
        fn()
        dt_ = time.perf_counter() - t0
        best, n, spent = min(best, dt_), n + 1, spent + dt_
    return best, n


# ------------------------------------------------------------------ numbalsoda: the loop as a numba cfunc


_NUMBALSODA = {}


def _numbalsoda():
    """``(lsoda, dop853, rhs address by model, njit field by model, repeat kernels)``, built once.

    The right-hand side is the loop of docs/model.md ('The thesis's loop') in estimate coordinates, written
    for numba from the equations: smooth friction (3.1), or the switch model (4.50)-(4.52) with ``|u| <= Fs``
    as stick; parameters from the data array of :func:`cases.hand_params` (beta = 1, Table 2.1)."""
    if _NUMBALSODA:
        return _NUMBALSODA
    import numba
    from numba import carray, cfunc, njit
    from numbalsoda import dop853, lsoda, lsoda_sig

    two_over_pi = 2.0 / math.pi

    @njit(inline="always")
    def smooth_field(u, du, p):
        n1, n2, L, Jm, Fs, Fc, vs, b, r, eps = p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7], p[8], p[9]
        x1, x2, xh = u[0], u[1], u[2]
        uc = -n1 * x1 - n2 * xh
        f = two_over_pi * (Fc + (Fs - Fc) * math.exp(-abs(x2) / vs)) * math.atan(eps * x2)
        fc = two_over_pi * (Fc + (Fs - Fc) * math.exp(-abs(xh) / vs)) * math.atan(eps * xh)
        du[0] = x2
        du[1] = (uc + r * fc - b * x2 - f) / Jm
        du[2] = -n1 / Jm * x1 + L * x2 - (L * Jm + b + n2) / Jm * xh

    @njit(inline="always")
    def sgn(v):
        return 1.0 if v > 0.0 else (-1.0 if v < 0.0 else 0.0)

    @njit(inline="always")
    def switch_field(u, du, p):
        n1, n2, L, Jm, Fs, Fc, vs, b, r, eta = p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7], p[8], p[10]
        x1, x2, xh = u[0], u[1], u[2]
        uc = -n1 * x1 - n2 * xh
        if abs(xh) > eta:  # the compensation (4.52)
            fc = (Fc + (Fs - Fc) * math.exp(-abs(xh) / vs)) * sgn(xh)
        else:
            fc = Fs * sgn(uc)
        tau = uc + r * fc
        if abs(x2) > eta:  # the switch model (4.50): slip
            f = (Fc + (Fs - Fc) * math.exp(-abs(x2) / vs)) * sgn(x2)
        elif abs(tau) <= Fs:  # stick: the friction holds the torque
            f = tau
        else:
            f = Fs * sgn(tau)
        du[0] = x2
        du[1] = (tau - b * x2 - f) / Jm
        du[2] = -n1 / Jm * x1 + L * x2 - (L * Jm + b + n2) / Jm * xh

    @cfunc(lsoda_sig)
    def smooth_rhs(t, u, du, p):
        smooth_field(carray(u, (3,)), carray(du, (3,)), carray(p, (11,)))

    @cfunc(lsoda_sig)
    def switch_rhs(t, u, du, p):
        switch_field(carray(u, (3,)), carray(du, (3,)), carray(p, (11,)))

    @njit
    def repeat_lsoda(address, u0, t_eval, data, rtol, atol, mxstep, k):
        for _ in range(k):
            usol, ok = lsoda(address, u0, t_eval, data=data, rtol=rtol, atol=atol, mxstep=mxstep)
        return usol, ok

    @njit
    def repeat_dop853(address, u0, t_eval, data, rtol, atol, mxstep, k):
        for _ in range(k):
            usol, ok = dop853(address, u0, t_eval, data=data, rtol=rtol, atol=atol, mxstep=mxstep)
        return usol, ok

    _NUMBALSODA.update(lsoda=lsoda, dop853=dop853, numba=numba,
                       address={"smooth": smooth_rhs.address, "switch": switch_rhs.address},
                       field={"smooth": njit(lambda u, du, p: smooth_field(u, du, p)),
                              "switch": njit(lambda u, du, p: switch_field(u, du, p))},
                       repeat={"lsoda": repeat_lsoda, "dop853": repeat_dop853})
    return _NUMBALSODA


# ------------------------------------------------------------------ CasADi: the loop as SX expressions


def casadi_field(case: Case):
    """``(x, ode)``: the loop of docs/model.md in estimate coordinates as CasADi SX expressions."""
    import casadi as ca

    n1, n2, L, Jm, Fs, Fc, vs, b, r, eps, eta = (float(v) for v in hand_params(case))
    x = ca.SX.sym("x", 3)
    x1, x2, xh = x[0], x[1], x[2]
    uc = -n1 * x1 - n2 * xh

    def g(v):
        return Fc + (Fs - Fc) * ca.exp(-ca.fabs(v) / vs)

    if case.model == "smooth":
        f = 2.0 / math.pi * g(x2) * ca.atan(eps * x2)
        tau = uc + r * 2.0 / math.pi * g(xh) * ca.atan(eps * xh)
    else:
        tau = uc + r * ca.if_else(ca.fabs(xh) > eta, g(xh) * ca.sign(xh), Fs * ca.sign(uc))
        f = ca.if_else(ca.fabs(x2) > eta, g(x2) * ca.sign(x2),
                       ca.if_else(ca.fabs(tau) <= Fs, tau, Fs * ca.sign(tau)))
    ode = ca.vertcat(x2, (tau - b * x2 - f) / Jm, -n1 / Jm * x1 + L * x2 - (L * Jm + b + n2) / Jm * xh)
    return x, ode


# ------------------------------------------------------------------ one peer on one case


@dataclass
class PeerRun:
    peer: str
    rtol: float | None = None
    atol: float | None = None
    call_s: float | None = None  # the whole call a user makes
    integration_s: float | None = None  # the integration alone
    setup_s: float | None = None  # CasADi: building the integrator
    err_end: float | None = None
    err_mid: float | None = None
    matched: str = ""  # how the tolerance was chosen
    status: str = "ok"
    detail: str = ""
    tried: list[str] = field(default_factory=list)


def short(text) -> str:
    """One line of at most 120 characters (an error message in a table cell)."""
    lines = [ln.strip() for ln in str(text).splitlines() if ln.strip()]
    line = lines[-1] if lines else ""
    return line if len(line) <= 120 else line[:117] + "..."


def check_times(case: Case) -> list[float]:
    return [case.t_mid, case.t_end] if case.t_mid is not None else [case.t_end]


class NumbalsodaPeer:
    """numbalsoda's ``lsoda`` or ``dop853`` on a case, the field a numba cfunc."""

    def __init__(self, method: str):
        self.method, self.name = method, f"numbalsoda {method.upper()} (numba cfunc)"

    def states(self, case: Case, rtol: float, atol: float):
        nb = _numbalsoda()
        solver = nb[self.method]
        usol, ok = solver(nb["address"][case.model], np.array(case.x0, float),
                          np.array([0.0] + check_times(case)), data=hand_params(case), rtol=rtol, atol=atol,
                          mxstep=MXSTEP)
        if not ok:
            raise RuntimeError(f"{self.method} did not reach t_end (success = False)")
        return usol[1:]

    def time(self, case: Case, rtol: float, atol: float, run: PeerRun, quick: bool):
        nb = _numbalsoda()
        solver, address, x0, ts = nb[self.method], nb["address"][case.model], case.x0, check_times(case)

        def call():  # what a user writes: the arrays, the call, the states at the check times
            usol, ok = solver(address, np.array(x0, float), np.array([0.0] + ts), data=hand_params(case),
                              rtol=rtol, atol=atol, mxstep=MXSTEP)
            return usol[1:]

        call()
        run.call_s, _ = best_of(call, 3 if quick else 7, 0.3 if quick else 1.0)
        repeat = nb["repeat"][self.method]
        args = (address, np.array(x0, float), np.array([0.0] + ts), hand_params(case), rtol, atol, MXSTEP)
        repeat(*args, 1)
        k = max(1, int(0.02 / max(run.call_s, 1e-7)))
        best, _ = best_of(lambda: repeat(*args, k), 3 if quick else 5, 0.2 if quick else 0.6)
        run.integration_s = best / k


class CasadiPeer:
    """CasADi's CVODES (its defaults: BDF, Newton, dense linear solver, the AD Jacobian) on a case."""

    name = "CasADi CVODES (SX)"

    def __init__(self):
        self._cache = {}

    def integrator(self, case: Case, rtol: float, atol: float):
        key = (case.key, rtol, atol)
        if key not in self._cache:
            import casadi as ca

            t0 = time.perf_counter()
            x, ode = casadi_field(case)
            F = ca.integrator("F", "cvodes", {"x": x, "ode": ode}, 0.0, check_times(case),
                              {"abstol": atol, "reltol": rtol, "max_num_steps": MXSTEP, "record_time": True})
            self._cache = {key: (F, time.perf_counter() - t0)}
        return self._cache[key]

    def states(self, case: Case, rtol: float, atol: float):
        F, _ = self.integrator(case, rtol, atol)
        return np.asarray(F(x0=np.array(case.x0, float))["xf"].full()).T

    def time(self, case: Case, rtol: float, atol: float, run: PeerRun, quick: bool):
        F, run.setup_s = self.integrator(case, rtol, atol)
        x0 = case.x0
        inner = []

        def call():
            out = np.asarray(F(x0=np.array(x0, float))["xf"].full()).T
            inner.append(F.stats()["t_wall_total"])
            return out

        call()
        run.call_s, _ = best_of(call, 3 if quick else 7, 0.3 if quick else 1.0)
        run.integration_s = min(inner)


def errors(states, refs: dict) -> tuple[float | None, float | None]:
    """``(err_end, err_mid)`` of the states at the check times against the references."""
    states = list(states)
    end = max_err(states[-1], refs["end"])
    mid = max_err(states[0], refs.get("mid")) if "mid" in refs else None
    return end, mid


def as_run(r: PeerRun) -> Run:
    return Run("peer", r.peer, "estimate", err_end=r.err_end, err_mid=r.err_mid)


UNRESOLVED = 1e-6
"""A reference whose cross-check differs by more than this (osc150: by the size of the oscillation) resolves no
error worth matching: the peers then run at the case's own tolerance (compare the times only)."""


def unresolved(f: Run, refs: dict) -> bool:
    """Whether the reference's own uncertainty is both above fricobs's error and above :data:`UNRESOLVED`."""
    for which, fe in (("end", f.err_end), ("mid", f.err_mid)):
        ref = refs.get(which)
        if ref is not None and fe is not None and ref.spread is not None and ref.spread >= max(fe, UNRESOLVED):
            return True
    return False


@contextlib.contextmanager
def c_output(lines: list[str]):
    """What the peers' C and Fortran code prints on stdout (numbalsoda's "the problem seems to become stiff",
    "steps taken before reaching tout") goes to ``lines`` instead of the terminal."""
    libc = ctypes.CDLL(None)
    sys.stdout.flush()
    saved = os.dup(1)
    with tempfile.TemporaryFile(mode="w+b") as tmp:
        os.dup2(tmp.fileno(), 1)
        try:
            yield lines
        finally:
            libc.fflush(None)
            os.dup2(saved, 1)
            os.close(saved)
            tmp.seek(0)
            lines += [ln.strip() for ln in tmp.read().decode(errors="replace").splitlines() if ln.strip()]


def run_peer(peer, case: Case, f: Run, refs: dict, quick: bool) -> PeerRun:
    """The peer at the loosest tolerance of the ladder that is as accurate as fricobs, then timed."""
    run = PeerRun(peer.name)
    if unresolved(f, refs):
        ladder, run.matched = [1.0], "the case's tolerance (the reference resolves no error here: times only)"
    else:
        ladder = [s for s in SCALES if case.rtol * s >= MIN_RTOL]
    chosen, tightest, failures = None, None, 0
    for s in ladder:
        if failures == 2:  # two tolerances in a row failed (an explicit method on a stiff case): no tighter one
            run.tried.append("tighter ones not tried")
            break
        rtol, atol = case.rtol * s, case.atol * s
        said: list[str] = []
        try:
            with c_output(said):
                st = peer.states(case, rtol, atol)
        except Exception as exc:
            run.tried.append(f"rtol {rtol:g}: failed ({short(exc)}{'; it said: ' + short(said[-1]) if said else ''})")
            failures += 1
            continue
        failures = 0
        e_end, e_mid = errors(st, refs)
        run.tried.append(f"rtol {rtol:g}: {fmt_e(e_end)}" + (f" / {fmt_e(e_mid)}" if e_mid is not None else ""))
        tightest = (rtol, atol, e_end, e_mid)
        probe = PeerRun(peer.name, err_end=e_end, err_mid=e_mid)
        if len(ladder) == 1 or acc_ok(as_run(probe), f, refs, case.atol)[0]:
            chosen = tightest
            break
    if chosen is None and tightest is None:
        run.status, run.matched = "failed", "failed at every tolerance tried"
        return run
    if chosen is None:
        chosen = tightest
        run.status = "less accurate"
        run.matched = f"not matched: its tightest tolerance that ran (rtol {chosen[0]:g}) is less accurate"
    elif not run.matched:
        run.matched = f"matched at rtol {chosen[0]:g}, atol {chosen[1]:g} (x{chosen[0] / case.rtol:g} the case's)"
    run.rtol, run.atol, run.err_end, run.err_mid = chosen
    try:
        with c_output([]):
            peer.time(case, run.rtol, run.atol, run, quick)
    except Exception as exc:
        run.status, run.detail = "failed", f"{type(exc).__name__}: {short(exc)}"
    return run


def check_fields(cases: list[Case]) -> list[str]:
    """The peers' fields against the scipy script's (the model bench/run.py compares with) at a few states."""
    notes = []
    rng = np.random.default_rng(3)
    nb = _NUMBALSODA.get("field") if _NUMBALSODA else None
    for case in cases:
        fun, _ = make_scipy_problem(case)
        ys = rng.normal(scale=[0.05, 0.05, 0.05], size=(16, 3))
        ys[:4, 1] = ys[:4, 2] = 0.0  # at rest: the stick branch and the compensation at xh = 0
        ref = np.array([fun(0.0, list(y)) for y in ys])
        if nb is not None:
            out = np.empty(3)
            got = []
            for y in ys:
                nb[case.model](y, out, hand_params(case))
                got.append(out.copy())
            d = float(np.max(np.abs(np.array(got) - ref) / (1.0 + np.abs(ref))))
            if d > 1e-12:
                raise SystemExit(f"{case.key}: the numba field differs from the scipy script's by {d:.1e}")
        if _why_not("casadi") is None:
            import casadi as ca

            x, ode = casadi_field(case)
            fn = ca.Function("f", [x], [ode])
            got = np.array([np.asarray(fn(y)).ravel() for y in ys])
            d = float(np.max(np.abs(got - ref) / (1.0 + np.abs(ref))))
            if d > 1e-12:
                raise SystemExit(f"{case.key}: the CasADi field differs from the scipy script's by {d:.1e}")
    notes.append("the peers' fields equal the scipy script's (bench/cases.py) to 1e-12 at 16 states per case, "
                 "4 of them at rest (stick, compensation at xh = 0)")
    notes += [
        "the peers integrate estimate coordinates `[x1, x2, xh]` (as a user writes the loop); fricobs the coordinates "
        "`method: auto` picks (log-error for the smooth r = 1 cases, in which e = 0 stays invariant)",
        "a peer's whole call returns the states at the check times only (numbalsoda's `t_eval`, CasADi's output "
        "grid); fricobs's returns every step with torques and modes: part of the whole-call difference is output "
        "the peers do not produce",
        "numbalsoda takes no Jacobian (its LSODA differences the field itself); CasADi's CVODES gets the exact one "
        "by AD. CasADi's `jit` (the field compiled by the C compiler) was tried on fig4.13 and changed nothing "
        "measurable (CVODES's own per-step cost dominates), so the SX field is used as is",
        f"step limit {MXSTEP:,} per output interval for numbalsoda and CVODES (their default 1e4 stops the long "
        "cases): a run that needs more takes 100x fricobs's time or more and is reported as failed",
        "osc150: L = 35 < L_c, the errors are not resolved by any reference (bench/RESULTS.md): the peers run at the "
        "case's tolerance and only the times compare",
    ]
    return notes


def fmt_x(x: float | None) -> str:
    if x is None or not math.isfinite(x):
        return "—"
    return f"{x:.0f}x" if x >= 10 else f"{x:.2g}x"


def simulation(keys: list[str], quick: bool, budget: float) -> tuple[list[str], list[str]]:
    """The simulation section: per case fricobs and every peer; returns (Markdown lines, notes)."""
    peers, missing = [], []
    why = _why_not("numbalsoda")
    if why is None:
        try:
            _numbalsoda()
            peers += [NumbalsodaPeer("lsoda"), NumbalsodaPeer("dop853")]
        except Exception as exc:
            missing.append(f"numbalsoda: installed, but the cfunc field did not build: {type(exc).__name__}: {exc}")
    else:
        missing.append(f"numbalsoda not run: {why}")
    why = _why_not("casadi")
    if why is None:
        peers.append(CasadiPeer())
    else:
        missing.append(f"CasADi not run: {why}")
    cases = [BY_KEY[k] for k in keys]
    notes = check_fields(cases) if peers else []
    head = ["case", "fricobs: integration / whole call", "fricobs err (t_mid; t_end)"]
    for p in peers:
        head.append(f"{p.name}: integration / whole call")
    for p in peers:
        head.append(f"{p.name} / fricobs: integration; whole call")
    summary = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    detail = ["| case | peer | tolerance chosen | err @ t_mid | err @ t_end | integration | whole call | "
              "setup | peer / fricobs: integration; whole call | ladder (err @ t_end / t_mid) |",
              "|---|---|---|---|---|---|---|---|---|---|"]
    compile_seen: dict = {}
    for case in cases:
        print(f"== {case.key}: {case.title}", flush=True)
        f, _ = run_fricobs(case, "error", quick, compile_seen)
        refs = {"end": reference(case, case.t_end, True, budget)}
        if case.t_mid is not None:
            refs["mid"] = reference(case, case.t_mid, True, budget)
        f.err_end, f.err_mid = max_err(f.y_end, refs["end"]), max_err(f.y_mid, refs.get("mid"))
        errs = (f"{fmt_e(f.err_mid)}; " if case.t_mid is not None else "") + fmt_e(f.err_end)
        print(f"  fricobs {f.method}: {fmt_t(f.time_s)} / {fmt_t(f.call_s)}, err {errs}", flush=True)
        cells, ratios = [], []
        detail.append(f"| {case.key} | fricobs {f.method} ({f.extra.get('internal', 'error')} coords) | "
                      f"rtol {case.rtol:g}, atol {case.atol:g} (the case's) | {fmt_e(f.err_mid)} | "
                      f"{fmt_e(f.err_end)} | {fmt_t(f.time_s)} | {fmt_t(f.call_s)} | — | 1x | — |")
        for p in peers:
            r = run_peer(p, case, f, refs, quick)
            ri = r.integration_s / f.time_s if r.integration_s and f.time_s else None
            rc = r.call_s / f.call_s if r.call_s and f.call_s else None
            flag = "" if r.status == "ok" else f" ({r.status})"
            print(f"  {p.name}: {r.matched}; {fmt_t(r.integration_s)} / {fmt_t(r.call_s)}, err "
                  f"{fmt_e(r.err_mid)}; {fmt_e(r.err_end)}{flag} {r.detail}", flush=True)
            cells.append(f"{fmt_t(r.integration_s)} / {fmt_t(r.call_s)}{flag}")
            ratios.append(f"{fmt_x(ri)}; {fmt_x(rc)}")
            detail.append(f"| {case.key} | {p.name} | {r.matched}{': ' + r.detail if r.detail else ''} | "
                          f"{fmt_e(r.err_mid)} | {fmt_e(r.err_end)} | {fmt_t(r.integration_s)} | {fmt_t(r.call_s)} | "
                          f"{fmt_t(r.setup_s) if r.setup_s is not None else '—'} | {fmt_x(ri)}; {fmt_x(rc)} | "
                          f"{'; '.join(r.tried)} |")
        summary.append("| " + " | ".join([case.key, f"{fmt_t(f.time_s)} / {fmt_t(f.call_s)}", errs] + cells + ratios)
                       + " |")
    lines = summary + ["", "Per case, with the tolerance each peer got and the errors of its ladder:", ""] + detail
    return ([f"* {m}" for m in missing] + ([""] if missing else []) + lines), notes


# ------------------------------------------------------------------ continuation: the four Table 5.2 rows


def continuation(rows, repeat: int, callback_rows: set[int]) -> tuple[list[str], list[str]]:
    """The continuation section: per Table 5.2 row fricobs's command against native (and callback) AUTO."""
    from continuation import CONFIG, ROOT, fricobs_run

    from fricobs import config

    why = auto_peer.available(transpile=True)
    why_cb = auto_peer.available()
    out, notes = [], []
    head = ("| Table 5.2 row | fricobs points, last r | fricobs continuation (wall_s) / whole command | "
            "AUTO native points, last r | AUTO native: executables / whole calls | "
            "AUTO native / fricobs: continuation; whole | r_Fold fricobs | r_Fold AUTO - fricobs | "
            "largest trivial-multiplier error fricobs; AUTO |")
    out += [head, "|---|---|---|---|---|---|---|---|---|"]
    cb_lines, drew, shot = [], set(), set()  # whether fricobs's commands drew the figure, checked the fold by shooting
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        fricobs_run(tmp)  # warm-up: numba's cache (or compilation); AUTO's Fortran needs none
        for i, (label, sets) in enumerate(rows):
            print(f"== continuation, {label}", flush=True)
            cfg = config.load(str(ROOT / CONFIG), sets)
            fr, au, until = [], [], None
            for _ in range(repeat):  # alternating: the load of the shared machine hits both alike
                fr.append(fricobs_run(tmp, sets))
                if until is None:
                    last = fr[-1]
                    until = min(auto_peer.UNTIL, float(last["last_value"]))
                if why is None:
                    try:
                        au.append(auto_peer.run(cfg, until=until, transpile=True))
                    except Exception as exc:
                        why = f"installed, but the native AUTO run failed: {type(exc).__name__}: {exc}"
            last = fr[-1]
            drew |= {bool(r.get("figure")) for r in fr}
            shot |= {any(f.get("shooting_r") is not None for f in r["folds"]) for r in fr}
            f_wall = statistics.median(r["wall_s"] for r in fr)
            f_cmd = statistics.median(r["command_wall_s"] for r in fr)
            fold = last["folds"][0]["r"] if last["folds"] else math.nan
            f_cells = (f"| {label} | {last['points']}, {last['last_value']:.6f} ({last['stop']}) | "
                       f"{f_wall:.2f} s / {f_cmd:.2f} s |")
            print(f"  fricobs: {last['points']} points to r = {last['last_value']:.6f}, {f_wall:.2f} s / "
                  f"{f_cmd:.2f} s, fold {fold:.12f}", flush=True)
            if why is None and au:
                a = au[-1]
                a_exe = statistics.median(x.exe_total_s for x in au)
                a_tot = statistics.median(x.total_s for x in au)
                reached = "" if a.reached else f" (stopped short of {until:.6f}: no convergence, MX)"
                d_fold = (a.folds[0] - fold) if a.folds else math.nan
                same = "same" if abs(d_fold) <= SAME_FOLD else "**differs**"
                out.append(f"{f_cells} {a.points}, {a.last_r:.6f}{reached} | {a_exe:.2f} s / {a_tot:.2f} s | "
                           f"{a_exe / f_wall:.2f}x; {a_tot / f_cmd:.2f}x | {fold:.12f} | {d_fold:.1e} ({same}) | "
                           f"{last['max_trivial_multiplier_error']:.1e}; {a.trivial_error:.1e} |")
                print(f"  AUTO native: {a.points} points to r = {a.last_r:.6f}, {a_exe:.2f} s / {a_tot:.2f} s, "
                      f"folds {a.folds}", flush=True)
            else:
                out.append(f"{f_cells} AUTO-07p not run: {why} (make bench-peers installs it) | | | | {fold:.12f} | | "
                           f"{last['max_trivial_multiplier_error']:.1e}; — |")
            if i in callback_rows:
                if why_cb is None:
                    try:
                        t0 = time.perf_counter()
                        cb = auto_peer.run(cfg, until=until)
                        print(f"  AUTO callbacks: {cb.points} points, {time.perf_counter() - t0:.1f} s", flush=True)
                        d_fold = (cb.folds[0] - fold) if cb.folds else math.nan
                        short = "" if cb.reached else f" (stopped short of {until:.6f}: no convergence, MX)"
                        cb_lines.append(f"| {label} | {cb.points}, {cb.last_r:.6f}{short} | {cb.total_s:.2f} s | "
                                        f"{cb.total_s / f_wall:.1f}x; {cb.total_s / f_cmd:.1f}x | {d_fold:.1e} | "
                                        f"{cb.trivial_error:.1e} |")
                    except Exception as exc:
                        cb_lines.append(f"| {label} | the callback run failed: {type(exc).__name__}: {exc} | | | | |")
                else:
                    cb_lines.append(f"| {label} | AUTO-07p not run: {why_cb} | | | | |")
    notes += [
        "AUTO's constants are the fastest found that keep the folds (bench/auto_peer.py's notes); NTST 128 is "
        "the smallest mesh with which AUTO gets past the fold to r = 1.01 at eps = 1e4",
        "a row whose AUTO branch stopped short (no convergence at the minimum step, MX; at eps = 1e6 near "
        "r = 1.00023 whatever the constants tried) compares a shorter AUTO branch with fricobs's",
        "fricobs's whole command (its defaults) writes the HDF5 file"
        + {frozenset({True}): ", confirms the fold by shooting", frozenset({False}): ", without the shooting check"}
        .get(frozenset(shot), ", with the shooting check in some runs only")
        + {frozenset({True}): " and draws the branch figure", frozenset({False}): " and draws no figure (--plot "
           "would)"}.get(frozenset(drew), ", the figure in some runs only") + "; AUTO's whole calls do none of these",
        "the trivial Floquet multiplier (exactly 1 for any cycle) measures how well a cycle is resolved",
    ]
    if cb_lines:
        out += ["", "AUTO-07p through Python callbacks (fricobs's compiled kernels called back from AUTO's Fortran; "
                "the same AUTO constants), once:", "",
                "| Table 5.2 row | points, last r | whole calls | AUTO callbacks / fricobs: continuation; whole "
                "command | r_Fold AUTO - fricobs | largest trivial-multiplier error |",
                "|---|---|---|---|---|---|", *cb_lines]
    return out, notes


# ------------------------------------------------------------------ the report


def versions() -> str:
    parts = []
    for mod in ("numbalsoda", "casadi", "bifpy"):
        try:
            from importlib.metadata import version

            parts.append(f"{mod} {version(mod)}")
        except Exception:
            parts.append(f"{mod} not installed")
    return ", ".join(parts)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", default=",".join(c.key for c in CASES), help="comma-separated case keys")
    ap.add_argument("--repeat", type=int, default=None, help="continuation runs per row and tool (default 3; "
                    "quick 1)")
    ap.add_argument("--callback-rows", default="1", help="Table 5.2 rows (1-4, comma-separated, or none) that also "
                    "get the AUTO callback run")
    ap.add_argument("--budget", type=float, default=10.0, help="seconds per scipy cross-check of a reference")
    ap.add_argument("--quick", action="store_true", help="fewer repeats, the first continuation row only")
    ap.add_argument("--no-simulation", action="store_true")
    ap.add_argument("--no-continuation", action="store_true")
    ap.add_argument("--output", type=Path, help="also write the Markdown here (bench/RESULTS-peers.md)")
    args = ap.parse_args(argv)
    keys = [k.strip() for k in args.cases.split(",") if k.strip()]
    unknown = [k for k in keys if k not in BY_KEY]
    if unknown:
        ap.error(f"unknown case(s) {', '.join(unknown)}")
    repeat = args.repeat if args.repeat is not None else (1 if args.quick else 3)
    rows = ROWS[:1] if args.quick else ROWS
    cb_rows = set() if args.callback_rows == "none" else {int(v) - 1 for v in args.callback_rows.split(",") if v}

    started = time.perf_counter()
    info = machine()
    date = dt.datetime.now().astimezone().strftime("%Y-%m-%d %H:%M %Z")
    sim, sim_notes = ([], []) if args.no_simulation else simulation(keys, args.quick, args.budget)
    cont, cont_notes = ([], []) if args.no_continuation else continuation(rows, repeat, cb_rows)
    total = time.perf_counter() - started

    dirty = info.get("src_dirty")
    src = f"git {info.get('head', '?')}" + (f", with uncommitted changes in {dirty}" if dirty else ", clean src/")
    flags = " ".join(argv if argv is not None else sys.argv[1:])
    md = [
        "# fricobs beside its strongest peers: numbalsoda, CasADi CVODES, native AUTO-07p",
        "",
        f"* command: `make bench-peers`, then `.venv/bin/python bench/peers.py{' ' + flags if flags else ''}`",
        f"* date: {date}; total benchmark time {total:.0f} s",
        f"* machine: {info['cpu']}, {info['cores']} cores (shared with other work; load average at start "
        f"{', '.join(f'{x:.2f}' for x in info['load']) if info['load'] else '?'}); Python {info['python']}, "
        f"numpy {info['numpy']}, scipy {info['scipy']}, numba {info['numba']}; {versions()}",
        f"* fricobs {info['fricobs']} from `{info['fricobs_path']}` ({src})",
        "",
        "Ratios are peer time / fricobs time, measured side by side in this run (above 1: fricobs is faster). "
        "Machines differ by 2x; the ratios carry over, the absolute times do not.",
        "",
    ]
    if sim:
        md += ["## Simulation, at matched accuracy", "",
               "fricobs at the case's tolerances (`method: auto`, error coordinates); each peer at the loosest "
               "tolerance of its ladder (1e4 x to 1e-4 x the case's, down to rtol 1e-14, half decades) whose error "
               "against the reference is at most fricobs's at every check time (errors below the reference's "
               "uncertainty or the case's atol count as equal). Integration: fricobs `traj.wall_s`; numbalsoda the "
               "`lsoda`/`dop853` call from a numba-compiled loop; CasADi its `t_wall_total`. Whole call: fricobs "
               "`engine.simulate(cfg)` (every step stored, torques and modes on every row); numbalsoda the arrays "
               "set up and the call from Python, the states at the check times returned; CasADi `F(x0=...)` and the "
               "states as numpy. "
               "Best of >= 7 each.", "", *sim, ""]
        md += [f"* {n}" for n in sim_notes] + [""]
    if cont:
        md += ["## Continuation: the four Table 5.2 rows", "",
               "fricobs: `fricobs continue configs/table-5.2.yaml [--set ...] -o ... --json` as a process "
               "(continuation = its `wall_s`; whole = the command with its defaults: start-up, the branch, what "
               "else it does by default, below, and the HDF5 file). AUTO-07p natively compiled through bifpy "
               "(`transpile=True`, bench/auto_peer.py: NTST 128, NCOL 4, adaptive mesh, analytic Jacobian, "
               "EPSL = EPSU = EPSS = 1e-8): executables = the three AUTO executables' own time (equilibrium to "
               "the Hopf point, to the fold, past it); whole calls = the three `bifpy.auto` calls (tracing the "
               "model with sympy, gfortran, the runs, reading the results). AUTO is asked for the same stretch "
               f"of branch as fricobs went (r = 1.01, or where fricobs stopped). Medians of {repeat} alternating "
               "runs after one fricobs warm-up (its compiled-kernel cache).", "", *cont, ""]
        md += [f"* {n}" for n in cont_notes]
    text = "\n".join(md).rstrip() + "\n"
    print("\n" + text)
    if args.output:
        args.output.write_text(text)
        print(f"wrote {args.output}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
