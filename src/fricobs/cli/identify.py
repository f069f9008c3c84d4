"""``fricobs identify`` and ``fricobs design``: parse, call, print (no numerics here).

From measurements to a safe design: fit the friction (thesis section 2.4, Table 2.1), or run the
identification protocol on a config's model (``--virtual``); then choose L, n1, n2 and r robustly against
friction drift (chapter 5's equilibrium set and over-compensation, chapter 3's L_c) and verify the choice
with a sweep.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer

from .. import api, report
from .._format import fmt
from .options import ConfigArg, JsonOpt, SetOpt, app, command, command_line, ignore_further_signals

SideOpt = Annotated[str, typer.Option("--side", help="Which sides to fit: both, positive or negative.")]


def _identify_table(ident) -> None:
    table = report.Table(title="friction identification: Stribeck curve (2.2) + viscous per side, value ± standard "
                               "error (--json: 95 % intervals)")
    table.add_column("parameter")
    for s in ident.sides:
        table.add_column(f"{s.side} velocity", justify="right")
    table.add_column("average", justify="right")
    avg = ident.average()
    units = {"Fs": "Nm", "Fc": "Nm", "vs": "rad/s", "b": "Nms/rad", "beta": "-"}
    for k in ("beta", "Fs", "Fc", "vs", "b"):
        cells = []
        for s in ident.sides:
            e = s.errors[k]
            cells.append(fmt(s.values[k], 5) + ("" if e is None else f" ± {fmt(e, 2)}") +
                         ("" if k in s.fitted or k == "Fs" and s.errors[k] is not None else " (fixed)"))
        table.add_row(report.escape(f"{k} [{units[k]}]"), *cells, fmt(avg[k], 5))
    table.add_row("points", *[str(s.points) for s in ident.sides], "")
    table.add_row(report.escape("rms residual [Nm]"), *[fmt(s.rms_residual, 3) for s in ident.sides],
                  fmt(ident.rms_residual, 3))
    report.out.print(table)


@app.command()
@command
def identify(
    cfg: ConfigArg = None,
    steady: Annotated[Optional[Path], typer.Option("--steady", help="CSV of constant-velocity experiments: columns "
                                                   "velocity [rad/s], torque [Nm].", show_default=False)] = None,
    breakaway: Annotated[Optional[Path], typer.Option("--breakaway", help="CSV of break-away ramps: columns "
                                                      "direction (+1/-1), torque [Nm]; Fs per side is their mean.",
                                                      show_default=False)] = None,
    beta: Annotated[Optional[float], typer.Option("--beta", help="Fix the Stribeck shape beta (>= 1) instead of "
                                                  "fitting it with its bound beta >= 1.", show_default=False)] = None,
    side: SideOpt = "both",
    virtual: Annotated[Optional[Path], typer.Option("--virtual", help="Run the identification experiments of "
                                                    "section 2.4 on this config's friction model; -o DIR gets "
                                                    "steady.csv and breakaway.csv.", show_default=False)] = None,
    output: Annotated[Optional[Path], typer.Option("-o", "--output", help="OUT.yaml: the base config with the "
                                                   "fitted friction (with --virtual: a folder).",
                                                   show_default=False)] = None,
    plot: Annotated[bool, typer.Option("--plot", help="Draw figures 2.3/2.4: data and fitted curve per side "
                                       "(an .h5 of the fit and a .png beside -o, else in results/).")] = False,
    quick: Annotated[bool, typer.Option("--quick", help="With --virtual: 6 velocities per side and 4 ramp "
                                        "positions instead of 16 and 16.")] = False,
    set_: SetOpt = None,
    json_out: JsonOpt = False,
):
    """Fit the friction (Table 2.1) from measurement CSVs, or run the virtual identification experiments."""
    if virtual is not None:
        return _virtual(virtual, output, set_, quick, json_out)
    res = api.identify(cfg, set_ or [], steady=steady, breakaway=breakaway, beta=beta, side=side, output=output,
                       plot=plot, command=command_line())
    if json_out:
        report.print_json(res.to_dict())
    else:
        _identify_table(res.analysis)
    for w in res.analysis.warnings:
        report.err.print(f"warning: {w}", markup=False, soft_wrap=True)
    if json_out:
        return
    for key in ("output", "result", "figure"):
        if key in res.data:
            report.out.print(f"written {res.data[key]}", markup=False, soft_wrap=True)


def _virtual(cfg_path: Path, output: Optional[Path], sets, quick: bool, json_out: bool):
    res = api.identify_virtual(cfg_path, sets or [], output=output, quick=quick)
    if json_out:
        report.print_json(res.to_dict())
    else:
        report.out.print(f"{res.velocities} constant-velocity experiments -> {res.steady}\n{res.ramps} "
                         f"break-away ramps -> {res.breakaway}\nnext: fricobs identify {cfg_path} --steady "
                         f"{res.steady} --breakaway {res.breakaway} -o OUT.yaml", markup=False, soft_wrap=True)


@app.command()
@command
def design(
    cfg: ConfigArg = None,
    drift: Annotated[float, typer.Option("--drift", help="Friction levels (Fs, Fc of both sides) may differ from "
                                         "the config's by a factor in [1 - D, 1 + D].")] = 0.1,
    axis: Annotated[Optional[list[str]], typer.Option("--axis", help="Grid axis KEY=VALUES as in sweep (keys "
                                                      "observer.L, controller.n1, controller.n2, compensation.r); "
                                                      "repeatable; defaults around the config.",
                                                      show_default=False)] = None,
    verify: Annotated[int, typer.Option("--verify", help="Simulate the recommended point at N friction levels "
                                        "drawn in the drift box (seeded) from several initial states.")] = 0,
    seed: Annotated[int, typer.Option("--seed", help="Seed of the verification's friction levels.")] = 0,
    workers: Annotated[Optional[int], typer.Option("--workers", "-j", help="Worker processes of the verification "
                                                   "sweep (default: all cores).", show_default=False)] = None,
    scheduler: Annotated[Optional[str], typer.Option("--scheduler", help="Run the verification on a Dask cluster: "
                                                     "tcp://HOST:PORT or local (as sweep).",
                                                     show_default=False)] = None,
    resume: Annotated[bool, typer.Option("--resume", help="Finish an interrupted verification from its "
                                         "journal.")] = False,
    sampled: Annotated[bool, typer.Option("--sampled", help="Verify on the digital loop of the config's sampling: "
                                          "section (default: the continuous loop the design analyses).")] = False,
    output: Annotated[Optional[Path], typer.Option("-o", "--output", help="HDF5 of the grid (default "
                                                   "results/<config name>-design.h5); the chart beside it.",
                                                   show_default=False)] = None,
    set_: SetOpt = None,
    json_out: JsonOpt = False,
):
    """Choose L, n1, n2, r robust to friction drift: worst-case L_c, limit cycles, error bound (5.10)."""
    try:
        with report.sweep_progress_bar(enabled=not json_out) as progress:
            res = api.design(cfg, set_ or [], drift=drift, axes=axis or [], verify=verify, seed=seed,
                             workers=workers, scheduler=scheduler, resume=resume, sampled=sampled, output=output,
                             progress=progress, command=command_line())
    except api.VerificationInterrupted as exc:  # the design file is written; the verification is not
        ignore_further_signals()
        report.print_errors([str(exc)])
        raise typer.Exit(exc.exit_code) from None
    if json_out:
        report.print_json(res.to_dict())
    else:
        _design_table(res.analysis, res.data)
    if res.exit_code:
        report.print_errors(res.problems)
        raise typer.Exit(res.exit_code)


def _design_table(res, payload) -> None:
    rec = res.recommended
    report.out.print(f"drift box: Fs, Fc of each side x [{1 - res.drift:g}, {1 + res.drift:g}]; worst-case L_c = "
                     f"{fmt(res.L_c, 5)} 1/s (nominal {fmt(res.L_c_nominal, 5)}); no over-compensation for "
                     f"r <= r_safe = {fmt(res.r_safe, 5)}; {payload['feasible']} of {payload['points']} grid points "
                     "qualify", markup=False, soft_wrap=True)
    if rec is not None:
        table = report.Table(title="recommended design (smallest worst-case steady-state error, (5.9)-(5.10))")
        table.add_column("quantity")
        table.add_column("value", justify="right")
        for name, value in (("L [1/s]", rec["L"]), ("n1 [Nm/rad]", rec["n1"]), ("n2 [Nms/rad]", rec["n2"]),
                            ("r [-]", rec["r"]), ("worst-case max |x1*| [rad]", rec["error_bound"]),
                            ("nominal max |x1*| [rad]", rec["error_bound_nominal"]),
                            ("L - L_c (worst) [1/s]", rec["L_margin"]), ("r_safe - r [-]", rec["r_margin"])):
            table.add_row(report.escape(name), fmt(value, 5))
        report.out.print(table)
        ad = rec["adapt"]
        report.out.print(f"adaptive alternative to r = {fmt(rec['r'], 5)}: {ad['yaml']} (docs/adaptive.md: the factors "
                         f"follow the friction down to {ad['lower']:g} of the configured levels, never above them)",
                         markup=False, soft_wrap=True)
    for note in res.notes:
        report.err.print(f"note: {note}", markup=False, soft_wrap=True)
    ver = payload.get("verification")
    if ver is not None:
        creep = (f", {ver['creeping']} creeping towards the origin (smooth friction: near rest, counted as at rest "
                 f"within the bound + {fmt(ver['tolerance'], 3)} rad)") if ver.get("creeping") else ""
        report.out.print(f"verification: {ver['points']} runs ({ver['levels']} friction levels x "
                         f"{ver['initial_states']} initial states): {ver['oscillating']} oscillating, "
                         f"{ver['unresolved']} unresolved, {ver['failed']} failed, {ver['above_bound']} above the "
                         f"bound{creep}; largest |x1| at rest {fmt(ver['max_error'], 5)} rad <= bound "
                         f"{fmt(ver['bound'], 5)} rad: {'passed' if ver['ok'] else 'FAILED'} ({ver['output']}, "
                         f"{ver['csv']})",
                         markup=False, soft_wrap=True)
    for key in ("output", "figure"):
        if key in payload:
            report.out.print(f"written {payload[key]}", markup=False, soft_wrap=True)
