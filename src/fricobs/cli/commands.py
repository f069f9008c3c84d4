"""Commands on one experiment: validate, critical-gain, simulate, plot."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated, Optional

import typer

from .. import api, report
from ..errors import UserError
from .options import ConfigArg, JsonOpt, SetOpt, app, command, command_line, load_config


@app.command()
@command
def validate(cfg: ConfigArg = None, set_: SetOpt = None, json_out: JsonOpt = False):
    """Validate a config (and its sweep: section, every point, as sweep --dry-run does); print it fully
    resolved (YAML) and what the file is for, or its errors."""
    try:
        res = api.validate(cfg, set_ or [])
    except UserError as exc:
        exc.json = {"valid": False, "errors": [{"loc": d["loc"], "msg": d["msg"]} for d in exc.details]}
        raise
    if json_out:
        report.print_json(res.to_dict())
    else:
        use = "fricobs simulate, the analysis commands" if res.kind == "simulation" else \
            f"fricobs sweep, {res.points} points, each a valid config"
        sys.stdout.write(res.config.to_yaml())
        report.err.print(f"{res.config.source}: valid: a {res.kind} config ({use})", markup=False, soft_wrap=True)


@app.command("critical-gain")
@command
def critical_gain(cfg: ConfigArg = None, set_: SetOpt = None, json_out: JsonOpt = False):
    """Critical observer gain L_c (3.13) per side and overall, and the config's L against it (an arm: the bound
    for several joints over its positions, docs/arms.md)."""
    res = api.critical_gain(cfg, set_ or [])
    if json_out:
        report.print_json(res.to_dict())
    elif res.config.plant.arm:
        report.arm_gain_table(res.analysis, res.config)
    else:
        report.critical_gain_table(res.analysis, res.config)


@app.command()
@command
def simulate(
    cfg: ConfigArg = None,
    output: Annotated[Optional[Path], typer.Option("-o", "--output", help="HDF5 result file "
                                                   "(default results/<config name>.h5).")] = None,
    set_: SetOpt = None,
    json_out: JsonOpt = False,
    plot_: Annotated[bool, typer.Option("--plot", help="Also write the states figure (an arm: the joints figure) "
                                        "beside the result (same stem, .png).")] = False,
):
    """Simulate the closed loop; write HDF5 and print a summary."""
    conf = load_config(cfg, set_)
    with report.progress_bar(conf.simulation.t_end, enabled=not json_out) as progress:
        res = api.simulate(conf, output=output, plot=plot_, progress=progress, command=command_line())
    if json_out:
        report.print_json(res.to_dict())
    else:
        payload = res.data
        report.simulation_table(payload, conf)
        if plot_:
            report.out.print(f"figure: {payload['figure']}", markup=False, soft_wrap=True)


@app.command()
@command
def plot(
    results_: Annotated[Optional[list[Path]], typer.Argument(
        metavar="RESULT...", help="HDF5 result file (from simulate or an analysis command); several simulation "
        "results with --kind projection.", show_default=False)] = None,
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
    res = api.plot(results_, kind=kind, output=output, list_kinds=list_kinds)
    if json_out:
        report.print_json(res.to_dict())
    elif res.described is not None:
        for name, text in res.described:
            report.out.print(f"{name:10s} {text}", markup=False, soft_wrap=True)
    elif isinstance(res.input, list):
        report.out.print(f"{res.kind} figure of {len(res.input)} runs: {res.figure}", markup=False, soft_wrap=True)
    else:
        report.out.print(f"{res.kind} figure of {res.input}: {res.figure}", markup=False, soft_wrap=True)
