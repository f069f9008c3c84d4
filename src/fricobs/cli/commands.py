"""Commands on one experiment: validate, critical-gain, simulate, plot."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated, Optional

import typer

from .. import api, report
from .._files import check_output
from ..errors import UserError
from .options import ConfigArg, JsonOpt, SetOpt, app, command, command_line, load_config


@app.command()
@command
def validate(cfg: ConfigArg = None, set_: SetOpt = None, json_out: JsonOpt = False):
    """Validate a config (and its sweep: section, every point, as sweep --dry-run does); print it fully
    resolved (YAML) and what the file is for, or its errors."""
    from .. import config as config_mod

    try:
        conf, sections = config_mod.load_with_sections(cfg, set_ or [], ("sweep",))
        points = None
        if sections["sweep"].data is not None:
            from ..sweep import spec as spec_mod

            spec = spec_mod.parse(sections["sweep"], conf)
            spec_mod.validate(conf, spec)
            points = len(spec.points(conf))
    except UserError as exc:
        exc.json = {"valid": False, "errors": [{"loc": d["loc"], "msg": d["msg"]} for d in exc.details]}
        raise
    kind = "simulation" if points is None else "sweep"
    use = "fricobs simulate, the analysis commands" if points is None else \
        f"fricobs sweep, {points} points, each a valid config"
    if json_out:
        extra = {} if points is None else {"points": points, "sweep": spec.canonical(conf)}
        report.print_json({"valid": True, "errors": [], "kind": kind, **extra, "config": conf.resolved()})
    else:
        sys.stdout.write(conf.to_yaml())
        report.err.print(f"{conf.source}: valid: a {kind} config ({use})", markup=False, soft_wrap=True)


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
    from .. import plots

    result = results_[0] if results_ else None
    if results_ and len(results_) > 1:
        if list_kinds:
            raise UserError("plot --list-kinds: give at most one result file")
        res = plots.plot_many(results_, kind or "projection", output)
        if json_out:
            report.print_json({"input": [str(r) for r in results_], "kind": res.kind, "figure": str(res.output)})
        else:
            report.out.print(f"{res.kind} figure of {len(results_)} runs: {res.output}", markup=False,
                             soft_wrap=True)
        return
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
    if output is not None:
        check_output(output, (".png", ".pdf", ".svg"), inputs=(result,))
    res = plots.plot(result, kind, output)
    if json_out:
        report.print_json({"input": str(result), "kind": res.kind, "figure": str(res.output)})
    else:
        report.out.print(f"{res.kind} figure of {result}: {res.output}", markup=False, soft_wrap=True)
