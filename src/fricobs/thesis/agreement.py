"""Whether a reproduction says, row by row, what its chapters declare (``make thesis-check``, CI).

``fricobs reproduce`` exits 1 only for ``unexplained`` and ``error`` rows. This is stricter: every row
of ``OUT/chapterN/chapter.json`` must have the status its :class:`~fricobs.thesis.checks.Check` declares
(:func:`expected`):

* ``new`` where the thesis leaves the question open (``expect is None``);
* ``disagree`` where the check gives the reason the thesis is wrong (``why``), with that reason as its
  note; in a reduced run also where the check says why a reduced run cannot reproduce it
  (``quick_why``), with the note of :data:`~fricobs.thesis.checks.QUICK`;
* ``agree`` everywhere else.

So a row that stops agreeing fails, and so does one that starts agreeing where the chapter says the
thesis is wrong (a stale explanation); ``pending``, ``unexplained`` and ``error`` rows never pass. The
rows must be the chapter's checks, in order, and the run full (or reduced, with ``--quick``).

``python -m fricobs.thesis.agreement [--quick] [OUT]`` (``OUT`` default ``results``) checks chapters 2
to 6, prints a line per chapter and every row that differs, and exits 1 if any does (or a chapter is
missing).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from . import chapters
from .checks import QUICK, UNEXPLAINED, Check, status_of


def expected(check: Check, quick: bool) -> str:
    """The status ``check``'s row must have in a full (or, ``quick``, a reduced) run."""
    if check.expect is None and not check.pending and check.get is not None:
        return "new"
    if check.why or (quick and check.quick_why):
        return "disagree"
    return "agree"


def row_problems(check: Check, row: dict, quick: bool) -> list[str]:
    """What is wrong with ``row`` (a stored row of ``chapter.json``) against its ``check``; empty: nothing."""
    want, got = expected(check, quick), status_of(row)
    where = f"{check.item}, {check.quantity}"
    value = f"thesis {row.get('thesis')}, fricobs {row.get('fricobs')}"
    if got != want:
        return [f"{where}: {got}, declared {want} ({value}; note: {row.get('note', '')})"]
    if want != "disagree":
        return []
    note = str(row.get("note", ""))
    excused = quick and not check.why  # a reduced run's excuse, not the thesis's error
    if not note or note.startswith(UNEXPLAINED) or note.startswith(QUICK) != excused:
        reason = "the reduced run's reason (quick_why)" if excused else "the thesis-is-wrong reason (why)"
        return [f"{where}: the disagreement is not noted with {reason} ({value}; note: {note})"]
    return []


def chapter_problems(out: Path, number: int, quick: bool = False) -> list[str]:
    """Every problem of ``out/chapterN/chapter.json`` against chapter ``number``'s declared rows."""
    chapter = chapters.get(number)
    path = Path(out) / f"chapter{number}" / "chapter.json"
    try:
        data = json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        return [f"chapter {number}: no readable {path} ({type(exc).__name__}: {exc})"]
    problems = []
    if bool(data.get("quick")) != quick:
        run = "reduced (--quick)" if data.get("quick") else "full"
        problems.append(f"chapter {number}: {path} is a {run} run, {'reduced' if quick else 'full'} expected")
    rows = data.get("rows", [])
    declared = [(c.item, c.quantity) for c in chapter.checks]
    stored = [(r.get("item"), r.get("quantity")) for r in rows]
    if stored != declared:
        missing = [q for _, q in declared if q not in {s for _, s in stored}]
        extra = [q for _, q in stored if q not in {d for _, d in declared}]
        problems.append(f"chapter {number}: the rows are not the chapter's checks in order (missing: {missing}; "
                        f"not declared: {extra})")
    by_quantity = {r.get("quantity"): r for r in rows}
    for check in chapter.checks:
        row = by_quantity.get(check.quantity)
        if row is not None:
            problems += [f"chapter {number}, {p}" for p in row_problems(check, row, quick)]
    return problems


def check(out: Path, numbers=chapters.NUMBERS, quick: bool = False, say=print) -> list[str]:
    """:func:`chapter_problems` of every chapter in ``numbers``; ``say`` gets a line per chapter."""
    problems = []
    for n in numbers:
        found = chapter_problems(out, n, quick)
        problems += found
        say(f"chapter {n}: " + (f"{_rows(len(found))} not as declared" if found else
                                f"{_rows(len(chapters.get(n).checks))} as declared"))
    return problems


def _rows(n: int) -> str:
    return f"{n} row" if n == 1 else f"{n} rows"


def main(argv: list[str] | None = None) -> int:
    args = list(sys.argv[1:] if argv is None else argv)
    quick = "--quick" in args
    args = [a for a in args if a != "--quick"]
    if len(args) > 1 or any(a.startswith("-") for a in args):
        print("usage: python -m fricobs.thesis.agreement [--quick] [OUT]", file=sys.stderr)
        return 2
    out = Path(args[0] if args else "results")
    problems = check(out, quick=quick)
    for p in problems:
        print(f"error: {p}", file=sys.stderr)
    if problems:
        print(f"{len(problems)} problem{'' if len(problems) == 1 else 's'}: not every row is as its chapter "
              "declares", file=sys.stderr)
        return 1
    print(f"every row of {out} is as its chapter declares ({'reduced' if quick else 'full'} run)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
