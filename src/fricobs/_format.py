"""Table cells: the one formatter of values in rich tables and Markdown reports."""

from __future__ import annotations


def fmt(value, digits: int = 6) -> str:
    """A value as a table cell: ``-`` for none, yes/no for booleans, ``digits`` significant digits for floats."""
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return f"{value:.{digits}g}"
    return str(value)
