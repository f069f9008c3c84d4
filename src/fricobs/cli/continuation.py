"""``fricobs continue``: branches of limit cycles of the smooth loop (thesis section 5.1). Parse, call, print."""

from __future__ import annotations

import contextlib
from typing import Annotated, Optional

import typer

from .. import api, report
from .._format import fmt
from .options import ConfigArg, JsonOpt, OutOpt, SetOpt, app, command, command_line

ParamOpt = Annotated[str, typer.Option("--param", help="Continuation parameter: compensation.r, observer.L, "
                                                        "controller.n2 or friction.eps (an arm: the joints' "
                                                        "common value, or one joint's, e.g. "
                                                        "observer.joints.elbow.L).")]
FromOpt = Annotated[str, typer.Option("--from", help="Start: hopf (the Hopf point of the origin, (5.6)) or "
                                                      "simulation (the cycle the config's simulation ends on).")]
RangeOpt = Annotated[Optional[str], typer.Option("--range", help="Stop when the parameter leaves LO:HI "
                                                                  "(default: in r from the Hopf point, past the "
                                                                  "fold until r = 1.01; else +/- 20 % around the "
                                                                  "start). With --fold-curve: the second "
                                                                  "parameter's range.",
                                                 show_default=False)]
FoldCurveOpt = Annotated[Optional[str], typer.Option(
    "--fold-curve", help="Follow the fold r_Fold (and the Hopf value r_b) as this second parameter varies: "
                         "observer.L, controller.n2 or friction.eps (an arm: also one joint's, e.g. "
                         "observer.joints.elbow.L).", show_default=False)]


@app.command("continue")
@command
def continue_(
    cfg: ConfigArg = None,
    set_: SetOpt = None,
    param: ParamOpt = "compensation.r",
    start: FromOpt = "hopf",
    max_points: Annotated[int, typer.Option("--max-points", help="Stop after this many branch points.")] = 150,
    range_: RangeOpt = None,
    intervals: Annotated[int, typer.Option("--intervals", help="Mesh intervals to start with (doubled where "
                                                                "the orbit needs it).")] = 64,
    stride: Annotated[int, typer.Option("--orbit-stride", help="Store every k-th orbit in the HDF5 file.")] = 5,
    shooting: Annotated[bool, typer.Option("--shooting/--no-shooting",
                                           help="Confirm every fold by shooting (on: a shooting solve per fold, "
                                                "about a tenth of the command; an arm's, about two "
                                                "thirds).")] = True,
    plot: Annotated[bool, typer.Option("--plot", help="Also draw the branch figure beside OUT.h5 (same stem, "
                                                      ".png; off by default: drawing it costs about a third of the "
                                                      "command; fricobs plot OUT.h5 draws it later).")] = False,
    fold_curve: FoldCurveOpt = None,
    fold_steps: Annotated[int, typer.Option("--fold-steps", help="With --fold-curve: steps on each side of the "
                                                                 "config's value.")] = 8,
    output: OutOpt = None,
    json_out: JsonOpt = False,
):
    """Periodic orbits of the smooth loop (5.1) by collocation and pseudo-arclength: Floquet stability, folds
    (LPC), Hopf points (figure 5.2, Table 5.2); an arm's about its set point (docs/arms.md)."""
    from ..analysis.continuation import driver

    driver.check_parameter(param)
    if fold_curve is not None:
        _fold_curve(cfg, set_, fold_curve, param, start, range_, fold_steps, output, json_out)
        return
    with contextlib.ExitStack() as bars:
        shown = []

        def progress(points: int, value: float, total: int) -> None:
            if not shown:  # the bar's length is known at the first point (a non-smooth branch has its own)
                shown.append(bars.enter_context(report.continuation_progress_bar(total, param,
                                                                                  enabled=not json_out)))
            if shown[0] is not None:
                shown[0](points, value)

        res = api.continue_branch(cfg, set_ or [], param=param, start=start, max_points=max_points, range=range_,
                                  intervals=intervals, orbit_stride=stride, shooting=shooting, plot=plot,
                                  output=output,
                                  progress=progress, command=command_line())
    if json_out:
        report.print_json(res.to_dict())
    else:
        report.continuation_table(res.data, res.config)


def _fold_curve(cfg, set_, second, param, start, range_, steps, output, json_out) -> None:
    """``fricobs continue --fold-curve KEY``: r_Fold and r_b against a second parameter."""
    res = api._fold_curve(cfg, set_ or [], second, param, start, range_, steps, output, command_line())
    if json_out:
        report.print_json(res.to_dict())
        return
    payload, path = res.data, res.output
    table = report.Table(title=f"fricobs continue --fold-curve {second}: {res.config.name}")
    table.add_column(second, justify="right")
    table.add_column("r_Fold", justify="right")
    table.add_column("max x1 at the fold [rad]", justify="right")
    table.add_column("period [s]", justify="right")
    table.add_column("r_b (5.6)", justify="right")
    for f, h in zip(payload["fold_curve"], payload["hopf_curve"], strict=True):
        table.add_row(fmt(f[second], 8), f"{f['r']:.10f}", fmt(f["x1_max"], 6), fmt(f["period"], 8),
                      f"{h['r']:.8f}")
    report.out.print(table)
    for m in payload["messages"]:
        report.out.print(m)
    report.out.print(f"{path} ({payload['points']} folds, {payload['wall_s']:.3g} s); figure {payload['figure']}")
