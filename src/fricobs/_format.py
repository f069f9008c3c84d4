"""Numbers as text: the one formatter of values in rich tables, Markdown reports and the studies' prose, and
the one conversion of results into the JSON the commands print."""

from __future__ import annotations

import json
import math
from typing import Any


def plain(value: Any) -> Any:
    """``value`` as the JSON the commands print: non-finite floats become None, numpy values Python ones,
    tuples lists, keys strings (a fresh copy: changing it leaves ``value`` alone)."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k if isinstance(k, str) else json.dumps(plain(k)): plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    if hasattr(value, "tolist") and callable(value.tolist):  # numpy scalars and arrays
        return plain(value.tolist())
    return value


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
