"""What every ``fricobs`` command shares: the app, the common options, the error handling."""

from __future__ import annotations

import functools
import signal
import sys
from pathlib import Path
from typing import Annotated, Optional

import typer
import typer.core

from .. import __version__, api, report
from .._files import Interrupted, interrupt_cause
from ..errors import RunError, UserError

WORKFLOW = ("identify", "validate", "simulate", "plot", "critical-gain", "equilibrium-set", "stability", "design",
            "lyapunov-regions", "continue", "sweep", "compare", "reproduce", "report")
"""The commands in the order a user meets them: check a config, run it, look at it, analyse it, run
families of it, reproduce the thesis (``fricobs --help`` lists them so; others follow)."""


class _WorkflowGroup(typer.core.TyperGroup):
    def list_commands(self, ctx):
        names = super().list_commands(ctx)
        return sorted(names, key=lambda n: (WORKFLOW.index(n) if n in WORKFLOW else len(WORKFLOW), n))


app = typer.Typer(
    name="fricobs",
    cls=_WorkflowGroup,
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


SIGNAL_EXIT = {signal.SIGINT: 130, signal.SIGTERM: 143}


def ignore_further_signals() -> None:
    """After the first SIGINT / SIGTERM has been taken: let a second one (``timeout`` signals the process and
    its group) not interrupt the message about the first."""
    for signum in SIGNAL_EXIT:
        signal.signal(signum, signal.SIG_IGN)


def _fail(kwargs, kind: str, lines: list[str], code: int, field: str | None = None, payload: dict | None = None):
    """One message per problem on stderr; with ``--json`` also one JSON object on stdout."""
    if kind == "interrupted":
        ignore_further_signals()
    if kwargs.get("json_out"):
        report.print_json(payload or {"error": {"kind": kind, "message": "\n".join(lines), "field": field}})
    report.print_errors(lines)
    raise typer.Exit(code) from None


def command(func):
    """Turn user errors into one message and exit 2, run failures into exit 1, and
    SIGINT / SIGTERM into exit 130 / 143 (nothing half written, see :mod:`fricobs._files`)."""

    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        try:
            return func(*args, **kwargs)
        except UserError as exc:
            field = exc.details[0].get("loc") or None if exc.details else None
            _fail(kwargs, "usage", exc.lines, exc.exit_code, field, getattr(exc, "json", None))
        except RunError as exc:
            _fail(kwargs, "run", [str(exc)], RunError.exit_code)
        except OSError as exc:  # the machine refused: a full disk, a file-size limit, a lost mount (exit 1)
            where = f"{exc.filename}: " if exc.filename else ""
            _fail(kwargs, "run", [f"{where}cannot write: {exc.strerror or exc}"], RunError.exit_code)
        except KeyboardInterrupt:
            _fail(kwargs, "interrupted", ["interrupted (SIGINT); files being written were left as they were"], 130)
        except Interrupted as exc:
            _interrupted(kwargs, exc)
        except SystemError as exc:  # a signal raised inside numba's dispatcher (_files.interrupt_cause)
            cause = interrupt_cause(exc)
            if cause is None:
                raise
            _interrupted(kwargs, cause)

    return wrapper


def _interrupted(kwargs, exc: BaseException):
    if isinstance(exc, Interrupted):
        _fail(kwargs, "interrupted", [f"interrupted ({exc}); files being written were left as they were"],
              SIGNAL_EXIT.get(exc.signum, 128 + exc.signum))
    _fail(kwargs, "interrupted", ["interrupted (SIGINT); files being written were left as they were"], 130)


def _terminate(signum, frame):
    raise Interrupted(signum)


def install_signal_handlers() -> None:
    """SIGTERM unwinds like SIGINT does (finally blocks run, temporary files go)."""
    signal.signal(signal.SIGTERM, _terminate)


def load_config(cfg: Optional[Path], sets: Optional[list[str]], one_link: Optional[str] = None):
    """Load and validate a config; ``one_link``: the name of a command that covers the one-link loop only, which
    refuses an arm with one message (exit 2)."""
    return api.load(cfg, sets or [], one_link=one_link)


def command_line() -> str:
    """The command line as typed, recorded in the files a command writes."""
    return "fricobs " + " ".join(sys.argv[1:])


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
