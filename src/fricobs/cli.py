"""The ``fricobs`` command line: parse, call, print. No numerics here."""

from __future__ import annotations

import functools
import sys
from pathlib import Path
from typing import Annotated, Optional

import typer

from . import __version__, report
from . import config as config_mod
from .errors import RunError, UserError

app = typer.Typer(
    name="fricobs",
    help="Friction-compensated motion control experiments: observer, PD control, stick/slip.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
    rich_markup_mode=None,
)

ConfigArg = Annotated[
    Optional[Path],
    typer.Argument(help="YAML config; the packaged default (thesis fig. 4.13) when omitted.", show_default=False),
]
SetOpt = Annotated[
    Optional[list[str]],
    typer.Option("--set", help="Override a config key: dotted.key=value (YAML scalar); repeatable.",
                 show_default=False),
]
JsonOpt = Annotated[bool, typer.Option("--json", help="Print one JSON object on stdout instead of a table.")]


def command(func):
    """Turn user errors into one message and exit 2, run failures into exit 1."""

    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        try:
            return func(*args, **kwargs)
        except UserError as exc:
            if kwargs.get("json_out") and getattr(exc, "json", None):
                report.print_json(exc.json)
            report.print_errors(exc.lines)
            raise typer.Exit(exc.exit_code) from None
        except RunError as exc:
            report.print_errors([str(exc)])
            raise typer.Exit(RunError.exit_code) from None

    return wrapper


def _load(cfg: Optional[Path], sets: Optional[list[str]]):
    return config_mod.load(cfg, sets or [])


def _version(value: bool):
    if value:
        typer.echo(f"fricobs {__version__}")
        raise typer.Exit()


@app.callback()
def _main(
    version: Annotated[
        bool, typer.Option("--version", callback=_version, is_eager=True, help="Show the version and exit.")
    ] = False,
):
    """fricobs: reproduce and extend observer-based friction compensation experiments."""


@app.command()
@command
def validate(cfg: ConfigArg = None, set_: SetOpt = None, json_out: JsonOpt = False):
    """Validate a config and print it fully resolved (YAML), or its errors."""
    try:
        conf = _load(cfg, set_)
    except UserError as exc:
        if json_out:
            report.print_json({"valid": False, "errors": [{"loc": d["loc"], "msg": d["msg"]} for d in exc.details]})
        raise
    if json_out:
        report.print_json({"valid": True, "errors": [], "config": conf.resolved()})
    else:
        sys.stdout.write(conf.to_yaml())
        report.err.print(f"[green]{conf.source}: valid[/]")


@app.command("critical-gain")
@command
def critical_gain(cfg: ConfigArg = None, set_: SetOpt = None, json_out: JsonOpt = False):
    """Critical observer gain L_c (3.13) per side and overall, and the config's L against it."""
    from .analysis.critical_gain import critical_gain as compute

    conf = _load(cfg, set_)
    res = compute(conf)
    if json_out:
        report.print_json(res.as_dict())
    else:
        report.critical_gain_table(res, conf)


@app.command()
@command
def simulate(
    cfg: ConfigArg = None,
    output: Annotated[Optional[Path], typer.Option("-o", "--output", help="HDF5 result file "
                                                   "(default results/<config name>.h5).")] = None,
    set_: SetOpt = None,
    json_out: JsonOpt = False,
    plot_: Annotated[bool, typer.Option("--plot", help="Also write the states figure beside the result "
                                        "(same stem, .png).")] = False,
):
    """Simulate the closed loop; write HDF5 and print a summary."""
    from . import engine, results
    from .analysis.steady_state import classify

    conf = _load(cfg, set_)
    out_path = output or Path("results") / f"{conf.name}.h5"
    if out_path.suffix not in (".h5", ".hdf5"):
        raise UserError(f"-o {out_path}: expected an .h5 file name")
    with report.progress_bar(conf.simulation.t_end, enabled=not json_out) as progress:
        traj = engine.simulate(conf, progress=progress)
    steady = classify(traj.t, traj.x, traj.e)
    summary = {
        **steady.as_dict(),
        "final_state": traj.final_state.tolist(),
        "final_error": traj.final_error,
        "transitions": traj.transitions,
    }
    command_line = "fricobs " + " ".join(sys.argv[1:])
    path = results.write_simulation(out_path, traj, conf, summary, command_line)
    payload = {
        "output": str(path),
        "final_state": traj.final_state.tolist(),
        "final_error": traj.final_error,
        "t_end": float(traj.t[-1]),
        "steps": traj.stats["steps"],
        "rhs_evals": traj.stats["rhs_evals"],
        "wall_s": traj.wall_s,
        "compile_s": traj.compile_s,
        "method": traj.method,
        "classification": steady.classification,
        "steady_state_error": steady.steady_state_error,
        "period": steady.period,
        "transitions": traj.transitions,
        "coordinates": traj.coordinates,
        "rtol": traj.rtol,
        "atol": traj.atol,
        "solver": traj.solver,
    }
    if plot_:
        from . import plots

        payload["figure"] = str(plots.plot(path, "states", path.with_suffix(".png")).output)
    if json_out:
        report.print_json(payload)
    else:
        report.simulation_table(payload, conf)
        if plot_:
            report.out.print(f"figure: {payload['figure']}", markup=False, soft_wrap=True)


@app.command()
@command
def plot(
    result: Annotated[Optional[Path], typer.Argument(help="HDF5 result file (from simulate or an analysis "
                                                     "command).", show_default=False)] = None,
    kind: Annotated[Optional[str], typer.Option("--kind", "-k", help="Figure kind (see --list-kinds); default: "
                                                "the file's main figure.", show_default=False)] = None,
    output: Annotated[Optional[Path], typer.Option("-o", "--output", help="Figure file: .png, .pdf or .svg "
                                                   "(default: beside the result, same stem, .png).",
                                                   show_default=False)] = None,
    list_kinds: Annotated[bool, typer.Option("--list-kinds", help="List the figure kinds valid for RESULT "
                                             "(all kinds without RESULT) and exit.")] = False,
    json_out: JsonOpt = False,
):
    """Draw a figure of a result file (matplotlib, no display needed)."""
    from . import plots

    if list_kinds:
        kinds = plots.describe(plots.kinds_for(result))
        if json_out:
            report.print_json({"input": str(result) if result else None, "kinds": [k for k, _ in kinds],
                               "default": kinds[0][0] if result else None})
        else:
            for name, text in kinds:
                report.out.print(f"{name:10s} {text}", markup=False, soft_wrap=True)
        return
    if result is None:
        raise UserError("plot: expected a result file (RESULT.h5), or --list-kinds")
    res = plots.plot(result, kind, output)
    if json_out:
        report.print_json({"input": str(result), "kind": res.kind, "figure": str(res.output)})
    else:
        report.out.print(f"{res.kind} figure of {result}: {res.output}", markup=False, soft_wrap=True)


def main():
    app()


# the analysis commands register themselves on `app`
from . import cli_analysis  # noqa: E402, F401
