"""``fricobs continue``: branches of limit cycles of the smooth loop (thesis section 5.1). Parse, call, print."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated, Optional

import typer

from .. import report
from .._files import check_output
from .._format import fmt
from ..errors import RunError, UserError
from .options import ConfigArg, JsonOpt, OutOpt, SetOpt, app, command, load_config

ParamOpt = Annotated[str, typer.Option("--param", help="Continuation parameter: compensation.r, observer.L, "
                                                        "controller.n2 or friction.eps.")]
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
                         "observer.L, controller.n2 or friction.eps.", show_default=False)]


def _parse_range(text: str | None):
    if text is None:
        return None
    lo, sep, hi = text.partition(":")
    try:
        bounds = (float(lo), float(hi))
    except ValueError:
        raise UserError(f"--range {text!r}: expected LO:HI, e.g. --range 0.99:1.06") from None
    if not sep or not bounds[0] < bounds[1]:
        raise UserError(f"--range {text!r}: expected LO:HI with LO < HI")
    return bounds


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
                                           help="Confirm every fold by shooting.")] = True,
    fold_curve: FoldCurveOpt = None,
    fold_steps: Annotated[int, typer.Option("--fold-steps", help="With --fold-curve: steps on each side of the "
                                                                 "config's value.")] = 8,
    output: OutOpt = None,
    json_out: JsonOpt = False,
):
    """Periodic orbits of the smooth loop (5.1) by collocation and pseudo-arclength: Floquet stability, folds
    (LPC), Hopf points (figure 5.2, Table 5.2)."""
    from .. import results
    from ..analysis.continuation import branch as B
    from ..analysis.continuation import driver

    driver.check_parameter(param)
    if fold_curve is not None:
        _fold_curve(cfg, set_, fold_curve, param, start, range_, fold_steps, output, json_out)
        return
    if start not in driver.STARTS:
        raise UserError(f"--from {start!r}: expected one of {', '.join(driver.STARTS)}")
    if max_points < 3 or intervals < 8 or stride < 1:
        raise UserError("--max-points must be at least 3, --intervals at least 8, --orbit-stride at least 1")
    conf = load_config(cfg, set_, one_link="continue")
    out_path = check_output(output or Path("results") / f"{conf.name}-branch.h5", (".h5", ".hdf5"), inputs=(cfg,))
    if conf.friction.model == "nonsmooth":
        # figures 5.9, 5.10: the stable cycles for r > 1 by shooting (no smooth field to collocate)
        from ..analysis.continuation import nonsmooth

        if param != "compensation.r":
            raise UserError(f"--param {param}: the non-smooth branch is followed in compensation.r only")
        r0 = conf.compensation.r if conf.compensation.r > 1.0 else 1.05
        with report.continuation_progress_bar(40, param, enabled=not json_out) as progress:
            res = nonsmooth.run(conf, r_start=r0, progress=progress)
    else:
        settings = driver.default_stop(param, start, B.Settings(max_points=max_points, bounds=_parse_range(range_),
                                                                intervals=intervals))
        with report.continuation_progress_bar(max_points, param, enabled=not json_out) as progress:
            res = driver.run(conf, param, start, settings, confirm=shooting, progress=progress)
    groups, attrs = res.tables(stride)
    path = results.write_branch(out_path, conf, groups, attrs, "fricobs " + " ".join(sys.argv[1:]))
    from .. import plots

    figure = str(plots.plot(path, kind="branch").output)
    payload = {**res.summary(str(path)), "figure": figure}
    if json_out:
        report.print_json(payload)
    else:
        report.continuation_table(payload, conf)


def _fold_curve(cfg, set_, second, param, start, range_, steps, output, json_out) -> None:
    """``fricobs continue --fold-curve KEY``: r_Fold and r_b against a second parameter."""
    from .. import plots, results
    from ..analysis.continuation import fold_curve as FC
    from ..analysis.stability import smooth_loop

    if second not in FC.SECOND:
        raise UserError(f"--fold-curve {second!r}: expected one of {', '.join(FC.SECOND)}")
    if param != "compensation.r" or start != "hopf":
        raise UserError("--fold-curve follows the fold in compensation.r from the Hopf point: leave out --param "
                        "and --from")
    if steps < 1:
        raise UserError("--fold-steps must be at least 1")
    conf = load_config(cfg, set_, one_link="continue --fold-curve")
    if not smooth_loop(conf):
        raise UserError(f"{conf.source}: friction.model: the fold curve needs a smooth loop: the smooth friction "
                        "model (3.1) (friction.model: smooth and eps), or LuGre with compensation.law: smooth")
    bounds = _parse_range(range_)
    out_path = check_output(output or Path("results") / f"{conf.name}-fold-curve.h5", (".h5", ".hdf5"),
                            inputs=(cfg,))
    try:
        curve = FC.follow(conf, second, bounds, steps)
    except ValueError as exc:
        raise UserError(f"--range {range_}: {exc}") from None
    except FC.FoldNotFound as exc:
        raise RunError(str(exc)) from None
    groups, attrs = curve.tables()
    path = results.write_fold_curve(out_path, conf, groups, attrs, "fricobs " + " ".join(sys.argv[1:]))
    figure = str(plots.plot(path, kind="fold_curve").output)
    payload = {**curve.summary(str(path)), "figure": figure}
    if json_out:
        report.print_json(payload)
        return
    table = report.Table(title=f"fricobs continue --fold-curve {second}: {conf.name}")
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
    report.out.print(f"{path} ({payload['points']} folds, {payload['wall_s']:.3g} s); figure {figure}")
