"""``REPORT.md`` of the studies: Markdown tables, one section per study, the thesis-against-virtual summary.

Each study states what it compares with the thesis as :class:`fricobs.thesis.checks.Check` rows, read
off its findings (``check.get(findings)``) and evaluated by :func:`fricobs.thesis.checks.evaluate`, as
the chapters of ``fricobs reproduce`` are; the summary prints them as thesis observation | virtual
experiment | agree?.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

from .. import __version__
from .._format import fmt
from ..thesis.checks import Check, Row, evaluate
from .common import COMMAND, Q


def table(header: list[str], rows: list[list], align: str | None = None) -> list[str]:
    """A Markdown table: the header, the alignment row (default ``---|`` per column) and the rows."""
    align = align or ("---|" * len(header))
    return ["| " + " | ".join(header) + " |", "|" + align] + ["| " + " | ".join(str(c) for c in r) + " |"
                                                              for r in rows]


def rel(path: Path, out: Path) -> str:
    """``path`` relative to the report's folder ``out``, as the report links it."""
    return path.relative_to(out).as_posix()


@dataclass
class Section:
    """One study's part of the report.

    ``lines``: its Markdown; ``figures``: the figures written; ``checks``: its comparisons with the thesis,
    each with its evaluated row; ``findings``: the numbers the lines and the checks state (the study's
    ``Findings``); ``seconds``: its run time.
    """

    title: str
    lines: list[str]
    figures: list[Path]
    checks: list[tuple[Check, Row]] = field(default_factory=list)
    findings: object = None
    seconds: float = 0.0


def checked(checks: list[Check], findings) -> list[tuple[Check, Row]]:
    """Every check evaluated on ``findings``."""
    return [(c, evaluate(c, findings)) for c in checks]


def agreement(check: Check, row: Row) -> str:
    """The summary's "agree?" cell: ``yes`` (``yes: BASIS`` when the check states one) when the virtual
    experiment agrees, else the check's ``why`` (``partly``, ``no``) or the row's note."""
    if row.status == "agree":
        return f"yes: {check.basis}" if check.basis else "yes"
    return check.why if isinstance(check.why, str) and check.why else row.note


def summary(sections: list[Section]) -> list[str]:
    """The thesis-against-virtual table of every section's checks."""
    rows = [[row.thesis, row.fricobs, agreement(check, row)] for s in sections for check, row in s.checks]
    return table(["thesis observation", "virtual experiment", "agree?"], rows)


def markdown(sections: list[Section], out: Path, seconds: float, quick: bool) -> str:
    """The Markdown of ``REPORT.md``: setup, the thesis-against-virtual summary, one section per study."""
    lines = ["# Virtual experiments of thesis chapter 6 on the sampled-data loop", "",
             f"fricobs {__version__}, `{COMMAND} --out {out.as_posix()}{' --quick' if quick else ''}`"
             f" (`make experiments`), {fmt(seconds, decimals=0, unit='s')}."
             + (" **Quick run: reduced axes, short runs.**" if quick else ""), "",
             "Setup shared by all studies (thesis chapter 6): one-link robot J = 0.026, the asymmetric friction of "
             "Table 2.1 (positive Fs 0.5735, Fc 0.3990, vs 0.0688, b 0.0828; negative Fs 0.5123, Fc 0.3887, "
             "vs 0.0817, b 0.0790; beta 1; L_c+ = 94.4, L_c- = 55.07) with the non-smooth model and exact "
             "stick/slip (`treatment: event`), n1 = 0.4, n2 = 0.02, observer b = mean of the two sides. The "
             "digital loop (docs/model.md, 'The sampled-data loop'): zero-order-hold observer, torque held between "
             "samples, "
             f"encoder {fmt(Q)} rad per count at the link. The thesis gives no sample rate for its dSPACE board: "
             "1 kHz is taken as the nominal rate, 250 Hz and 4 kHz bracket it. Noise, where used, is white "
             f"with a standard deviation of one count ({fmt(Q, unit='rad')}), seed 0.", "",
             "## Thesis against virtual experiment", ""]
    lines += summary(sections)
    for s in sections:
        lines += ["", f"## {s.title}", "", *s.lines, ""]
        lines += [f"![{p.stem}]({rel(p, out)})" for p in s.figures]
        lines += ["", f"({fmt(s.seconds, decimals=1, unit='s')})"]
    return "\n".join(lines) + "\n"


def write(sections: list[Section], out: Path, seconds: float, quick: bool) -> Path:
    """Write ``out/REPORT.md``; returns its path."""
    path = Path(out) / "REPORT.md"
    path.write_text(markdown(sections, Path(out), seconds, quick))
    return path


# ----------------------------------------------------------------- studies of questions (make adaptive, make arm)


@dataclass
class Answer:
    """One question of a study of questions: its answer (a sentence with the numbers), the Markdown lines of
    its evidence and its figures."""

    name: str
    question: str
    answer: str
    evidence: list[str]
    figures: list[Path]


def questions_markdown(title: str, command: str, about: str, answers: list[Answer], out: Path, seconds: float,
                       quick: bool) -> str:
    """A study's REPORT.md: how it was written, the question | answer | evidence table, one section per answer."""
    lines = [f"# {title}", "",
             f"Written by `{command} --out {out.as_posix()}{' --quick' if quick else ''}` (fricobs {__version__}) in "
             f"{fmt(seconds, 3)} s. {about}", "", "| question | answer | evidence |", "|---|---|---|"]
    for a in answers:
        lines.append(f"| {a.question} | {a.answer} | [{a.name}](#{a.name}) |")
    for a in answers:
        lines += ["", f"## {a.name}", "", a.question, "", a.answer, "", *a.evidence, ""]
        lines += [f"![{p.stem}]({rel(p, out)})" for p in a.figures]
    return "\n".join(lines) + "\n"


def run_questions(studies: dict, names, out: Path, quick: bool, progress, title: str, command: str,
                  about: str) -> Path:
    """Answer the questions ``names`` (each ``studies[name](out, quick) -> Answer``) and write ``out/REPORT.md``
    (:func:`questions_markdown`); returns its path."""
    from .._files import write_files

    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    answers = []
    for name in names:
        progress(f"{name} ...")
        answers.append(studies[name](out, quick))
    path = out / "REPORT.md"
    write_files({path: questions_markdown(title, command, about, answers, out, time.perf_counter() - t0, quick)})
    return path
