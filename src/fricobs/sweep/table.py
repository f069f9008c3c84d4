"""The sweep table: one row per point (docs/sweeps.md, 'What a sweep writes'), as CSV and Markdown.

Columns: ``index``, every swept key by its dotted name, ``ic`` (the initial
state's number), ``x0_1``, ``x0_2``, ``x0_3``, ``status`` (``done`` |
``failed``), ``classification`` (``rest_origin`` | ``rest_set`` | ``periodic``
| ``unresolved`` | ``failed``), ``x1_final``, ``xh_final``, ``e_final``,
``x1_max_abs`` (over the tail), ``steady_state_error``, ``period`` (empty unless
periodic), ``<name>_final`` of every other state (``x2_final``; ``z_final``, ``xh1_final``,
``q_final``, ``ua_final`` with further blocks), ``steps``, ``rhs_evals`` (-1 for a failed point), ``reason`` and
``tail_suggested`` (why a point is unresolved, and the tail that would resolve it; empty otherwise) and ``message`` (the
solver's, for a failed point). Everything in the table is a function of the
points' configs alone, so it is identical for any executor, worker count,
order of completion or interruption; the per-point wall time, which is not,
is kept apart (``wall_s``, in the HDF5 file's ``timing`` group).
"""

from __future__ import annotations

import csv
import io
import math
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .._files import atomic_path
from ..model import loop
from .spec import Spec
from .worker import CLASSES, COUNTERS, EXPLAINED, METRICS, state_columns


def ic_columns(n: int) -> tuple[str, ...]:
    """``ic`` (the initial state's number) and ``x0_1 .. x0_n``: the initial state as the config lists it."""
    return ("ic", *(f"x0_{k + 1}" for k in range(n)))
RESULT_COLUMNS = ("status", "classification", *METRICS, *COUNTERS, *EXPLAINED, "message")


@dataclass
class Table:
    """The consolidated sweep: ``columns`` in order, ``data`` one list per column, ``wall_s`` per point."""

    columns: list[str]
    data: dict[str, list]
    axes: list[str]
    wall_s: list[float]
    states: tuple[str, ...] = ("x1", "x2", "xh")  # the loop's states: x0_k is the k-th of them

    def __len__(self) -> int:
        return len(self.data["index"])

    def file_attrs(self, spec: Spec, base) -> dict:
        """The ``sweep`` group's attributes (:func:`fricobs.results.write_sweep`): swept keys, the expanded spec
        and the spec as written, counts, the tail and the loop's ``states`` (what ``x0_1 .. x0_n`` are)."""
        return {"axes": self.axes, "spec": spec.canonical(base), "spec_as_written": spec.described,
                "points": len(self), "failed": self.failed, "tail": spec.tail if spec.tail is not None else "",
                "states": list(self.states)}

    @property
    def failed(self) -> int:
        return sum(1 for s in self.data["status"] if s == "failed")

    def arrays(self) -> dict[str, np.ndarray]:
        """One numpy array per column (numbers as int64 or float64, text as ``str`` objects)."""
        out = {}
        for name in self.columns:
            values = self.data[name]
            if all(isinstance(v, int) and not isinstance(v, bool) for v in values):
                out[name] = np.asarray(values, dtype=np.int64)
            elif all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in values):
                out[name] = np.asarray(values, dtype=np.float64)
            else:
                out[name] = np.asarray([str(v) for v in values], dtype=object)
        return out

    def csv_text(self) -> str:
        buf = io.StringIO()
        writer = csv.writer(buf, lineterminator="\n")
        writer.writerow(self.columns)
        for i in range(len(self)):
            writer.writerow([_cell(self.data[c][i]) for c in self.columns])
        return buf.getvalue()

    def write_csv(self, path: Path) -> Path:
        with atomic_path(path) as tmp:
            tmp.write_text(self.csv_text())
        return Path(path)

    def write_markdown(self, path: Path, title: str, expectations: list | None = None) -> Path:
        with atomic_path(path) as tmp:
            tmp.write_text(markdown(self, title, expectations))
        return Path(path)


def _cell(value) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return ""
    if isinstance(value, float):
        return repr(value)
    return str(value)


