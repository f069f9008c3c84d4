"""Analysis commands of the ``fricobs`` CLI: parse, call, print (no numerics here)."""

from __future__ import annotations

import math
import sys
from pathlib import Path
from typing import Annotated

import typer

from .. import report
from .._files import check_output
from ..errors import UserError
from .options import ConfigArg, JsonOpt, OutOpt, SetOpt, app, command, load_config

MAX_MAP_AXIS = 4096  # points per gain-map axis

MapOpt = Annotated[
    list[str] | None,
    typer.Option("--map", help="Gain-map axis: dotted.key=start:stop:num (give two), e.g. observer.L=10:200:96.",
                 show_default=False),
]


def _parse_axis(text: str):
    key, sep, spec = text.partition("=")
    parts = spec.split(":")
    if not sep or len(parts) != 3:
        raise UserError(f"--map {text!r}: expected dotted.key=start:stop:num, e.g. observer.L=10:200:96")
    try:
        start, stop, num = float(parts[0]), float(parts[1]), int(parts[2])
    except ValueError:
        raise UserError(f"--map {text!r}: start and stop must be numbers and num an integer") from None
    if not (math.isfinite(start) and math.isfinite(stop)):
        raise UserError(f"--map {text!r}: start and stop must be finite numbers")
    if not 2 <= num <= MAX_MAP_AXIS:
        raise UserError(f"--map {text!r}: num must be between 2 and {MAX_MAP_AXIS}")
    return key.strip(), (start, stop, num)


@app.command("equilibrium-set")
@command
def equilibrium_set(cfg: ConfigArg = None, set_: SetOpt = None, map_: MapOpt = None, output: OutOpt = None,
                    json_out: JsonOpt = False):
    """Equilibria of the non-smooth loop (5.8)-(5.10): every xh interval, x1 from (5.9); or a gain map."""
    from ..analysis import equilibria

    conf = load_config(cfg, set_, one_link="equilibrium-set")
    if map_:
        if len(map_) != 2:
            raise UserError("--map: give exactly two axes, e.g. "
                            "--map observer.L=10:200:96 --map controller.n1=0.05:1:96")
        from .. import results
        from ..analysis import gain_map

        axes = [_parse_axis(m) for m in map_]
        if axes[0][0] == axes[1][0]:
            raise UserError(f"--map: the two axes must be different keys, got {axes[0][0]} twice")
        out_path = check_output(output or Path("results") / f"{conf.name}-gain-map.h5", (".h5", ".hdf5"),
                                inputs=(cfg,))
        grid = gain_map.compute(conf, axes)
        path = results.write_gain_map(out_path, conf, grid.axes, grid.x1_max, grid.extra,
                                      "fricobs " + " ".join(sys.argv[1:]))
        figure = _figure(path, "gain_map")
        payload = {"output": str(path), "figure": figure, "axes": {k: list(map(float, v)) for k, v in grid.axes},
                   "x1_max_max": float(grid.x1_max.max()), "x1_max_min": float(grid.x1_max.min()),
                   "wall_s": grid.wall_s}
        if json_out:
            report.print_json(payload)
        else:
            report.gain_map_summary(payload)
        return
    res = equilibria.equilibrium_set(conf)
    if json_out:
        report.print_json(res.as_dict())
    else:
        report.equilibrium_table(res, conf)


def _figure(path, kind):
    """Draw the command's figure beside its HDF5 file."""
    from .. import plots

    return str(plots.plot(path, kind=kind).output)


