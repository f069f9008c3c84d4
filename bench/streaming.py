#!/usr/bin/env python
"""Peak memory of long event-treatment runs that keep every step (issue 21): streamed against in memory.

``.venv/bin/python bench/streaming.py [--t-end 1e5] [--memory-t-end 2e4] [--reference TREE] [--output FILE]``

The config: the packaged default with ``friction.treatment: event``, ``r = 1.05``, ``L = 73.5`` (a limit
cycle of figure 5.9's kind, about 226 rows a second), every accepted step kept (no ``output_dt``;
``simulation.max_output_mb=4000``, as 1e5 s of it is 1.8 GB of rows). Each
measurement is a child process; its peak RSS is the ``ru_maxrss`` that ``os.wait4`` reports for it (this
script imports nothing large, so its children start small: Linux carries a parent's size at the fork into
the child's peak). Cases:

* ``simulate`` (``fricobs simulate -o FILE --json``): the trajectory streamed into the file chunk by chunk,
  the classification's window (the run's second half, the command's default) kept in memory;
* ``api, 100 s window``: ``experiment.run(cfg, tail=100, sink=SimulationWriter(...))``: memory = one chunk
  plus a window of 100 s, whatever the length;
* ``in memory``: ``experiment.run(cfg)`` then ``results.write_simulation``: the whole trajectory held, as
  every event-treatment run was before it was streamed (at ``--memory-t-end``);
* with ``--reference TREE``: ``fricobs simulate`` of another source tree (``PYTHONPATH=TREE/src``, e.g. a
  ``git worktree`` of the commit before the streaming) at ``--memory-t-end``.

Sampled-data runs (``--only sampled``; both by default): the packaged default at ``sampling.rate: 20000``
with r = 1.05, L = 73.5 (every step kept: about 26 000 rows and 20 000 samples a second), streamed by
``fricobs simulate`` and by the API with a 1 s window at ``--sampled-t-end`` (default 500 s: 13 million
rows and 10 million samples, 1.7 GB of columns), held in memory and by the reference tree's simulate at
``--sampled-memory-t-end`` (default 100 s).

Prints a Markdown table (peak RSS, rows, file size, wall time of the process); ``--output`` also writes it.
Long: about a minute for each 1e5 s run (most of it compressing 22 million rows), 3 minutes in all, and
about as long for the sampled runs; bench/RESULTS-streaming.md holds a measurement.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from datetime import datetime
from pathlib import Path

SETS = ["friction.treatment=event", "friction.eta=null", "compensation.r=1.05", "observer.L=73.5",
        "simulation.max_output_mb=4000"]  # 1e5 s of every step: 22 million rows, 1.8 GB uncompressed

SAMPLED_SETS = ["sampling.rate=20000", "compensation.r=1.05", "observer.L=73.5", "simulation.max_output_mb=8000",
                "simulation.max_steps=100000000"]  # 500 s: 13 million steps

API = """
import json, sys
from fricobs import config, experiment, results
cfg = config.load(None, [*sys.argv[3:]])
if sys.argv[2] == "memory":
    run = experiment.run(cfg)
    results.write_simulation(sys.argv[1], run.trajectory, cfg, run.summary, "bench")
    rows = len(run.trajectory.t)
else:
    with results.SimulationWriter(sys.argv[1], cfg, "bench") as sink:
        run = experiment.run(cfg, tail=float(sys.argv[2]), sink=sink)
        sink.finish(run.trajectory, run.summary)
    rows = sink.rows
print(json.dumps({"rows": rows, "kept": len(run.trajectory.t), "classification": run.steady.classification,
                  "samples": 0 if run.trajectory.samples is None else int(run.trajectory.stats["samples"])}))
