"""Numbers as text: the one formatter of values in rich tables, Markdown reports and the studies' prose."""

from __future__ import annotations

import math


def fmt(value, digits: int = 6, *, decimals: int | None = None, unit: str = "", missing: str | None = None) -> str:
    """A value as text: ``-`` for none, yes/no for booleans, ``digits`` significant digits for floats.

    Parameters
    ----------
    value : object
        A float (numpy floats included) is formatted; ``None`` gives ``-``; anything else (an int, a
        string, a list) is ``str(value)``.
    digits : int
        Significant digits of a float (``format(value, ".{digits}g")``).
    decimals : int, optional
        Digits after the point instead (``format(value, ".{decimals}f")``).
    unit : str
        Appended after a space to a formatted number (``fmt(0.188, 3, unit="rad")`` is ``0.188 rad``), not
        to ``-``.
    missing : str, optional
        Shown for a NaN or infinite float (by default it is formatted: ``nan``, ``inf``), e.g. ``-`` for
        a table cell without a value.
    """
    if value is None:
        return "-"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        if missing is not None and not math.isfinite(value):
            return missing
        text = f"{value:.{decimals}f}" if decimals is not None else f"{value:.{digits}g}"
    else:
        text = str(value)
    return f"{text} {unit}" if unit else text