@app.command()
@command
def stability(cfg: ConfigArg = None, set_: SetOpt = None, json_out: JsonOpt = False):
    """Smooth model: Jacobian at the origin (5.2), eigenvalues, Routh test (5.3)-(5.5), Hopf value r_b (5.6)."""
    conf = load_config(cfg, set_)
    from ..analysis.stability import smooth_loop
    from ..model.assemble import is_thesis_loop

    if conf.plant.arm:
        from ..analysis.arm_stability import stability as arm_stability

        res = arm_stability(conf)
        if json_out:
            report.print_json({"linearizable": True, **res.as_dict()})
        else:
            report.loop_stability_table(res, conf)
        return

    if not is_thesis_loop(conf) and not smooth_loop(conf):
        payload = {"linearizable": False, "message": "the loop's friction or compensation is discontinuous at zero "
                   "velocity (only a smooth loop is linearised: friction.model: smooth, or lugre with "
                   "compensation.law: smooth); simulate or sweep it instead",
                   "eigenvalues": [], "stable": None, "routh": None, "r_hopf": None, "omega_hopf": None,
                   "lambda3_hopf": None}
        if json_out:
            report.print_json(payload)
        else:
            report.err.print(payload["message"])
        return
    if conf.friction.model != "smooth" and is_thesis_loop(conf):
        from ..analysis import equilibria

        res = equilibria.equilibrium_set(conf)
        payload = {
            "linearizable": False,
            "message": "non-smooth friction: the origin cannot be linearized (the vector field is discontinuous at "
                       "x2 = 0); the equilibrium set (5.8)-(5.10) is reported instead",
            "eigenvalues": [], "stable": None, "routh": None, "r_hopf": None, "omega_hopf": None,
            "lambda3_hopf": None, "equilibrium_set": res.as_dict(),
        }
        if json_out:
            report.print_json(payload)
        else:
            report.err.print(payload["message"])
            report.equilibrium_table(res, conf)
        return
    from ..analysis.stability import stability as compute

    try:
        res = compute(conf)
    except ValueError as exc:
        raise UserError(f"{conf.source}: friction: {exc}") from None
    if json_out:
        report.print_json({"linearizable": True, **res.as_dict()})
    elif res.routh is None:
        report.loop_stability_table(res, conf)
    else:
        report.stability_table(res, conf)


@app.command("lyapunov-regions")
@command
def lyapunov_regions(
    cfg: ConfigArg = None,
    set_: SetOpt = None,
    gains: Annotated[str, typer.Option("--L", help="Comma-separated observer gains L [1/s].")] = "5,20,35,50,65,73,80",
    half_width: Annotated[float, typer.Option("--range", help="Half width of the (x2, xh) grid, rad/s.")] = 0.3,
    points: Annotated[int, typer.Option("--points", help="Grid points per axis.")] = 301,
    output: OutOpt = None,
    json_out: JsonOpt = False,
):
    """Where dV/dt > 0 for V = e^2/2 (3.8)/(4.21) over (x2, xh), per L; the smallest L with no region."""
    from .. import results
    from ..analysis.lyapunov import regions

    conf = load_config(cfg, set_, one_link="lyapunov-regions")
    try:
        L_values = [float(x) for x in gains.split(",") if x.strip()]
    except ValueError:
        raise UserError(f"--L {gains!r}: expected comma-separated numbers, e.g. --L 35,73.5") from None
    if not L_values or any(not (math.isfinite(v) and v > 0) for v in L_values):
        raise UserError(f"--L {gains!r}: expected positive, finite observer gains")
    if not (math.isfinite(half_width) and half_width > 0):
        raise UserError(f"--range {half_width}: expected a positive, finite half width in rad/s")
    if not 11 <= points <= 4001:
        raise UserError(f"--points {points}: expected 11 to 4001 grid points per axis")
    out_path = check_output(output or Path("results") / f"{conf.name}-lyapunov.h5", (".h5", ".hdf5"), inputs=(cfg,))
    res = regions(conf, L_values, half_width, points)
    extra = {"L_empty_grid": res.L_empty_grid, "L_empty_analytic": res.L_empty_analytic, "bound": res.bound,
             "positive_fraction": res.positive_area.tolist(), "model": conf.friction.label}
    path = results.write_lyapunov_regions(out_path, conf, res.x2, res.xh, res.L, res.vdot, extra,
                                          "fricobs " + " ".join(sys.argv[1:]))
    figure = _figure(path, "lyapunov")
    payload = {"output": str(path), "figure": figure, "L": res.L.tolist(),
               "positive_fraction": res.positive_area.tolist(), "L_empty_grid": res.L_empty_grid,
               "L_empty_analytic": res.L_empty_analytic, "bound": res.bound}
    if json_out:
        report.print_json(payload)
    else:
        report.lyapunov_summary(payload, conf)
