"""What every ``fricobs`` command shares: the app, the common options, the error handling."""

from __future__ import annotations

import functools
from pathlib import Path
from typing import Annotated, Optional

import typer

from .. import __version__, report
from .. import config as config_mod
from ..errors import RunError, UserError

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
OutOpt = Annotated[Optional[Path], typer.Option("-o", "--output", help="HDF5 result file.")]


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


def load_config(cfg: Optional[Path], sets: Optional[list[str]]):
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
