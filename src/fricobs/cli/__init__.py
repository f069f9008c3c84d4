"""The ``fricobs`` command line: parse, call, print. No numerics here.

:mod:`.options` holds the app and what every command shares; each module
below registers its commands on it.
"""

from . import analysis, commands, continuation, report, sweep  # noqa: F401  (register the commands)
from .options import app, install_signal_handlers

__all__ = ["app", "main"]


def main():
    install_signal_handlers()
    app()
