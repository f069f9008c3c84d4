#!/usr/bin/env python
"""The further-research loops (issue 19) against a plain ``scipy.integrate.solve_ivp`` script, side by side.

Two cases, each a fricobs config and the same model hand-written for ``solve_ivp`` in plain Python (scalar
``math`` on floats, a list returned, as a scipy user writes it), with the algorithm fricobs picks:

* ``lugre``: Table 2.1's average curve as LuGre friction (sigma0 = 1e4, sigma1 = 0), the static
  compensation (4.2), reduced observer L = 74, r = 1.05 (the limit cycle), states [x1, x2, z, xh];
  fricobs ``method: auto`` = radau5, scipy ``Radau`` with the analytic Jacobian;
* ``full``: the switch model (eta = 1e-9) with the full-order observer l1 = 148, l2 = 10952 and r = 1.05
  (its limit cycle, 200 s), states [x1, x2, xh1, xh]; fricobs ``auto`` = dop853, scipy ``DOP853``.

Both at rtol 1e-10, atol 1e-12 (the LuGre case over 20 s). Time: fricobs ``wall_s`` (the integration, as
bench/run.py), best of 3 after a warm-up, and the whole ``fricobs simulate`` command as a user types it; scipy: the
``solve_ivp`` call, best of 2, and the whole script as a process. Accuracy: each final state against a
reference at rtol 1e-13 (fricobs, the other integrator family: dop853 for the LuGre case, radau5 for the
full-order one). ``python bench/further.py [--output bench/RESULTS-further.md]``.
"""

from __future__ import annotations

import argparse
import math
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

sys.path.insert(0, str(Path(__file__).resolve().parent))

from further_problem import ATOL, FC, FS, N1, N2, RTOL, T_ENDS, VS, B, J, L, problem  # noqa: E402

from fricobs import config, engine  # noqa: E402

CASES = {
    "lugre": {
        "title": "LuGre plant (sigma0 = 1e4), static compensation (4.2), reduced observer, r = 1.05",
        "yaml": f"""plant: {{J: {J}}}
friction: {{model: lugre, sigma0: 1.0e4, sigma1: 0.0, Fs: {FS}, Fc: {FC}, vs: {VS}, b: {B}}}
controller: {{n1: {N1}, n2: {N2}}}
observer: {{L: {L}}}
compensation: {{r: 1.05}}
simulation: {{t_end: {T_ENDS["lugre"]}, x0: [1.0, 0.0, 0.0, 0.0], rtol: {RTOL}, atol: {ATOL}}}
""",
        "scipy": "Radau", "reference": "dop853",
    },
    "full": {
        "title": "switch model (eta = 1e-9), full-order observer l1 = 148, l2 = 10952, r = 1.05 (200 s)",
        "yaml": f"""plant: {{J: {J}}}
friction: {{model: nonsmooth, treatment: switch, eta: 1.0e-9, Fs: {FS}, Fc: {FC}, vs: {VS}, b: {B}}}
controller: {{n1: {N1}, n2: {N2}}}
observer: {{kind: full, l1: 148, l2: 10952}}
compensation: {{r: 1.05}}
simulation: {{t_end: {T_ENDS["full"]}, x0: [1.0, 0.0, 0.0, 0.0], rtol: {RTOL}, atol: {ATOL}}}
""",
        "scipy": "DOP853", "reference": "radau5",
    },
}

SCRIPT = '''
import math, sys
from scipy.integrate import solve_ivp
sys.path.insert(0, {here!r})
from further_problem import problem
fun, jac = problem({key!r})
sol = solve_ivp(fun, (0.0, {t_end}), {x0}, method={method!r}, rtol={rtol}, atol={atol},
                **({{"jac": jac}} if {method!r} == "Radau" else {{}}))
print(sol.y[:, -1].tolist())
'''


def run_fricobs(key: str, method: str | None = None, rtol=RTOL, atol=ATOL, repeats: int = 3):
    over = {} if method is None else {"simulation.method": method, "simulation.rtol": rtol, "simulation.atol": atol}
    cfg = config.loads(CASES[key]["yaml"], f"{key}.yaml", [f"{k}={v}" for k, v in over.items()])
    engine.simulate(cfg, detail=False)  # warm-up (compilation)
    best, tr = math.inf, None
    for _ in range(repeats):
        tr = engine.simulate(cfg, detail=False)
        best = min(best, tr.wall_s)
    return best, tr


