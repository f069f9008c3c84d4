#!/usr/bin/env python
"""Start-up cost of a fricobs command: cold (empty numba compile cache) and warm.

The goal (issue 8): a cold command in under 10 s, a warm one in under 1 s.

``.venv/bin/python bench/cold_start.py`` runs, each in a fresh subprocess,

* ``fricobs simulate -o <tmp>/x.h5 --json`` (the packaged default config) with
  ``NUMBA_CACHE_DIR`` pointing at a new, empty temporary directory (cold);
* the same command again with the same directory, ``--repeats`` times (warm);
* ``fricobs critical-gain --json`` with the same (now filled) directory (warm);
* for reference, warm: the bare interpreter (``python -c pass``) and ``import fricobs.cli``,
  the floor every command pays before it does anything;

and reports each process's wall time, its user CPU time (``resource.getrusage(RUSAGE_CHILDREN)``
deltas: less sensitive than the wall time to other load on a shared machine) and the ``compile_s``
the JSON reports (the engine's warm-up call: compile, or load from the cache, of the integrator).

``--breakdown``: in another fresh cache, one subprocess times the imports and the first call of
each compiled kernel the default command needs, leaves first (``fricobs.model.kernels.rhs``,
the integrator through ``fricobs.engine._warm_up``,
``fricobs.engine.torques_along``), then the rest of the command (``experiment.run`` and the HDF5
write), to show where the cold time goes. A kernel compiled first is linked into its callers
from numba's in-memory copy, so each row is the compile time of that kernel alone.

Prints a Markdown table (goal, measured, verdict); ``--output FILE`` also writes it.
"""

from __future__ import annotations

import argparse
import datetime as dt
import json
import os
import platform
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

HERE = Path(__file__).resolve().parent
COLD_GOAL_S = 10.0
WARM_GOAL_S = 1.0


@dataclass
class Timed:
    """One subprocess: wall seconds, user and system CPU seconds, its JSON output (if any)."""

    wall_s: float
    user_s: float
    sys_s: float
    payload: dict | list | None
    returncode: int
    stderr: str = ""

    @property
    def compile_s(self) -> float | None:
        """The ``compile_s`` field of the command's JSON output; None when it reports none."""
        if isinstance(self.payload, dict) and isinstance(self.payload.get("compile_s"), int | float):
            return float(self.payload["compile_s"])
        return None


def fricobs_exe() -> str:
    """The ``fricobs`` console script beside this interpreter (the venv's), else the one on PATH."""
    beside = Path(sys.executable).parent / "fricobs"
    if beside.exists():
        return str(beside)
    found = shutil.which("fricobs")
    if found is None:
        raise SystemExit("cold_start: no fricobs executable beside the interpreter or on PATH")
    return found


def timed(cmd: list[str], cache_dir: Path, cwd: Path) -> Timed:
    """Run ``cmd`` with ``NUMBA_CACHE_DIR=cache_dir``; wall time and the child's CPU time from getrusage deltas."""
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache_dir))
    env.pop("NUMBA_DISABLE_JIT", None)
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, env=env, cwd=cwd, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    try:
        payload = json.loads(proc.stdout) if proc.stdout.strip() else None
    except json.JSONDecodeError:
        payload = None
    return Timed(wall, after.ru_utime - before.ru_utime, after.ru_stime - before.ru_stime, payload,
                 proc.returncode, proc.stderr.strip())


def _check(label: str, run: Timed) -> Timed:
    """Stop with the command's error output when it failed."""
    if run.returncode != 0:
        raise SystemExit(f"cold_start: {label} exited with {run.returncode}:\n{run.stderr[-2000:]}")
    return run


# ------------------------------------------------------------------ breakdown (runs in the child process)


