"""JUnit XML reports of sweep expectations and sweep comparisons, for CI systems to show as test results.

The file is the common subset that GitHub Actions (test-reporter actions), GitLab
(``artifacts:reports:junit``) and Jenkins (the JUnit plugin) read: a ``testsuites`` root holding one
``testsuite`` with ``name``, ``tests``, ``failures``, ``errors``, ``skipped`` and ``time``; each
``testcase`` has ``name``, ``classname`` and ``time``, and a failing one a ``failure`` element with
``message`` (one line) and ``type``, its text listing the points at fault.
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

from .._files import atomic_path


@dataclass
class Case:
    """One test case: ``failure`` is the one-line message (None: it passed), ``details`` the failure's text."""

    name: str
    classname: str
    failure: str | None = None
    details: str = ""
    time: float = 0.0


_NOT_XML = re.compile("[\x00-\x08\x0b\x0c\x0e-\x1f\ufffe\uffff]")


def _xml_text(text: str) -> str:
    """``text`` without the characters XML 1.0 cannot hold (ElementTree would write them as they are)."""
    return _NOT_XML.sub("?", str(text))


def document(suite: str, cases: list[Case], time: float = 0.0) -> ET.ElementTree:
    failures = sum(1 for c in cases if c.failure is not None)
    counts = {"tests": str(len(cases)), "failures": str(failures), "errors": "0", "skipped": "0",
              "time": f"{time:.3f}"}
    suite = _xml_text(suite)
    root = ET.Element("testsuites", {"name": suite, **counts})
    node = ET.SubElement(root, "testsuite", {"name": suite, **counts})
    for case in cases:
        element = ET.SubElement(node, "testcase", {"name": _xml_text(case.name), "classname": case.classname,
                                                   "time": f"{case.time:.3f}"})
        if case.failure is not None:
            failure = ET.SubElement(element, "failure", {"message": _xml_text(case.failure),
                                                         "type": "AssertionError"})
            failure.text = _xml_text(case.details or case.failure)
    ET.indent(root)
    return ET.ElementTree(root)


def write(path: str | Path, suite: str, cases: list[Case], time: float = 0.0) -> Path:
    """Write the report atomically (UTF-8, with an XML declaration)."""
    tree = document(suite, cases, time)
    with atomic_path(path) as tmp:
        tree.write(tmp, encoding="utf-8", xml_declaration=True)
    return Path(path)


def expectation_cases(outcomes: list, classname: str, failed_points: list[tuple[int, str]] = ()) -> list[Case]:
    """One case per rule (its violations in the failure), and one that every point finished."""
    from .expect import format_point

    cases = []
    for o in outcomes:
        name = f"sweep.expect[{o.rule.number}]: {o.rule.title()}"
        case = Case(name, classname)
        if o.violated:
            case.failure = (f"{o.violated} of {o.points} points violate {o.rule.describe()} "
                            f"({o.rule.location})")
            case.details = "\n".join(f"{format_point(i, values)}: {why}" for i, values, why in o.violations)
        cases.append(case)
    finished = Case("every point finished (no solver failure)", classname)
    if failed_points:
        finished.failure = f"{len(failed_points)} points failed"
        finished.details = "\n".join(f"point {i}: {message}" for i, message in failed_points)
    cases.append(finished)
    return cases


def comparison_cases(comparison, classname: str) -> list[Case]:
    """One case for the matching (points of one sweep only) and one per compared column."""
    from .expect import format_point

    a, b = Path(comparison.a.path).name, Path(comparison.b.path).name
    matched = Case("points in both sweeps", classname)
    if comparison.missing and not comparison.allow_missing:
        matched.failure = f"{len(comparison.only_a)} points only in {a}, {len(comparison.only_b)} only in {b}"
        matched.details = "\n".join([f"only in {a}: {format_point(i, v)}" for i, v in comparison.only_a]
                                    + [f"only in {b}: {format_point(i, v)}" for i, v in comparison.only_b])
    cases = [matched]
    for column in comparison.columns:
        case = Case(column.name, classname)
        if column.differ:
            how = "changed class" if column.name == "classification" else \
                f"differ beyond rtol {comparison.rtol:g} / atol {comparison.atol:g}"
            case.failure = f"{column.differ} of {column.compared} points {how}"
            case.details = "\n".join(f"{format_point(d.index_a, d.values)}: {a} {d.a}, {b} {d.b}"
                                     for d in column.differences)
        cases.append(case)
    return cases
