"""``fricobs reproduce`` (one thesis chapter) and ``fricobs report`` (all chapters in one page)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from .. import api
from .. import report as out_report
from ..errors import RunError
from .options import JsonOpt, app, command

OutDir = Annotated[Path, typer.Option("--out", help="Results folder (chapters go to OUT/chapterN/).")]


def _fail_on_unexplained(message: str | None, payload: dict, json_out: bool) -> None:
    """Exit 1 with one message naming the rows when a row is unexplained or an error (``message``); with
    ``--json`` the payload (counts and all) is printed first, with the message under ``error``."""
    if message is None:
        if json_out:
            out_report.print_json(payload)
        return
    if not json_out:
        raise RunError(message)
    out_report.print_json({**payload, "error": {"kind": "run", "message": message, "field": None}})
    out_report.print_errors([message])
    raise typer.Exit(RunError.exit_code)


@app.command()
@command
def reproduce(
    chapter: Annotated[int, typer.Option("--chapter", "-c", help="Thesis chapter: 2, 3, 4, 5 or 6.")],
    out: OutDir = Path("results"),
    quick: Annotated[bool, typer.Option("--quick", help="Reduced run (shorter runs, fewer sweep points).")] = False,
    force: Annotated[bool, typer.Option("--force", help="Recompute every run, even with an unchanged config.")
                     ] = False,
    workers: Annotated[int, typer.Option("--workers", "-j", help="Sweep worker processes (1: in-process).")] = 1,
    json_out: JsonOpt = False,
):
    """Run one thesis chapter into OUT/chapterN/: configs/thesis runs, figures, REPORT.md.

    Exit 1 when a row is unexplained (fricobs disagrees without a reason) or its check failed."""
    def notify(msg):
        if not json_out:
            out_report.err.print(msg, markup=False, soft_wrap=True)

    res = api.reproduce(chapter, out=out, quick=quick, force=force, workers=workers, notify=notify)
    if not json_out:
        from ..thesis.report import summary_line

        out_report.out.print(f"chapter {chapter}: {summary_line(res.counts)}", markup=False, soft_wrap=True)
        out_report.out.print(f"report: {res.report}; run time {res.wall_s:.1f} s ({res.cached} of "
                             f"{res.runs} runs cached)", markup=False, soft_wrap=True)
    _fail_on_unexplained(res.failure, res.data, json_out)


@app.command("report")
@command
def report_cmd(out: OutDir = Path("results"), json_out: JsonOpt = False):
    """Assemble OUT/chapterN/ into OUT/REPORT.md and a self-contained OUT/REPORT.html.

    Exit 1 when a row of any chapter is unexplained or an error (the report is written first)."""
    res = api.thesis_report(out)
    if not json_out:
        from ..thesis.report import summary_line

        out_report.out.print(f"{summary_line(res.counts)}", markup=False, soft_wrap=True)
        out_report.out.print(f"written {res.markdown} and {res.html}", markup=False, soft_wrap=True)
    _fail_on_unexplained(res.failure, res.data, json_out)
