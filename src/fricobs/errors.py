"""Errors that reach the user as one clear message and exit code 2."""

from __future__ import annotations


class UserError(Exception):
    """Bad usage or an invalid config: printed without a traceback, exit 2.

    ``lines`` holds one self-contained message per problem.
    """

    exit_code = 2

    def __init__(self, lines: str | list[str], details: list[dict] | None = None):
        self.lines = [lines] if isinstance(lines, str) else list(lines)
        self.details = details or [{"loc": "", "msg": m} for m in self.lines]
        super().__init__("\n".join(self.lines))


class RunError(Exception):
    """A run that failed (for example a solver failure): exit 1."""

    exit_code = 1
