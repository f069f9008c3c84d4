"""``fricobs sweep``: parse, call the sweep runner, print (no numerics here)."""

from __future__ import annotations

import contextlib
import signal
import sys
from collections import Counter
from pathlib import Path
from typing import Annotated, Optional

import typer

from .. import report
from .._files import check_output
from ..errors import UserError
from .options import ConfigArg, JsonOpt, SetOpt, app, command, ignore_further_signals

DRY_RUN_SHOWN = 5


@contextlib.contextmanager
def _sigterm_as_interrupt():
    """SIGTERM stops a sweep like Ctrl-C: the journal stays intact, exit 130."""

    def handler(signum, frame):
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


@app.command()
@command
def sweep(
    cfg: ConfigArg = None,
    output: Annotated[Optional[Path], typer.Option("-o", "--output", help="HDF5 result (default results/<config "
                                                   "name>-sweep.h5); OUT.csv and OUT.md are written beside it.",
                                                   show_default=False)] = None,
    set_: SetOpt = None,
    axis: Annotated[Optional[list[str]], typer.Option("--axis", help="Sweep axis KEY=VALUES: a,b,c | start:stop:num "
                                                      "| range(a,b,step) | linspace(a,b,n) | geomspace(a,b,n) "
                                                      "| logspace(a,b,n); repeatable; replaces the same key of the "
                                                      "sweep: section.",
                                                      show_default=False)] = None,
    zip_: Annotated[bool, typer.Option("--zip", help="Pair the axes instead of their Cartesian product.")] = False,
    tail: Annotated[Optional[float], typer.Option("--tail", help="Seconds at the end for the steady-state metrics "
                                                  "(default: sweep.tail, else the second half).",
                                                  show_default=False)] = None,
    workers: Annotated[Optional[int], typer.Option("--workers", "-j", help="Worker processes (default: all cores; "
                                                   "1 runs in-process).", show_default=False)] = None,
    scheduler: Annotated[Optional[str], typer.Option("--scheduler", help="Run on Dask: tcp://HOST:PORT, or 'local' "
                                                     "for a LocalCluster of --workers processes.",
                                                     show_default=False)] = None,
    resume: Annotated[bool, typer.Option("--resume", help="Finish an interrupted sweep from its journal (same spec "
                                         "and base config).")] = False,
    fresh: Annotated[bool, typer.Option("--fresh", help="Discard an unfinished sweep's journal and start over.")
                     ] = False,
    dry_run: Annotated[bool, typer.Option("--dry-run", help="Validate, print the number of points and the first "
                                          "few, run nothing.")] = False,
    junit: Annotated[Optional[Path], typer.Option("--junit", help="Also write a JUnit XML report: one test case per "
                                                  "sweep.expect rule and one for failed points.",
                                                  show_default=False)] = None,
    json_out: JsonOpt = False,
):
    """Run a family of experiments (a sweep: section and/or --axis); write HDF5, CSV and a Markdown summary;
    check the section's expectations (exit 4 when one is violated)."""
    from .. import config as config_mod
    from ..sweep import expect, runner
    from ..sweep import junit as junit_mod
    from ..sweep import spec as spec_mod

    if resume and fresh:
        raise UserError("--resume and --fresh exclude each other")
    base, sections = config_mod.load_with_sections(cfg, set_ or [], ("sweep",))
    extra = [spec_mod.parse_axis_option(a) for a in axis or []]
    spec = spec_mod.parse(sections["sweep"], base, extra, zip_=True if zip_ else None, tail=tail)
    spec_mod.validate(base, spec)
    out_path = output or Path("results") / f"{base.name}-sweep.h5"
    if out_path.suffix not in (".h5", ".hdf5"):
        raise UserError(f"-o {out_path}: expected an .h5 file name")
    if junit is not None:
        check_output(junit, (".xml",), inputs=(cfg, out_path), what="--junit")
    if dry_run:
        return _dry_run(base, spec, out_path, json_out)
    command_line = "fricobs " + " ".join(sys.argv[1:])
    csv_path, md_path = out_path.with_suffix(".csv"), out_path.with_suffix(".md")
    checked = []  # the expectations' outcomes, one per rule

    def consolidate(table):
        from .. import results

        checked[:] = expect.check(spec.expect, table.data, table.axes, len(table.states))
        results.write_sweep(out_path, base, table.columns, table.arrays(), table.wall_s, table.file_attrs(spec, base),
                            command_line)
        table.write_csv(csv_path)
        table.write_markdown(md_path, f"fricobs sweep: {out_path.name} ({base.name}, {len(table)} points)",
                             checked if spec.expect else None)
        if junit is not None:
            failed = [(table.data["index"][i], table.data["message"][i]) for i, s in enumerate(table.data["status"])
                      if s == "failed"]
            cases = junit_mod.expectation_cases(checked, f"fricobs.sweep.{base.name}", failed)
            junit_mod.write(junit, f"fricobs sweep {out_path.name}", cases, sum(table.wall_s))

    def notify(msg):
        report.err.print(msg, markup=False, soft_wrap=True)

    try:
        with _sigterm_as_interrupt(), report.sweep_progress_bar(enabled=not json_out) as progress:
            outcome = runner.run(base, spec, out_path, workers=workers, scheduler=scheduler, resume=resume,
                                 fresh=fresh, progress=progress, notify=notify, consolidate=consolidate)
    except runner.Interrupted as exc:
        ignore_further_signals()
        if json_out:
            report.print_json({**exc.outcome.as_json(), "interrupted": True})
        report.print_errors([str(exc)])
        raise typer.Exit(exc.exit_code) from None
    payload = {**outcome.as_json(), "csv": str(csv_path), "markdown": str(md_path)}
    if spec.expect:
        payload["expectations"] = expect.summary(checked)
    if junit is not None:
        payload["junit"] = str(junit)
    if json_out:
        report.print_json(payload)
    else:
        report.sweep_summary(payload, Counter(outcome.table.data["classification"]))
        if spec.expect:
            broken = sum(1 for o in checked if o.violated)
            report.err.print(f"expectations: {len(checked)} rules checked, {broken} violated", markup=False)
    violations = expect.messages(checked)
    if outcome.failed:
        report.print_errors([f"{outcome.failed} of {outcome.points} points failed (see {md_path})"] + violations)
        raise typer.Exit(3)
    if violations:
        broken = [o.rule.label for o in checked if o.violated]
        report.print_errors(violations + [f"{len(broken)} of {len(checked)} expectations violated "
                                          f"({', '.join(broken)}; see {md_path})"])
        raise typer.Exit(4)


def _dry_run(base, spec, out_path: Path, json_out: bool):
    points = spec.points(base)
    first = [{"index": i, **p} for i, p in enumerate(points[:DRY_RUN_SHOWN])]
    if json_out:
        report.print_json({"output": str(out_path), "points": len(points), "axes": spec.keys,
                           "initial_conditions": len(spec.ics(base)), "first": first})
        return
    sizes = " x ".join(f"{a.key} ({len(a.values)})" for a in spec.axes) or "no axes"
    how = "zipped" if spec.zip else "product"
    report.out.print(f"{len(points)} points: {sizes} [{how}] x {len(spec.ics(base))} initial states -> {out_path}",
                     markup=False, soft_wrap=True)
    for p in first:
        text = ", ".join(f"{k}={v!r}" for k, v in p.items() if k != "index")
        report.out.print(f"  {p['index']}: {text}", markup=False, soft_wrap=True)
    if len(points) > DRY_RUN_SHOWN:
        report.out.print(f"  ... and {len(points) - DRY_RUN_SHOWN} more", markup=False)
