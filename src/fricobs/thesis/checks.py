"""The declarative pieces of a chapter: runs, checks, figures, and a check's outcome.

A :class:`Check` compares one thing the thesis prints (a number, or a qualitative finding such as
"persistent oscillation") with fricobs's value. Its status is

* ``agree`` / ``disagree``: compared within the stated tolerance; a disagreement carries the
  explanation ``why`` (with evidence computed from the runs), or in a reduced run (``--quick``) the
  check's ``quick_why``: what the shortened runs lack to reproduce the row;
* ``new``: the thesis leaves the question open (``expect is None``), fricobs answers it;
* ``pending``: fricobs cannot compute it yet (``pending`` names what is missing);
* ``unexplained``: fricobs disagrees and the check gives no reason (or its evidence failed);
* ``error``: the check itself failed (its fricobs value reads ``error: ...``).

The last two are :data:`FAILING`: the reports count them apart from the explained disagreements and
``fricobs reproduce`` / ``fricobs report`` exit 1 while any row is one of them.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from .._format import fmt

STATUSES = ("agree", "disagree", "new", "pending", "unexplained", "error")
FAILING = ("unexplained", "error")  # rows that make fricobs reproduce / report exit 1
UNEXPLAINED = "UNEXPLAINED: fricobs differs and the chapter gives no reason"
QUICK = "reduced run (--quick)"  # how the note of a row excused by its quick_why starts


@dataclass(frozen=True)
class Run:
    """One config of ``configs/thesis/`` run one way.

    ``kind``: ``simulate`` (every point of the config, a sweep config's list of initial states and axes
    included, simulated and kept as a trajectory), ``sweep`` (``fricobs sweep``), ``lyapunov``
    (``fricobs lyapunov-regions``), ``gain_map`` (``fricobs equilibrium-set --map``) or ``analysis``
    (``critical-gain``, ``stability``, ``equilibrium-set`` per point; nothing is written).
    ``sets``: ``--set`` overrides (a variant of the config); ``quick``: further overrides for
    ``--quick``; ``options``: kind-specific settings; ``figures``: ``(plot kind, label)`` pairs.
    """

    name: str
    config: str
    kind: str
    sets: tuple[str, ...] = ()
    quick: tuple[str, ...] = ()
    options: dict = field(default_factory=dict)
    figures: tuple[tuple[str, str], ...] = ()
    caption: str = ""


@dataclass(frozen=True)
class Figure:
    """A figure drawn from several runs: ``draw(outputs, path)`` writes ``path`` (a PNG)."""

    name: str
    label: str
    caption: str
    draw: Callable


@dataclass
class Value:
    """fricobs's value: ``value`` is compared, ``shown`` replaces its formatting, ``detail`` adds evidence."""

    value: Any
    shown: str = ""
    detail: str = ""


@dataclass(frozen=True)
class Check:
    """One row of a chapter's table: quantity | thesis | fricobs | agreement.

    ``expect``: the thesis's value as compared (a number, a bool or a string; ``None``: the thesis leaves
    it open); ``tol``: absolute tolerance for numbers, ``rel``: relative instead; ``basis``: why that
    tolerance (or how the comparison is made); ``why``: the explanation shown when fricobs disagrees,
    a string or ``why(outputs)``; ``get(outputs)`` returns a :class:`Value` (or a plain value).
    ``quick_why``: why a reduced run (``--quick``) cannot reproduce the row (what its shortened runs or fewer
    initial states lack); only a row that says so is excused in a reduced run, any other disagreement there
    is ``unexplained`` as in the full run.
    """

    item: str
    quantity: str
    thesis: str
    get: Callable | None = None
    expect: Any = None
    tol: float = 0.0
    rel: bool = False
    basis: str = ""
    why: str | Callable = ""
    pending: str = ""
    quick_why: str = ""


@dataclass
class Row:
    """An evaluated check, as the report prints it (and ``chapter.json`` stores it)."""

    item: str
    quantity: str
    thesis: str
    fricobs: str
    status: str
    note: str

    def as_dict(self) -> dict:
        return dict(self.__dict__)


@dataclass(frozen=True)
class Chapter:
    number: int
    title: str
    runs: tuple[Run, ...]
    checks: tuple[Check, ...]
    figures: tuple[Figure, ...] = ()
    intro: str = ""




def compare(check: Check, value) -> bool:
    """Whether fricobs's ``value`` agrees with ``check.expect`` within the tolerance."""
    expect = check.expect
    if isinstance(expect, bool) or isinstance(value, bool):
        return bool(value) == bool(expect) and isinstance(value, bool)
    if isinstance(expect, (int, float)):
        if value is None or not isinstance(value, (int, float)) or math.isnan(value):
            return False
        tol = check.tol * abs(expect) if check.rel else check.tol
        return abs(value - expect) <= tol
    return value == expect


def evaluate(check: Check, outputs) -> Row:
    """Evaluate ``check`` on a chapter's ``outputs`` (see :class:`fricobs.thesis.runner.Outputs`)."""
    if check.pending or check.get is None:
        return Row(check.item, check.quantity, check.thesis, "-", "pending", check.pending or "not computable")
    try:
        got = check.get(outputs)
    except Exception as exc:  # a broken check is reported in its row, not fatal for the chapter
        return Row(check.item, check.quantity, check.thesis, f"error: {type(exc).__name__}: {exc}", "error",
                   "the check itself failed (a bug in the chapter definition or a missing run)")
    val = got if isinstance(got, Value) else Value(got)
    shown = val.shown or fmt(val.value)
    if val.detail:
        shown += f" ({val.detail})"
    if check.expect is None:
        return Row(check.item, check.quantity, check.thesis, shown, "new", check.basis)
    if compare(check, val.value):
        return Row(check.item, check.quantity, check.thesis, shown, "agree", check.basis)
    status = "disagree"
    try:
        why = check.why(outputs) if callable(check.why) else check.why
    except Exception as exc:  # an explanation without its evidence explains nothing
        why, status = f"UNEXPLAINED: the explanation's evidence failed: {type(exc).__name__}: {exc}", "unexplained"
    if not why and check.quick_why and getattr(outputs, "quick", False):
        why = f"{QUICK}: {check.quick_why}; the full run decides this row"
    if not why:
        why, status = UNEXPLAINED, "unexplained"
    note = why
    if check.basis:
        note += f" [compared: {check.basis}]"
    return Row(check.item, check.quantity, check.thesis, shown, status, note)


def status_of(row) -> str:
    """A row's status (a :class:`Row`, or a stored dict: rows stored before ``unexplained`` and ``error`` were
    statuses of their own, both ``disagree``, are told apart by their note and value)."""
    if not isinstance(row, dict):
        return row.status
    status = row.get("status", "")
    if status == "disagree" and str(row.get("fricobs", "")).startswith("error:"):
        return "error"
    if status == "disagree" and str(row.get("note", "")).startswith("UNEXPLAINED"):
        return "unexplained"
    return status


def counts(rows: list[Row] | list[dict]) -> dict[str, int]:
    """Rows per status (every key of :data:`STATUSES`); ``rows``: :class:`Row` objects or stored dicts."""
    got = [status_of(r) for r in rows]
    return {s: got.count(s) for s in STATUSES}


def failing(rows: list[Row] | list[dict]) -> list:
    """The rows that are unexplained or errors (:data:`FAILING`)."""
    return [r for r in rows if status_of(r) in FAILING]