def _breakdown_child(out_dir: Path) -> None:
    """Time imports and the first call of each kernel of the default ``simulate``; print JSON rows
    ``(label, wall seconds, user CPU seconds)``.

    Runs in a process whose ``NUMBA_CACHE_DIR`` is a fresh directory (set by the parent).
    """
    rows: list[tuple[str, float, float]] = []

    def step(label, fn):
        c0 = resource.getrusage(resource.RUSAGE_SELF).ru_utime
        t0 = time.perf_counter()
        value = fn()
        rows.append((label, time.perf_counter() - t0, resource.getrusage(resource.RUSAGE_SELF).ru_utime - c0))
        return value

    step("import fricobs.cli (typer, numpy, numba; the command's entry point)", lambda: __import__("fricobs.cli"))

    def lazy_imports():
        import numpy as np

        from fricobs import config, engine, experiment, params, results
        from fricobs.model import kernels
        return np, config, engine, experiment, params, results, kernels

    np, config, engine, experiment, params, results, kernels = step(
        "import engine, experiment, results (the simulate command's lazy imports)", lazy_imports)
    cfg = step("load and validate the packaged default config", lambda: config.load(None, []))
    method = engine.choose_method(cfg)
    p = params.from_config(cfg)
    from fricobs.model import assemble

    coords = assemble.coordinates(cfg, p)
    pk = params.frozen(p)
    model = kernels.loop_model(coords, pk[params.MODEL])
    y0 = np.array([1e-3, 1e-3, 1e-3])
    out = np.empty(3)
    step("first call of fricobs.model.kernels.rhs (the model's right-hand side)",
         lambda: kernels.rhs(0.0, y0, pk, model, 0.0, out))
    kernel = engine.integrator(method)
    # the default command's specialisation: no event functions, every accepted step as output (None, None)
    step(f"first call of the {method} integrator via engine._warm_up (the integrator minus the rows above)",
         lambda: engine._warm_up(kernel, pk, model, None, None if not cfg.simulation.output_dt else 0.0))
    ys = np.tile(y0, (4, 1))
    step("first call of fricobs.engine.torques_along (kernels.trajectory_torques)",
         lambda: engine.torques_along(np.zeros(4), ys, pk, model, np.zeros(4, np.int64)))
    run = step("experiment.run(default config), first call (anything else compiled on the way, and the run)",
               lambda: experiment.run(cfg))
    step("experiment.run(default config), second call (the run alone)", lambda: experiment.run(cfg))
    step("results.write_simulation (the HDF5 file)",
         lambda: results.write_simulation(out_dir / "breakdown.h5", run.trajectory, cfg, run.summary,
                                          "fricobs simulate (cold_start breakdown)"))
    print(json.dumps({"method": method, "rows": rows}))


def breakdown(tmp: Path) -> tuple[list[tuple[str, float, float]], Timed]:
    """Run :func:`_breakdown_child` in a subprocess with a fresh, empty numba cache."""
    cache = tmp / "cache-breakdown"
    cache.mkdir()
    run = _check("breakdown", timed([sys.executable, str(Path(__file__).resolve()), "--breakdown-child", str(tmp)],
                                    cache, tmp))
    return [(label, float(s), float(cpu)) for label, s, cpu in run.payload["rows"]], run


# ------------------------------------------------------------------ report


def fmt_s(s: float | None) -> str:
    """Seconds with three significant digits; "—" for None."""
    return "—" if s is None else f"{s:.3g} s"


def verdict(wall: float, user: float, goal: float) -> str:
    """"met" / "**missed**" on the wall time; a missed wall time whose CPU time is within the goal says so."""
    if wall < goal:
        return "met"
    if user < goal:
        return f"**missed** on wall time (user CPU {user:.3g} s < {goal:g} s: the machine's load)"
    return "**missed**"


def spread(runs: list[Timed], attr: str) -> str:
    """Median and range of ``attr`` over ``runs``."""
    vals = [getattr(r, attr) for r in runs]
    vals = [v for v in vals if v is not None]
    if not vals:
        return "—"
    med = statistics.median(vals)
    if len(vals) == 1:
        return fmt_s(med)
    return f"{med:.3g} s ({min(vals):.3g}-{max(vals):.3g})"


def render(cold: Timed, warm: list[Timed], gain: list[Timed], floor: dict[str, list[Timed]], load: tuple,
           bd: tuple | None, date: str, cmd: str) -> str:
    """The Markdown report: header, the goal table, the warm floor, and the breakdown if measured."""
    warm_wall = statistics.median(r.wall_s for r in warm)
    warm_user = statistics.median(r.user_s for r in warm)
    gain_wall = statistics.median(r.wall_s for r in gain)
    gain_user = statistics.median(r.user_s for r in gain)
    import numba
    import numpy

    import fricobs

    la = ", ".join(f"{x:.2f}" for x in load[0]) if load[0] else "?"
    lb = ", ".join(f"{x:.2f}" for x in load[1]) if load[1] else "?"
    out = [
        "# fricobs start-up cost",
        "",
        f"* command: `{cmd}`",
        f"* date: {date}; {os.cpu_count()} cores, load average {la} at start, {lb} at the end; Python "
        f"{platform.python_version()}, numpy {numpy.__version__}, numba {numba.__version__}, fricobs "
        f"{getattr(fricobs, '__version__', '?')}",
        "* wall = the subprocess from start to exit; user CPU = its user time (getrusage of children), which other "
        "load on the machine inflates less; compile_s = the `compile_s` of the command's JSON (the engine's "
        "warm-up call: compile, or load from the cache). Warm rows: median (min-max) of the repeats.",
        "",
        "| command | cache | goal | wall | user CPU | compile_s | verdict |",
        "|---|---|---|---|---|---|---|",
        f"| `fricobs simulate -o x.h5 --json` | cold (empty) | < {COLD_GOAL_S:g} s | {fmt_s(cold.wall_s)} | "
        f"{fmt_s(cold.user_s)} | {fmt_s(cold.compile_s)} | {verdict(cold.wall_s, cold.user_s, COLD_GOAL_S)} |",
        f"| `fricobs simulate -o x.h5 --json`, x{len(warm)} | warm | < {WARM_GOAL_S:g} s | {spread(warm, 'wall_s')} | "
        f"{spread(warm, 'user_s')} | {spread(warm, 'compile_s')} | {verdict(warm_wall, warm_user, WARM_GOAL_S)} |",
        f"| `fricobs critical-gain --json`, x{len(gain)} | warm | < {WARM_GOAL_S:g} s | {spread(gain, 'wall_s')} | "
        f"{spread(gain, 'user_s')} | {spread(gain, 'compile_s')} | {verdict(gain_wall, gain_user, WARM_GOAL_S)} |",
    ]
    for label, runs in floor.items():
        out.append(f"| {label}, x{len(runs)} | warm | — | {spread(runs, 'wall_s')} | {spread(runs, 'user_s')} "
                   "| — | (the floor of every command) |")
    if bd is not None:
        rows, run = bd
        total = sum(s for _, s, _ in rows)
        out += [
            "",
            "## Where the cold time goes",
            "",
            f"One process in a fresh, empty cache; first calls in this order (wall {fmt_s(run.wall_s)}, user CPU "
            f"{fmt_s(run.user_s)}; the rows sum to {fmt_s(total)}, the rest is the interpreter's start and exit).",
            "",
            "| step | wall s | user CPU s | share of the process's user CPU |",
            "|---|---|---|---|",
        ]
        out += [f"| {label} | {s:.3g} | {cpu:.3g} | {cpu / run.user_s * 100:.0f}% |" for label, s, cpu in rows]
    return "\n".join(out) + "\n"


