"""Coexisting attractors by brute force: the points of one parameter value, grouped.

Points of one combination of swept values (differing only in the initial
state) reach the same attractor when they have the same classification and
matching steady-state extents: every ``rest_origin`` point is the origin;
``rest_set`` points rest in the one (connected) equilibrium set (5.8)-(5.10),
whatever the position in it; ``periodic`` points are one limit cycle when
``x1_max_abs`` and ``period`` agree within ``rtol``; ``unresolved`` points are
grouped by ``x1_max_abs`` alone; ``failed`` points form one group.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

RTOL = 1e-2


@dataclass
class Attractor:
    classification: str
    x1_max_abs: float  # the largest over its points
    x1_low: float  # range of x1_final over its points (rest states)
    x1_high: float
    period: float | None
    rows: list[int] = field(default_factory=list)  # row numbers in the table
    ics: list[int] = field(default_factory=list)  # initial-state numbers reaching it


@dataclass
class Group:
    values: tuple  # the swept values
    rows: list[int]
    attractors: list[Attractor]


def _close(a: float, b: float, rtol: float) -> bool:
    return abs(a - b) <= rtol * max(abs(a), abs(b), 1e-12)


def _match(att: Attractor, kind: str, amp: float, period: float | None, rtol: float) -> bool:
    if att.classification != kind:
        return False
    if kind in ("rest_origin", "rest_set", "failed"):
        return True
    if not _close(att.x1_max_abs, amp, rtol):
        return False
    return kind != "periodic" or _close(att.period, period, rtol)


def _num(value) -> float | None:
    value = float(value)
    return None if math.isnan(value) else value


def cluster(data: Mapping[str, Sequence], rows: list[int], rtol: float = RTOL) -> list[Attractor]:
    """The distinct attractors reached by table rows ``rows``, in order of first appearance."""
    found: list[Attractor] = []
    for i in rows:
        kind = str(data["classification"][i])
        amp = _num(data["x1_max_abs"][i])
        x1 = _num(data["x1_final"][i])
        period = _num(data["period"][i]) if kind == "periodic" else None
        amp = 0.0 if amp is None else amp
        att = next((a for a in found if _match(a, kind, amp, period, rtol)), None)
        if att is None:
            att = Attractor(kind, amp, x1 if x1 is not None else math.nan, x1 if x1 is not None else math.nan, period)
            found.append(att)
        att.x1_max_abs = max(att.x1_max_abs, amp)
        if x1 is not None:
            att.x1_low = x1 if math.isnan(att.x1_low) else min(att.x1_low, x1)
            att.x1_high = x1 if math.isnan(att.x1_high) else max(att.x1_high, x1)
        att.rows.append(i)
        att.ics.append(int(data["ic"][i]))
    return found


def group(table=None, *, data: Mapping[str, Sequence] | None = None, axes: Sequence[str] | None = None,
          rtol: float = RTOL) -> list[Group]:
    """Rows grouped by their swept values (a :class:`~fricobs.sweep.table.Table`, or ``data`` and ``axes``)."""
    if table is not None:
        data, axes = table.data, table.axes
    n = len(data["index"])
    order: dict[tuple, list[int]] = {}
    for i in range(n):
        key = tuple(_plain(data[a][i]) for a in axes)
        order.setdefault(key, []).append(i)
    return [Group(values, rows, cluster(data, rows, rtol)) for values, rows in order.items()]


def _plain(value):
    return value.item() if hasattr(value, "item") else value
