"""``fricobs identify`` and ``fricobs design``: parse, call, print (no numerics here).

From measurements to a safe design: fit the friction (thesis section 2.4, Table 2.1), or run the
identification protocol on a config's model (``--virtual``); then choose L, n1, n2 and r robustly against
friction drift (chapter 5's equilibrium set and over-compensation, chapter 3's L_c) and verify the choice
with a sweep.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated, Optional

import numpy as np
import typer

from .. import report
from .._files import check_output
from .._format import fmt
from ..errors import RunError, UserError
from .options import ConfigArg, JsonOpt, SetOpt, app, command, load_config

SideOpt = Annotated[str, typer.Option("--side", help="Which sides to fit: both, positive or negative.")]


def _command_line() -> str:
    return "fricobs " + " ".join(sys.argv[1:])


def _curve_groups(ident) -> tuple[dict, dict]:
    """Datasets and attributes of an identification result file (data and fitted curve per side)."""
    groups, attrs = {}, {}
    for s in ident.sides:
        lo, hi = s.velocity_range
        v = np.geomspace(max(lo / 3.0, 1e-6), hi * 1.2, 400)
        groups[s.side] = {"velocity": s.data_velocity, "torque": s.data_torque, "curve_velocity": v,
                          "curve_torque": s.curve(v)}
        attrs[s.side] = {**{k: s.values[k] for k in s.values}, **{f"{k}_error": s.errors[k] for k in s.errors},
                         "rms_residual": s.rms_residual, "warnings": s.warnings, "fitted": s.fitted}
    return groups, attrs


def _fitted(base, ident, source: str):
    """``(config, YAML text)``: the base config with the fitted friction sets, validated (exit 2 rather than a
    config that simulate would refuse)."""
    import yaml

    from .. import config as config_mod

    data = base.resolved()
    fr = {k: v for k, v in data["friction"].items() if k not in ("Fs", "Fc", "vs", "b", "beta", "positive",
                                                                  "negative")}
    fr.update(ident.friction_sets())
    data["friction"] = fr
    if base.observer.b is None:
        data["observer"].pop("b", None)  # the observer takes the mean b of the fitted sides
    text = (f"# written by {_command_line()}\n# friction fitted from {ident.source['steady']}"
            + (f" and {ident.source['breakaway']}" if ident.source["breakaway"] else "") + "\n"
            + yaml.safe_dump(data, sort_keys=False, default_flow_style=None))
    return config_mod.loads(text, source), text


def _write_text(path: Path, text: str) -> Path:
    from .._files import atomic_path

    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")
    return path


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
    if steady is None:
        raise UserError("identify: give --steady FILE.csv (constant-velocity experiments), or --virtual CFG -o DIR")
    if side not in ("both", "positive", "negative"):
        raise UserError(f"--side {side!r}: expected both, positive or negative")
    if output is not None:
        check_output(output, (".yaml", ".yml"), inputs=(cfg, steady, breakaway))
    from ..identify import data, fit

    h5 = None
    if plot:
        h5 = output.with_suffix(".h5") if output is not None else Path("results") / f"{steady.stem}-identify.h5"
        check_output(h5, (".h5",), inputs=(steady, breakaway), what="--plot")
    base = load_config(cfg, set_) if output is not None or cfg is not None else None
    st = data.read_steady(steady)
    ba = data.read_breakaway(breakaway) if breakaway is not None else None
    sides = fit.SIDES if side == "both" else (side,)
    ident = fit.identify(st, ba, beta=beta, sides=sides)
    payload = ident.as_dict()
    fitted, text = _fitted(base or load_config(None, None), ident, str(output or "<fitted>"))
    if output is not None:
        payload["output"] = str(_write_text(output, text))
    if plot:
        from .. import plots, results

        groups, attrs = _curve_groups(ident)
        attrs["fit"] = {"rms_residual": ident.rms_residual, "average": ident.average(), **ident.source}
        groups["fit"] = {}
        results.write_groups(h5, fitted, "identification", groups, attrs, _command_line())
        payload["result"] = str(h5)
        payload["figure"] = str(plots.plot(h5, kind="friction_fit").output)
    if json_out:
        report.print_json(payload)
        for w in ident.warnings:
            report.err.print(f"warning: {w}", markup=False, soft_wrap=True)
        return
    _identify_table(ident)
    for w in ident.warnings:
        report.err.print(f"warning: {w}", markup=False, soft_wrap=True)
    for key in ("output", "result", "figure"):
        if key in payload:
            report.out.print(f"written {payload[key]}", markup=False, soft_wrap=True)


def _virtual(cfg_path: Path, output: Optional[Path], sets, quick: bool, json_out: bool):
    from ..identify import data, virtual

    if output is None:
        raise UserError("--virtual: give -o DIR, the folder for steady.csv and breakaway.csv")
    if output.suffix:
        raise UserError(f"-o {output}: with --virtual, expected a folder name (steady.csv and breakaway.csv go in it)")
    if output.exists() and not output.is_dir():
        raise UserError(f"-o {output}: is a file, expected a folder")
    conf = load_config(cfg_path, sets, one_link="identify --virtual")
    if conf.friction.model != "nonsmooth":
        raise UserError(f"{conf.source}: friction.model: the virtual experiments run the non-smooth friction model "
                        "(stick until the static level); expected model: nonsmooth")
    refs = virtual.velocities(6) if quick else None
    ex = virtual.run(conf, refs=refs, positions=4 if quick else virtual.POSITIONS)
    if np.any(~np.isfinite(ex.breakaway)):
        raise RunError("a break-away ramp ended without the link moving")
    output.mkdir(parents=True, exist_ok=True)
    how = (f"virtual experiments (fricobs identify --virtual) on {conf.source}: rate {ex.settings['rate']:g} Hz, "
           f"quantization {ex.settings['quantization']:g} rad, noise {ex.settings['noise']:g} rad")
    steady = data.write_csv(output / "steady.csv", ("velocity", "torque", "samples"),
                            [ex.velocity, ex.torque, ex.samples], how + "\nmean computed torque over one revolution")
    ramps = data.write_csv(output / "breakaway.csv", ("direction", "torque", "resolution"),
                           [ex.direction, ex.breakaway, ex.resolution],
                           how + f"\ntorque ramps at {virtual.RAMP_RATE} Nm/s until the link moves")
    payload = {"steady": str(steady), "breakaway": str(ramps), "velocities": len(ex.velocity),
               "ramps": len(ex.breakaway), "settings": ex.settings}
    if json_out:
        report.print_json(payload)
    else:
        report.out.print(f"{len(ex.velocity)} constant-velocity experiments -> {steady}\n{len(ex.breakaway)} "
                         f"break-away ramps -> {ramps}\nnext: fricobs identify {cfg_path} --steady {steady} "
                         f"--breakaway {ramps} -o OUT.yaml", markup=False, soft_wrap=True)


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
    output: Annotated[Optional[Path], typer.Option("-o", "--output", help="HDF5 of the grid (default "
                                                   "results/<config name>-design.h5); the chart beside it.",
                                                   show_default=False)] = None,
    set_: SetOpt = None,
    json_out: JsonOpt = False,
):
    """Choose L, n1, n2, r robust to friction drift: worst-case L_c, limit cycles, error bound (5.10)."""
    from ..analysis import design as dz
    from ..sweep import spec as spec_mod

    conf = load_config(cfg, set_, one_link="design")
    dz.check_drift(drift)
    if verify < 0:
        raise UserError(f"--verify {verify}: expected a number of friction levels >= 0")
    axes = [(a.key, a.values) for a in (spec_mod.parse_axis_option(t) for t in axis or [])]
    dz.check_axes(axes)
    out_path = check_output(output or Path("results") / f"{conf.name}-design.h5", (".h5", ".hdf5"), inputs=(cfg,))
    res = dz.design(conf, drift, axes)
    from .. import plots, results

    keys = [k for k, _ in res.axes]
    grid = {f"axis{i}": v for i, (_, v) in enumerate(res.axes)}
    grid.update({"error": res.error, "error_nominal": res.error_nominal,
                 "limit_cycle_possible": res.limit_cycle_possible,
                 "observer_unstable_possible": res.observer_unstable_possible})
    summary = res.as_dict()
    attrs = {"grid": {"keys": keys, **{k: v for k, v in summary.items() if k != "axes"}}}
    path = results.write_groups(out_path, conf, "design", {"grid": grid}, attrs, _command_line())
    payload = {"output": str(path), **summary}
    if res.recommended is not None:
        payload["figure"] = str(plots.plot(path, kind="design").output)
    if verify and res.recommended is not None:
        payload["verification"] = _verify(conf, res, verify, seed, workers, out_path, json_out)
    if json_out:
        report.print_json(payload)
    else:
        _design_table(res, payload)
    if res.recommended is None:
        report.print_errors(res.notes[-1:])
        raise typer.Exit(1)
    ver = payload.get("verification")
    if ver is not None and not ver["ok"]:
        report.print_errors([f"verification: {ver['oscillating']} oscillating, {ver['unresolved']} unresolved, "
                             f"{ver['failed']} failed, {ver['above_bound']} above the bound, of {ver['points']} runs "
                             f"(see {ver['output']})"])
        raise typer.Exit(1)


def _verify(conf, res, n: int, seed: int, workers, out_path: Path, json_out: bool) -> dict:
    from .. import results
    from ..analysis import design as dz
    from ..sweep import runner
    from ..sweep import spec as spec_mod

    rec = res.recommended
    base = dz.verification_config(conf, rec)
    levels = dz.diagonal_levels(res.drift, n, seed)
    axes, factors = dz.verify_points(conf, rec, levels)
    spec = spec_mod.Spec([spec_mod.Axis(k, v, f"--verify ({k})") for k, v in axes], zip=True,
                         initial_conditions=dz.initial_states(conf), tail=None,
                         described={"verify": n, "seed": seed, "drift": res.drift, "levels": factors})
    spec_mod.validate(base, spec)
    sweep_path = out_path.with_name(out_path.stem + "-verify.h5")
    command_line = _command_line()

    def consolidate(table):
        results.write_sweep(sweep_path, base, table.columns, table.arrays(), table.wall_s,
                            table.file_attrs(spec, base), command_line)
        table.write_csv(sweep_path.with_suffix(".csv"))

    from .options import ignore_further_signals
    from .sweep import _sigterm_as_interrupt

    try:
        with _sigterm_as_interrupt(), report.sweep_progress_bar(enabled=not json_out) as progress:
            outcome = runner.run(base, spec, sweep_path, workers=workers, fresh=True, progress=progress,
                                 consolidate=consolidate)
    except runner.Interrupted as exc:  # the design file is written; the verification is not
        ignore_further_signals()
        o = exc.outcome
        report.print_errors([f"verification interrupted after {o.done} of {o.points} runs; the design ({out_path}) is "
                             "written, the verification is not: run the command again to verify (it starts over)"])
        raise typer.Exit(exc.exit_code) from None
    ver = dz.check_table(conf, rec, factors, outcome.table)
    return {"output": str(sweep_path), "csv": str(sweep_path.with_suffix(".csv")), **ver.as_dict(),
            "levels": len(factors), "initial_states": len(spec.ics(base)), "wall_s": outcome.wall_s}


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
        report.out.print(f"verification: {ver['points']} runs ({ver['levels']} friction levels x "
                         f"{ver['initial_states']} initial states): {ver['oscillating']} oscillating, "
                         f"{ver['unresolved']} unresolved, {ver['failed']} failed, {ver['above_bound']} above the "
                         f"bound; largest |x1| at rest {fmt(ver['max_error'], 5)} rad <= bound "
                         f"{fmt(ver['bound'], 5)} rad: {'passed' if ver['ok'] else 'FAILED'} ({ver['output']}, "
                         f"{ver['csv']})",
                         markup=False, soft_wrap=True)
    for key in ("output", "figure"):
        if key in payload:
            report.out.print(f"written {payload[key]}", markup=False, soft_wrap=True)
