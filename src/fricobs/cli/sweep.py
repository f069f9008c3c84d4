"""``fricobs sweep``: parse, call the sweep runner, print (no numerics here)."""

from __future__ import annotations

from collections import Counter
from pathlib import Path
from typing import Annotated, Optional

import typer

from .. import api, report
from .options import ConfigArg, JsonOpt, SetOpt, app, command, command_line, ignore_further_signals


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
    from ..sweep import runner

    def notify(msg):
        report.err.print(msg, markup=False, soft_wrap=True)

    try:
        with report.sweep_progress_bar(enabled=not json_out and not dry_run) as progress:
            res = api.sweep(cfg, set_ or [], axes=axis or [], zip=zip_, tail=tail, output=output, workers=workers,
                            scheduler=scheduler, resume=resume, fresh=fresh, junit=junit, dry_run=dry_run,
                            progress=progress, notify=notify, command=command_line())
    except runner.Interrupted as exc:
        ignore_further_signals()
        if json_out:
            report.print_json({**exc.outcome.as_json(), "interrupted": True})
        report.print_errors([str(exc)])
        raise typer.Exit(exc.exit_code) from None
    if dry_run:
        return _dry_run(res, json_out)
    if json_out:
        report.print_json(res.to_dict())
    else:
        report.sweep_summary(res.data, Counter(res.table.data["classification"]))
        if res.spec.expect:
            broken = sum(1 for o in res.checked if o.violated)
            report.err.print(f"expectations: {len(res.checked)} rules checked, {broken} violated", markup=False)
    if res.exit_code:
        report.print_errors(res.problems)
        raise typer.Exit(res.exit_code)


def _dry_run(plan: api.SweepPlan, json_out: bool):
    if json_out:
        report.print_json(plan.to_dict())
        return
    spec = plan.spec
    sizes = " x ".join(f"{a.key} ({len(a.values)})" for a in spec.axes) or "no axes"
    how = "zipped" if spec.zip else "product"
    report.out.print(f"{plan.points} points: {sizes} [{how}] x {plan.initial_conditions} initial states -> "
                     f"{plan.output}", markup=False, soft_wrap=True)
    for p in plan.data["first"]:
        text = ", ".join(f"{k}={v!r}" for k, v in p.items() if k != "index")
        report.out.print(f"  {p['index']}: {text}", markup=False, soft_wrap=True)
    if plan.points > api.DRY_RUN_SHOWN:
        report.out.print(f"  ... and {plan.points - api.DRY_RUN_SHOWN} more", markup=False)
