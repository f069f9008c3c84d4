#!/usr/bin/env python
"""Sampled-data benchmark: the digital loop of docs/model.md ('The sampled-data loop') against a plain scipy script.

``.venv/bin/python bench/sampled.py`` runs the packaged default config (non-smooth friction,
symmetric Table 2.1 averages, L = 74, r = 1, x0 = [1, 0, 0], rtol 1e-10, atol 1e-12) for 20 s
with ``sampling: {rate: 1000}`` (zero-order-hold observer, no quantization, noise or delay), in two
friction treatments:

* ``switch``: the thesis's band model (4.50) with ``eta = 1e-9``;
* ``event``: exact stick/slip (``friction.treatment: event``).

fricobs: :func:`fricobs.engine.simulate`, time = ``traj.wall_s`` (integration only), best of
``--repeat`` runs after a warm-up call (compilation reported apart).

scipy: a hand-written script of the same discrete loop: at each sample the controller and observer
update of docs/model.md ('The sampled-data loop') in Python, then one ``solve_ivp`` call (RK45, rtol 1e-10, atol 1e-12)
per sample interval on a pure-Python right-hand side of the plant with the torque held; for the
event treatment, slip phases end at ``x2 = 0`` by a terminal event, after which the held torque
decides between stick (the plant stays until the next sample) and slip the other way. Time = the
whole loop, one run.

Both must give the same samples ``x1(t_k), x2(t_k), xh_k`` to ``--tol`` (default 1e-8, see
:data:`TOL_NOTE`). Prints a Markdown table; ``--output FILE`` also writes it.
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np
import scipy
from scipy.integrate import solve_ivp

import fricobs
from fricobs import config, engine

T_END, RATE, GOAL = 20.0, 1000.0, 100.0
TOL = 1e-8
TOL_NOTE = (
    "Both integrate the same plant equations with a Dormand-Prince 5(4) pair at rtol 1e-10, atol 1e-12, "
    "but with different step-size sequences (fricobs carries the step size across samples, scipy restarts "
    "every interval), so each interval's end state differs by the local error, ~1e-10 for states of order 1. "
    "The loop at L = 74 > L_c contracts, so these differences do not accumulate over the 20,000 intervals "
    "beyond a small multiple of one interval's; xh_k = z_k + L y_k multiplies a position difference by "
    "L = 74, giving ~1e-8 at worst. A tolerance of 1e-8 (rad, rad/s) is 8 orders below the motion, and a "
    "different stick/slip decision anywhere (the only way the two loops could part) would show as a "
    "difference of order 1e-3 or more."
)


def make_config(treatment: str):
    """The default config, 20 s, sampled at 1 kHz, with ``treatment`` (``switch`` or ``event``)."""
    over = {"simulation.t_end": T_END, "sampling": {"rate": RATE}}
    if treatment == "event":
        over.update({"friction.treatment": "event", "friction.eta": None})
    return config.override(config.load(None), over)


def scipy_loop(cfg, treatment: str) -> dict:
    """The sampled loop of docs/model.md ('The sampled-data loop') in plain Python + ``solve_ivp`` (RK45), one
    call per interval."""
    fr, ctl, obs, sim = cfg.friction, cfg.controller, cfg.observer, cfg.simulation
    J, n1, n2, L, r = cfg.plant.J, ctl.n1, ctl.n2, obs.L, cfg.compensation.r
    Fs, Fc, vs, b = fr.Fs, fr.Fc, fr.vs, fr.b
    assert fr.symmetric and fr.beta == 1.0  # the script writes exp(-|v|/vs) for one side
    eta = fr.eta if treatment == "switch" else 0.0
    bo = cfg.observer_b()
    b1, b4 = n1 / J, (L * J + bo + n2) / J
    h = 1.0 / cfg.sampling.rate
    n = int(round(sim.t_end * cfg.sampling.rate))
    a = math.exp(-b4 * h)
    rtol, atol = sim.rtol, sim.atol

    def sgn(v):
        return 1.0 if v > 0.0 else (-1.0 if v < 0.0 else 0.0)

    def g(v):
        return Fc + (Fs - Fc) * math.exp(-abs(v) / vs)

    def switch_rhs(t, x, u):
        x2 = x[1]
        if abs(x2) > eta:
            f = g(x2) * sgn(x2)
        elif abs(u) <= Fs:
            f = u
        else:
            f = Fs * sgn(u)
        return [x2, (u - b * x2 - f) / J]

    def slip_rhs(t, x, u, s):
        x2 = x[1]
        return [x2, (u - b * x2 - s * (Fc + (Fs - Fc) * math.exp(-s * x2 / vs))) / J]

    def crossing(t, x, u, s):
        return x[1]

    crossing.terminal = True

    x = np.array(sim.x0[:2], dtype=float)
    rows = np.empty((n + 1, 3))
    stats = {"solve_ivp": 0, "nfev": 0}
    z = sim.x0[2] - L * x[0]
    for k in range(n + 1):
        y = x[0]
        xh = z + L * y
        uc = -n1 * y - n2 * xh
        fc = g(xh) * sgn(xh) if xh != 0.0 else Fs * sgn(uc)  # rule (4.2)
        u = uc + r * fc
        rows[k] = x[0], x[1], xh
        if k == n:
            break
        if treatment == "switch":
            sol = solve_ivp(switch_rhs, (0.0, h), x, method="RK45", rtol=rtol, atol=atol, args=(u,))
            stats["solve_ivp"] += 1
            stats["nfev"] += sol.nfev
            x = sol.y[:, -1].copy()
        else:
            tau = 0.0
            while tau < h:
                if x[1] == 0.0:
                    if abs(u) <= Fs:
                        break  # stuck until the next sample
                    s = sgn(u)
                else:
                    s = sgn(x[1])
                crossing.direction = -s
                sol = solve_ivp(slip_rhs, (tau, h), x, method="RK45", rtol=rtol, atol=atol, args=(u, s),
                                events=crossing)
                stats["solve_ivp"] += 1
                stats["nfev"] += sol.nfev
                if sol.status == 1:  # x2 reached zero
                    tau = float(sol.t_events[0][0])
                    x = np.array([sol.y_events[0][0][0], 0.0])
                else:
                    x = sol.y[:, -1].copy()
                    tau = h
        z = a * z - (1.0 - a) * (b1 + b4 * L) * y / b4
    return {"x": rows, **stats}


def run_fricobs(cfg, repeat: int) -> tuple[float, float, np.ndarray, dict]:
    first = engine.simulate(cfg)  # warm-up (compile or load the cache)
    best = math.inf
    traj = first
    for _ in range(repeat):
        traj = engine.simulate(cfg)
        best = min(best, traj.wall_s)
    return best, first.compile_s, traj.samples["x"], traj.stats


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=3, help="fricobs runs to take the best of (default 3)")
    ap.add_argument("--tol", type=float, default=TOL, help=f"max sample difference allowed (default {TOL:g})")
    ap.add_argument("--output", type=Path, help="also write the Markdown report here")
    args = ap.parse_args(argv)

    rows, ok = [], True
    for treatment in ("switch", "event"):
        cfg = make_config(treatment)
        wall, compile_s, xs, stats = run_fricobs(cfg, args.repeat)
        t0 = time.perf_counter()
        ref = scipy_loop(cfg, treatment)
        scipy_s = time.perf_counter() - t0
        diff = np.max(np.abs(xs - ref["x"]), axis=0)
        same = bool(np.all(diff <= args.tol))
        ok &= same
        rows.append({"treatment": treatment, "wall": wall, "compile": compile_s, "scipy": scipy_s,
                     "steps": stats["steps"], "rhs": stats["rhs_evals"], "calls": ref["solve_ivp"],
                     "nfev": ref["nfev"], "diff": diff, "same": same, "final": xs[-1]})

    lines = [f"# fricobs sampled-data benchmark ({time.strftime('%Y-%m-%d %H:%M')})", "",
             f"Packaged default config (non-smooth, Table 2.1 averages, L = 74, r = 1, x0 = [1, 0, 0], rtol 1e-10, "
             f"atol 1e-12), `sampling: {{rate: {RATE:g}}}` (zoh observer), t_end = {T_END:g} s = "
             f"{int(T_END * RATE)} sample intervals. fricobs {fricobs.__version__}: `engine.simulate`, integration "
             f"wall time, best of {args.repeat} after a warm-up. scipy {scipy.__version__}: one `solve_ivp` (RK45, "
             "same tolerances) per interval (and per slip phase for the event treatment) on a pure-Python plant "
             "right-hand side with the torque held, the discrete controller/observer update of docs/model.md "
             "('The sampled-data loop') in Python. "
             f"Machine: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
             f"Python {platform.python_version()}.", "",
             "| treatment | fricobs [s] | compile [s] | steps | rhs evals | scipy loop [s] | solve_ivp calls | "
             "scipy rhs evals | speed-up | max diff x1, x2, xh | same samples |",
             "|---|---:|---:|---:|---:|---:|---:|---:|---:|---|---|"]
    for r in rows:
        d = ", ".join(f"{v:.1e}" for v in r["diff"])
        lines.append(f"| {r['treatment']} | {r['wall']:.4f} | {r['compile']:.2f} | {r['steps']} | {r['rhs']} | "
                     f"{r['scipy']:.2f} | {r['calls']} | {r['nfev']} | {r['scipy'] / r['wall']:.0f}x | {d} | "
                     f"{'yes' if r['same'] else '**NO**'} (tol {args.tol:g}) |")
    lines += ["", f"Tolerance: {TOL_NOTE}", "", "| goal | measured | verdict |", "|---|---:|---|"]
    for r in rows:
        ratio = r["scipy"] / r["wall"]
        lines.append(f"| {r['treatment']}: >= {GOAL:g}x the scipy loop | {ratio:.0f}x | "
                     f"{'met' if ratio >= GOAL else '**missed**'} |")
    lines.append(f"| same samples (both treatments) | {'yes' if ok else 'no'} | {'met' if ok else '**missed**'} |")
    text = "\n".join(lines) + "\n"
    sys.stdout.write(text)
    if args.output:
        args.output.write_text(text)
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
