"""``fricobs compare A B``: two sweep tables point by point (no numerics here)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer

from .. import api, report
from .._format import fmt
from ..sweep import compare as compare_mod
from .options import JsonOpt, app, command

SHOWN = 10


@app.command()
@command
def compare(
    a: Annotated[Path, typer.Argument(help="A sweep's OUT.h5 or OUT.csv (e.g. this run).", show_default=False)],
    b: Annotated[Path, typer.Argument(help="Another sweep's OUT.h5 or OUT.csv (e.g. the baseline).",
                                      show_default=False)],
    rtol: Annotated[float, typer.Option("--rtol", help="Relative tolerance of the metric columns.")
                    ] = compare_mod.RTOL,
    atol: Annotated[float, typer.Option("--atol", help="Absolute tolerance of the metric columns (rad, rad/s, s).")
                    ] = compare_mod.ATOL,
    allow_missing: Annotated[bool, typer.Option("--allow-missing", help="Points of one sweep only are reported "
                                                "but do not make the sweeps differ.")] = False,
    junit: Annotated[Optional[Path], typer.Option("--junit", help="Also write a JUnit XML report: one test case per "
                                                  "compared column and one for the matching.",
                                                  show_default=False)] = None,
    json_out: JsonOpt = False,
):
    """Compare two sweeps point by point (matched by swept values and initial state): classes, metrics, points
    of one only; exit 0 when they agree, 4 when they differ."""
    res = api.compare(a, b, rtol=rtol, atol=atol, allow_missing=allow_missing, junit=junit)
    if json_out:
        report.print_json(res.to_dict())
    else:
        _print(res.comparison)
    if res.exit_code:
        raise typer.Exit(res.exit_code)


def _point(index_a: int, index_b: int, values: dict) -> str:
    where = ", ".join(f"{k}={fmt(v)}" for k, v in values.items())
    return f"point {index_a} / {index_b} ({where})"


def _print(result: compare_mod.Comparison) -> None:
    say = lambda text: report.out.print(text, markup=False, soft_wrap=True)  # noqa: E731
    a, b = result.a, result.b
    say(f"fricobs compare: A = {a.path}, B = {b.path} (rtol {fmt(result.rtol)}, atol {fmt(result.atol)})")
    if sorted(a.axes) == sorted(b.axes):
        say(f"swept keys: {', '.join(a.axes) or 'none'} (both)")
    else:
        say(f"swept keys: A {', '.join(a.axes) or 'none'}; B {', '.join(b.axes) or 'none'}; matched on "
            f"{', '.join(result.common_axes) or 'the initial state alone'} and the initial state")
    say(f"points: A {len(a)}, B {len(b)}, in both {result.pairs}, only in A {len(result.only_a)}, "
        f"only in B {len(result.only_b)}")
    for label, only in (("A", result.only_a), ("B", result.only_b)):
        for index, values in only[:SHOWN]:
            say(f"  only in {label}: point {index} (" + ", ".join(f"{k}={fmt(v)}" for k, v in values.items()) + ")")
        if len(only) > SHOWN:
            say(f"  ... and {len(only) - SHOWN} more only in {label}")
    for column in result.columns:
        line = f"{column.name}: {column.differ} of {column.compared} differ"
        largest = column.largest()
        if largest is not None:
            line += f" (largest |A - B| {fmt(largest, 3)})"
        say(line)
        for d in column.differences[:SHOWN]:
            va, vb = (d.a, d.b) if column.name == "classification" else (fmt(d.a, 10), fmt(d.b, 10))
            say(f"  {_point(d.index_a, d.index_b, d.values)}: A {va}, B {vb}")
        if column.differ > SHOWN:
            say(f"  ... and {column.differ - SHOWN} more")
    say(("agree: " if result.agree else "DIFFER: ") + result.verdict())
