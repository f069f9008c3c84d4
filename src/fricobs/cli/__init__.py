"""The ``fricobs`` command line: parse, call, print. No numerics here.

:mod:`.options` holds the app and what every command shares; each module
below registers its commands on it.
"""

from . import analysis, commands, compare, continuation, identify, report, sweep  # noqa: F401  (register the commands)
from .options import app, install_signal_handlers

__all__ = ["app", "main"]


def _is(exc: BaseException, name: str) -> bool:
    """``exc`` is click's ``name`` exception (typer may vendor click under another module)."""
    return any(cls.__name__ == name for cls in type(exc).__mro__)


def main():
    """The console script: one-line usage errors (exit 2), with ``--json`` also as a JSON object."""
    import sys

    from .. import report as messages

    install_signal_handlers()
    try:
        code = app(standalone_mode=False)
    except Exception as exc:
        if _is(exc, "NoArgsIsHelpError"):
            exc.show()
            code = exc.exit_code
        elif _is(exc, "UsageError"):
            ctx = getattr(exc, "ctx", None)
            where = f"{ctx.command_path}: " if ctx is not None else ""
            message = f"{where}{exc.format_message()} (see --help)"
            if "--json" in sys.argv[1:]:
                messages.print_json({"error": {"kind": "usage", "message": message, "field": None}})
            messages.print_errors([message])
            code = exc.exit_code
        elif _is(exc, "Abort"):  # Ctrl-C outside a command (e.g. during start-up)
            messages.print_errors(["interrupted (SIGINT)"])
            code = 130
        else:
            raise
    leave(code if isinstance(code, int) else 0)


def leave(code: int) -> None:
    """End the process with ``code``, skipping the interpreter's teardown when nothing needs it.

    Freeing numba's and LLVM's objects module by module at exit takes about 0.3 s of a warm command
    (a third of ``fricobs simulate``; measured with and without, ``bench/cold_start.py``), and nothing
    of it matters once the command is done: its files are written and renamed, the ``atexit``
    handlers (logging, h5py, Dask) run here first, and the streams are flushed. A process that still
    has a non-daemon thread running exits the usual way, which waits for it.
    """
    import atexit
    import os
    import sys
    import threading

    if any(t.is_alive() and not t.daemon for t in threading.enumerate() if t is not threading.main_thread()):
        sys.exit(code)
    atexit._run_exitfuncs()
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)
