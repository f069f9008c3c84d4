"""``fricobs continue``: branches of limit cycles of the smooth loop (thesis section 5.1). Parse, call, print."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated, Optional

import typer

from .. import report
from .._files import check_output
from ..errors import UserError
from .options import ConfigArg, JsonOpt, OutOpt, SetOpt, app, command, load_config

ParamOpt = Annotated[str, typer.Option("--param", help="Continuation parameter: compensation.r, observer.L, "
                                                        "controller.n2 or friction.eps.")]
FromOpt = Annotated[str, typer.Option("--from", help="Start: hopf (the Hopf point of the origin, (5.6)) or "
                                                      "simulation (the cycle the config's simulation ends on).")]
RangeOpt = Annotated[Optional[str], typer.Option("--range", help="Stop when the parameter leaves LO:HI "
                                                                  "(default: +/- 20 % around the start).",
                                                 show_default=False)]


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
    output: OutOpt = None,
    json_out: JsonOpt = False,
):
    """Periodic orbits of the smooth loop (5.1) by collocation and pseudo-arclength: Floquet stability, folds
    (LPC), Hopf points (figure 5.2, Table 5.2)."""
    from .. import results
    from ..analysis.continuation import branch as B
    from ..analysis.continuation import driver

    driver.check_parameter(param)
    if start not in driver.STARTS:
        raise UserError(f"--from {start!r}: expected one of {', '.join(driver.STARTS)}")
    if max_points < 3 or intervals < 8 or stride < 1:
        raise UserError("--max-points must be at least 3, --intervals at least 8, --orbit-stride at least 1")
    conf = load_config(cfg, set_)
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