def build(spec: Spec, base, rows: dict[int, dict]) -> Table:
    """The table of every point of ``spec`` from the journal's ``rows`` (by index); all must be there."""
    axes = spec.keys
    layout = loop.layout(base)
    finals = state_columns(layout)
    results_ = (*RESULT_COLUMNS[:2 + len(METRICS)], *finals, *RESULT_COLUMNS[2 + len(METRICS):])
    columns = ["index", *axes, *ic_columns(len(layout)), *results_]
    data = {c: [] for c in columns}
    wall = []
    ics = spec.ics(base)
    index = 0
    for combo in spec.combinations():
        for ic, x0 in enumerate(ics):
            row = rows[index]
            data["index"].append(index)
            for key, value in zip(axes, combo, strict=True):
                data[key].append(value)
            data["ic"].append(ic)
            for k, value in enumerate(x0):
                data[f"x0_{k + 1}"].append(float(value))
            for c in results_:
                data[c].append(row.get(c, math.nan) if c in finals else row[c])
            wall.append(float(row.get("wall_s", math.nan)))
            index += 1
    return Table(columns, data, list(axes), wall, layout.names)


# ------------------------------------------------------------------ Markdown summary


def _g(x) -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "-"
    return f"{x:.4g}" if isinstance(x, float) else str(x)


def markdown(table: Table, title: str, expectations: list | None = None) -> str:
    """Counts per classification, overall and per combination of swept values, with extents; with
    ``expectations`` (:class:`fricobs.sweep.expect.Outcome` per rule) a section of the rules and their
    violations."""
    from .attractors import group

    counts = Counter(table.data["classification"])
    lines = [f"# {title}", "", f"{len(table)} points, {table.failed} failed.", "",
             "| " + " | ".join(CLASSES) + " |", "|" + "---:|" * len(CLASSES),
             "| " + " | ".join(str(counts.get(c, 0)) for c in CLASSES) + " |", ""]
    groups = group(table)
    head = [*table.axes, "points", *CLASSES, "attractors", "max x1_max_abs", "periods"]
    lines += ["| " + " | ".join(head) + " |", "|" + "---:|" * len(head)]
    for g in groups:
        c = Counter(table.data["classification"][i] for i in g.rows)
        amps = [table.data["x1_max_abs"][i] for i in g.rows if not math.isnan(table.data["x1_max_abs"][i])]
        periods = sorted({round(a.period, 6) for a in g.attractors if a.period is not None})
        cells = [_g(v) for v in g.values] + [str(len(g.rows))] + [str(c.get(k, 0)) for k in CLASSES]
        cells += [str(len(g.attractors)), _g(max(amps) if amps else None),
                  ", ".join(f"{p:.4g}" for p in periods) or "-"]
        lines.append("| " + " | ".join(cells) + " |")
    failed = [i for i, s in enumerate(table.data["status"]) if s == "failed"]
    if failed:
        lines += ["", "## Failed points", "", "| index | message |", "|---:|---|"]
        lines += [f"| {table.data['index'][i]} | {table.data['message'][i].replace('|', '/')} |" for i in failed]
    if expectations:
        lines += _expectations(expectations)
    return "\n".join(lines) + "\n"


def _expectations(outcomes: list) -> list[str]:
    """The ``## Expectations`` section: one row per rule, then every violation (point, values, why)."""
    from .expect import format_point

    broken = sum(1 for o in outcomes if o.violated)
    lines = ["", "## Expectations", "", f"{len(outcomes)} rules, {broken} violated.", "",
             "| rule | where | must hold | points | violated |", "|---|---|---|---:|---:|"]
    for o in outcomes:
        lines.append(f"| {_md(o.rule.label)} | {_md(o.rule.where or 'every point')} | {_md(o.rule.requirement())} "
                     f"| {o.points} | {o.violated} |")
    if broken:
        lines += ["", "### Violations", "", "| rule | point | why |", "|---|---|---|"]
        lines += [f"| {_md(o.rule.label)} | {_md(format_point(i, values))} | {_md(why)} |"
                  for o in outcomes for i, values, why in o.violations]
    return lines


def _md(text: str) -> str:
    return str(text).replace("|", "/")
