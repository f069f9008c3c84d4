"""Analysis commands of the ``fricobs`` CLI: parse, call :mod:`fricobs.api`, print (no numerics here)."""

from __future__ import annotations

from typing import Annotated

import typer

from .. import api, report
from .options import ConfigArg, JsonOpt, OutOpt, SetOpt, app, command, command_line

MapOpt = Annotated[
    list[str] | None,
    typer.Option("--map", help="Gain-map axis: dotted.key=start:stop:num (give two), e.g. observer.L=10:200:96.",
                 show_default=False),
]


@app.command("equilibrium-set")
@command
def equilibrium_set(cfg: ConfigArg = None, set_: SetOpt = None, map_: MapOpt = None, output: OutOpt = None,
                    json_out: JsonOpt = False):
    """Equilibria of the non-smooth loop (5.8)-(5.10): every xh interval, x1 from (5.9); or a gain map. An arm:
    its rest set (per-joint extremes of the position error; -o writes it, for two joints with its map)."""
    if map_:
        res = api.gain_map(cfg, set_ or [], axes=map_, output=output, command=command_line())
        if json_out:
            report.print_json(res.to_dict())
        else:
            report.gain_map_summary(res.data)
        return
    res = api.equilibrium_set(cfg, set_ or [], output=output, command=command_line())
    if json_out:
        report.print_json(res.to_dict())
    elif res.config.plant.arm:
        report.arm_equilibrium_table(res.analysis, res.config)
    else:
        report.equilibrium_table(res.analysis, res.config)


@app.command()
@command
def stability(cfg: ConfigArg = None, set_: SetOpt = None, json_out: JsonOpt = False):
    """Smooth model: Jacobian at the origin (5.2), eigenvalues, Routh test (5.3)-(5.5), Hopf value r_b (5.6)."""
    res = api.stability(cfg, set_ or [])
    if json_out:
        report.print_json(res.to_dict())
    elif not res.linearizable:
        report.err.print(res.message)
        if res.analysis is not None:  # the thesis's non-smooth loop: its equilibrium set instead
            report.equilibrium_table(res.analysis, res.config)
    elif res.config.plant.arm or res.analysis.routh is None:
        report.loop_stability_table(res.analysis, res.config)
    else:
        report.stability_table(res.analysis, res.config)


@app.command("lyapunov-regions")
@command
def lyapunov_regions(
    cfg: ConfigArg = None,
    set_: SetOpt = None,
    gains: Annotated[str, typer.Option("--L", help="Comma-separated observer gains L [1/s].")] = api.LYAPUNOV_GAINS,
    half_width: Annotated[float, typer.Option("--range", help="Half width of the (x2, xh) grid, rad/s.")] = 0.3,
    points: Annotated[int, typer.Option("--points", help="Grid points per axis.")] = 301,
    output: OutOpt = None,
    json_out: JsonOpt = False,
):
    """Where dV/dt > 0 for V = e^2/2 (3.8)/(4.21) over (x2, xh), per L; the smallest L with no region."""
    res = api.lyapunov_regions(cfg, set_ or [], L=gains, range=half_width, points=points, output=output,
                               command=command_line())
    if json_out:
        report.print_json(res.to_dict())
    else:
        report.lyapunov_summary(res.data, res.config)