def run_scipy(key: str, repeats: int = 2, method: str | None = None):
    fun, jac = problem(key)
    x0 = [1.0, 0.0, 0.0, 0.0]
    method = method or CASES[key]["scipy"]
    best, sol = math.inf, None
    for _ in range(repeats):
        t0 = time.perf_counter()
        sol = solve_ivp(fun, (0.0, T_ENDS[key]), x0, method=method, rtol=RTOL, atol=ATOL,
                        **({"jac": jac} if jac is not None and method == "Radau" else {}))
        best = min(best, time.perf_counter() - t0)
    return best, sol


def commands(key: str) -> tuple[float, float]:
    """The whole ``fricobs simulate CFG`` and the whole scipy script, each as a process, seconds (warm caches)."""
    here = str(Path(__file__).resolve().parent)
    with tempfile.TemporaryDirectory() as d:
        cfg = Path(d) / f"{key}.yaml"
        cfg.write_text(CASES[key]["yaml"])
        cmd = [sys.executable, "-m", "fricobs", "simulate", str(cfg), "-o", str(Path(d) / "out.h5")]
        subprocess.run(cmd, check=True, capture_output=True)  # warm the compile cache
        t0 = time.perf_counter()
        subprocess.run(cmd, check=True, capture_output=True)
        t_fr = time.perf_counter() - t0
        script = Path(d) / "user_script.py"
        script.write_text(SCRIPT.format(here=here, key=key, t_end=T_ENDS[key], x0=[1.0, 0.0, 0.0, 0.0],
                                        method=CASES[key]["scipy"], rtol=RTOL, atol=ATOL))
        t0 = time.perf_counter()
        subprocess.run([sys.executable, str(script)], check=True, capture_output=True)
        t_sp = time.perf_counter() - t0
    return t_fr, t_sp


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--output", type=Path, help="write the Markdown table here")
    args = ap.parse_args(argv)
    lines = ["# The further-research loops against a plain solve_ivp script", "",
             f"`python bench/further.py`, {time.strftime('%Y-%m-%d')}, rtol {RTOL:g}, atol {ATOL:g}. "
             "fricobs: integration time (`wall_s`), best of 3 after a warm-up; scipy: the `solve_ivp` call, best "
             "of 2. Errors: max |x(t_end) - x_ref(t_end)| against a reference at rtol 1e-13 with the other "
             "integrator family. Commands: the whole `fricobs simulate CFG` and the whole scipy script, each a "
             "process (warm compile cache).", "",
             "| case | fricobs method | fricobs [s] | scipy method | scipy [s] | ratio | fricobs error | "
             "scipy error | steps (fricobs / scipy) | command: fricobs simulate [s] | scipy script [s] | ratio |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    ok = True
    extra = []
    for key, case in CASES.items():
        t_fr, tr = run_fricobs(key)
        _, ref = run_fricobs(key, method=case["reference"], rtol=1e-13, atol=1e-15, repeats=1)
        t_sp, sol = run_scipy(key)
        x_ref = ref.x[-1]
        err_fr = float(np.max(np.abs(tr.x[-1] - x_ref)))
        err_sp = float(np.max(np.abs(sol.y[:, -1] - x_ref)))
        c_fr, c_sp = commands(key)
        ratio = t_sp / t_fr
        if case["scipy"] != "Radau":  # non-stiff: also a scipy user's default method, as bench/run.py compares
            t_rk, sol_rk = run_scipy(key, repeats=1, method="RK45")
            err_rk = float(np.max(np.abs(sol_rk.y[:, -1] - x_ref)))
            extra.append(f"* {key}: scipy RK45 (the default) {t_rk:.4g} s, {sol_rk.t.size - 1} steps, error "
                         f"{err_rk:.2g}: {t_rk / t_fr:.0f}x fricobs")
        ok &= ratio >= 100.0 and err_fr <= 10.0 * max(err_sp, 1e-13)
        lines.append(f"| {case['title']} | {tr.method} | {t_fr:.4g} | {case['scipy']} | {t_sp:.4g} | {ratio:.0f}x | "
                     f"{err_fr:.2g} | {err_sp:.2g} | {int(tr.stats['steps'])} / {sol.t.size - 1} | {c_fr:.3g} | "
                     f"{c_sp:.3g} | {c_sp / c_fr:.1f}x |")
        print(lines[-1], flush=True)
    lines += ["", *extra, "", "Goal (issue 19): each at least 100x the plain script of the same algorithm at equal "
              "accuracy: " + ("met." if ok else "NOT met (see the table).")]
    text = "\n".join(lines) + "\n"
    if args.output:
        args.output.write_text(text)
    print(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