def main(argv=None) -> int:
    """Measure the cold and warm start-up of ``fricobs simulate`` (and ``critical-gain``) and print the table."""
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeats", type=int, default=3, help="warm repeats of each command (default 3)")
    ap.add_argument("--breakdown", action="store_true",
                    help="also time the imports and each compiled kernel's first call in a fresh cache")
    ap.add_argument("--output", default=None, help="markdown file to write (default: print only)")
    ap.add_argument("--breakdown-child", default=None, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.breakdown_child is not None:
        _breakdown_child(Path(args.breakdown_child))
        return 0
    if args.repeats < 1:
        ap.error("--repeats must be at least 1")

    exe = fricobs_exe()
    date = dt.datetime.now().astimezone().strftime("%Y-%m-%d %H:%M %Z")
    load0 = os.getloadavg() if hasattr(os, "getloadavg") else None
    print(f"fricobs cold start {date}; {exe}; load average {load0}", flush=True)
    with tempfile.TemporaryDirectory(prefix="fricobs-cold-") as tmp_name:
        tmp = Path(tmp_name)
        cache = tmp / "cache"
        cache.mkdir()

        def simulate(i):
            return [exe, "simulate", "-o", str(tmp / f"x{i}.h5"), "--json"]

        cold = _check("cold simulate", timed(simulate(0), cache, tmp))
        print(f"  cold simulate: wall {cold.wall_s:.2f} s, user {cold.user_s:.2f} s, compile_s {cold.compile_s}",
              flush=True)
        warm = []
        for i in range(args.repeats):
            warm.append(_check("warm simulate", timed(simulate(i + 1), cache, tmp)))
            print(f"  warm simulate: wall {warm[-1].wall_s:.2f} s, user {warm[-1].user_s:.2f} s, "
                  f"compile_s {warm[-1].compile_s}", flush=True)
        gain = []
        for _ in range(args.repeats):
            gain.append(_check("warm critical-gain", timed([exe, "critical-gain", "--json"], cache, tmp)))
            print(f"  warm critical-gain: wall {gain[-1].wall_s:.2f} s, user {gain[-1].user_s:.2f} s", flush=True)
        floor = {"`python -c pass`": [], "`python -c 'import fricobs.cli'`": []}
        for _ in range(args.repeats):
            floor["`python -c pass`"].append(_check("python", timed([sys.executable, "-c", "pass"], cache, tmp)))
            floor["`python -c 'import fricobs.cli'`"].append(
                _check("import", timed([sys.executable, "-c", "import fricobs.cli"], cache, tmp)))
        bd = None
        if args.breakdown:
            bd = breakdown(tmp)
            for label, s, cpu in bd[0]:
                print(f"  {s:7.3f} s wall {cpu:7.3f} s user  {label}", flush=True)
    load1 = os.getloadavg() if hasattr(os, "getloadavg") else None
    cmd = ".venv/bin/python bench/cold_start.py" + (" --breakdown" if args.breakdown else "") + (
        f" --repeats {args.repeats}" if args.repeats != 3 else "")
    md = render(cold, warm, gain, floor, (load0, load1), bd, date, cmd)
    print("\n" + md, end="", flush=True)
    if args.output:
        Path(args.output).write_text(md)
        print(f"wrote {args.output}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