"""


def measure(argv: list[str], env: dict | None = None) -> tuple[float, float, str]:
    """``(peak RSS in MB, wall seconds, stdout)`` of one child process."""
    with tempfile.TemporaryFile("w+") as out, tempfile.TemporaryFile("w+") as err:
        t0 = time.perf_counter()
        proc = subprocess.Popen(argv, stdout=out, stderr=err, text=True, env=env)
        _, status, usage = os.wait4(proc.pid, 0)  # reaps the child, with its own resource usage
        wall = time.perf_counter() - t0
        proc.returncode = code = os.waitstatus_to_exitcode(status)
        out.seek(0)
        err.seek(0)
        if code != 0:
            raise SystemExit(f"{argv[:4]}... failed (exit {code}): {err.read().strip()[-500:]}")
        return usage.ru_maxrss / 1024, wall, out.read()


def simulate(out: Path, t_end: float, env=None, sets=SETS):
    args = [sys.executable, "-m", "fricobs", "simulate", "-o", str(out), "--json"]
    for s in [*sets, f"simulation.t_end={t_end:g}"]:
        args += ["--set", s]
    peak, wall, stdout = measure(args, env)
    payload = json.loads(stdout)
    return peak, wall, payload["steps"] + 1, payload["classification"]  # every step a row, and t = 0


def api(out: Path, t_end: float, tail: str, sets=SETS):
    peak, wall, stdout = measure([sys.executable, "-c", API, str(out), tail, *sets, f"simulation.t_end={t_end:g}"])
    payload = json.loads(stdout)
    return peak, wall, payload["rows"], payload["classification"]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--t-end", type=float, default=1e5, help="length of the streamed runs, s (default 1e5)")
    ap.add_argument("--memory-t-end", type=float, default=2e4, help="length of the in-memory runs, s (default 2e4)")
    ap.add_argument("--reference", type=Path, help="a source tree whose fricobs simulate is measured too")
    ap.add_argument("--output", type=Path, help="also write the Markdown report here")
    ap.add_argument("--only", choices=("event", "sampled"), help="measure the event-treatment or the sampled runs only")
    ap.add_argument("--sampled-t-end", type=float, default=500.0, help="length of the streamed sampled runs, s")
    ap.add_argument("--sampled-memory-t-end", type=float, default=100.0,
                    help="length of the in-memory sampled runs, s")
    opts = ap.parse_args()
    if os.wait4 is None or sys.platform != "linux":
        raise SystemExit("needs Linux (ru_maxrss in kB of a reaped child)")
    # the compiled kernels loaded (or compiled) once before, so that no measurement includes a compile
    ref_env = None if opts.reference is None else {**os.environ, "PYTHONPATH": str(opts.reference.resolve() / "src")}
    with tempfile.TemporaryDirectory() as tmp:
        api(Path(tmp) / "warm.h5", 5.0, "1")
        api(Path(tmp) / "warm-sampled.h5", 0.5, "0.1", SAMPLED_SETS)
        if ref_env is not None:
            simulate(Path(tmp) / "warm-reference.h5", 5.0, ref_env)
            simulate(Path(tmp) / "warm-reference-sampled.h5", 0.5, ref_env, SAMPLED_SETS)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)

        def record(case: str, t_end: float, result, path: Path):
            peak, wall, n, kind = result
            size = path.stat().st_size / 1e6
            rows.append((case, t_end, n, size, peak, wall, kind))
            print(f"{case:38s} t_end={t_end:g} rows={n} file={size:.1f} MB peak={peak:.0f} MB wall={wall:.1f} s",
                  flush=True)
            path.unlink()

        if opts.only != "sampled":
            for t_end in sorted({opts.memory_t_end, opts.t_end}):
                p = folder / "cli.h5"
                record("fricobs simulate (streamed)", t_end, simulate(p, t_end), p)
            p = folder / "api.h5"
            record("api, 100 s window (streamed)", opts.t_end, api(p, opts.t_end, "100"), p)
            p = folder / "memory.h5"
            record("api, in memory", opts.memory_t_end, api(p, opts.memory_t_end, "memory"), p)
            if ref_env is not None:
                p = folder / "reference.h5"
                record("reference tree: fricobs simulate", opts.memory_t_end,
                       simulate(p, opts.memory_t_end, ref_env), p)
        if opts.only != "event":  # sampled-data runs: rows and samples streamed
            long, short = opts.sampled_t_end, opts.sampled_memory_t_end
            for t_end in sorted({short, long}):
                p = folder / "cli-sampled.h5"
                record("sampled: fricobs simulate (streamed)", t_end, simulate(p, t_end, sets=SAMPLED_SETS), p)
            p = folder / "api-sampled.h5"
            record("sampled: api, 1 s window (streamed)", long, api(p, long, "1", SAMPLED_SETS), p)
            p = folder / "memory-sampled.h5"
            record("sampled: api, in memory", short, api(p, short, "memory", SAMPLED_SETS), p)
            if ref_env is not None:
                p = folder / "reference-sampled.h5"
                record("sampled: reference tree: fricobs simulate", short,
                       simulate(p, short, ref_env, SAMPLED_SETS), p)
    stamp = datetime.now().strftime("%Y-%m-%d %H:%M")
    lines = [f"# fricobs streaming benchmark ({stamp})", "",
             "The packaged default config with `friction.treatment: event`, r = 1.05, L = 73.5 (a limit cycle), "
             "every accepted step kept; `sampled:` cases: `sampling.rate: 20000` (switch model), with "
             "t_end x 20000 + 1 samples beside the rows. Peak RSS of each child process (`os.wait4`), after a "
             "warm-up process "
             f"(no compile measured). Machine: {platform.machine()}, {os.cpu_count()} cores, Python "
             f"{platform.python_version()}.", "",
             "| case | t_end [s] | rows | file [MB] | peak RSS [MB] | wall [s] | classification |",
             "|---|---:|---:|---:|---:|---:|---|"]
    lines += [f"| {c} | {t:g} | {n} | {s:.1f} | {m:.0f} | {w:.1f} | {k} |" for c, t, n, s, m, w, k in rows]
    text = "\n".join(lines) + "\n"
    print()
    print(text)
    if opts.output:
        opts.output.write_text(text)


if __name__ == "__main__":
    main()
