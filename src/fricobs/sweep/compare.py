"""Two sweep tables side by side (``fricobs compare A B``): the same points, the same results?

Points are matched by their swept values and initial state (``x0_1 .. x0_n``), not by index, so
sweeps whose axes differ still compare on their common points: on the keys both sweep (a key
swept by one only is reported). For every matched pair the classification must be the same and,
where it is, every metric column (``x1_final``, ``xh_final``, ``e_final``, ``x1_max_abs``,
``steady_state_error``, ``period``) must agree within ``|a - b| <= atol + rtol * max(|a|, |b|)``
(both empty counts as equal, one empty as a difference). Points of one sweep only make the sweeps
differ too, unless ``allow_missing``.

The defaults, ``rtol = 1e-6`` and ``atol = 1e-9`` (rad, rad/s, s), sit far above what a rerun
changes (nothing: a point depends on its config alone, so the same code gives the same bits) and
far below what a changed parameter does (a gain change of 1 % moves the rest positions and cycle
amplitudes by about 1e-3 to 1e-2); they leave room for the last digits of another platform's
floating point.
"""

from __future__ import annotations

import csv
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import UserError

RTOL = 1e-6
ATOL = 1e-9
SHOWN = 10  # differences listed per column


def _metrics() -> tuple[str, ...]:
    from .worker import METRICS  # here: the worker imports the engine, which a command line should load only to run

    return METRICS


def _needed() -> tuple[str, ...]:
    return ("index", "ic", "classification", *_metrics())


@dataclass
class Sweep:
    """A sweep table as read back: columns (lists), swept keys, number of initial-state columns."""

    path: str
    data: dict[str, list]
    axes: list[str]
    n_states: int

    def __len__(self) -> int:
        return len(self.data["index"])

    def point(self, i: int, keys: list[str]) -> dict:
        """Row ``i``'s values of ``keys`` and its initial state (how points are named in reports)."""
        return {k: self.data[k][i] for k in (*keys, *self.x0)}

    @property
    def x0(self) -> list[str]:
        return [f"x0_{k + 1}" for k in range(self.n_states)]


def _text(value) -> str:
    return value.decode() if isinstance(value, bytes) else str(value)


def _cell(text: str):
    """A CSV cell as the table held it: int, float (empty: NaN) or text."""
    if text == "":
        return math.nan
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


def _x0_count(columns) -> int:
    n = 0
    while f"x0_{n + 1}" in columns:
        n += 1
    return n


def load(path: str | Path) -> Sweep:
    """The sweep table of ``OUT.h5`` (via :func:`fricobs.results.read`) or ``OUT.csv``; :class:`UserError`
    for a file that is not one."""
    path = Path(path)
    if not path.is_file():
        raise UserError(f"{path}: no such file (expected a sweep's .h5 or .csv)")
    if path.suffix.lower() in (".h5", ".hdf5"):
        from .. import results  # the one h5py user

        try:
            stored = results.read(path)
        except OSError as exc:
            raise UserError(f"{path}: not a readable HDF5 file ({exc})") from None
        group = stored["groups"].get("sweep")
        if group is None:
            kind = stored["attrs"].get("kind", "unknown")
            raise UserError(f"{path}: not a sweep result (kind {kind}); compare takes the .h5 or .csv of "
                            "fricobs sweep")
        columns = json.loads(group["attrs"].get("columns") or "[]") or list(group["data"])
        data = {}
        for name in columns:
            values = group["data"][name].tolist()
            data[name] = [_text(v) if isinstance(v, (bytes, str)) else v for v in values]
        axes = json.loads(group["attrs"].get("axes") or "[]")
    elif path.suffix.lower() == ".csv":
        with open(path, newline="") as handle:
            rows = list(csv.reader(handle))
        if not rows:
            raise UserError(f"{path}: empty file, expected a sweep table")
        columns = rows[0]
        missing = [c for c in _needed() if c not in columns]
        if missing:
            raise UserError(f"{path}: not a sweep table: no column {', '.join(missing)}")
        bad = [k for k, row in enumerate(rows[1:], 2) if len(row) != len(columns)]
        if bad:
            raise UserError(f"{path}:{bad[0]}: {len(rows[bad[0] - 1])} cells, the header has {len(columns)}")
        data = {c: [_cell(row[k]) for row in rows[1:]] for k, c in enumerate(columns)}
        data["classification"] = [str(v) if v == v else "" for v in data["classification"]]
        axes = columns[1:columns.index("ic")]
    else:
        raise UserError(f"{path}: expected a sweep's .h5 or .csv file")
    missing = [c for c in _needed() if c not in data]
    if missing:
        raise UserError(f"{path}: not a sweep table: no column {', '.join(missing)}")
    return Sweep(str(path), data, list(axes), _x0_count(data))


# ------------------------------------------------------------------ matching


def _key_value(value):
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        value = float(value)
        return "nan" if math.isnan(value) else float(f"{value:.12g}")
    return str(value)


def _keys(sweep: Sweep, keys: list[str]) -> dict[tuple, int]:
    """Row number of each point by its matching key (the values of ``keys`` and the initial state)."""
    out: dict[tuple, int] = {}
    for i in range(len(sweep)):
        key = tuple(_key_value(v) for v in sweep.point(i, keys).values())
        if key in out:
            j = out[key]
            raise UserError(f"{sweep.path}: points {sweep.data['index'][j]} and {sweep.data['index'][i]} have the same "
                            f"values of {', '.join([*keys, *sweep.x0]) or 'their initial state'}, so the points cannot "
                            "be matched (the two sweeps do not sweep the same keys)")
        out[key] = i
    return out


def close(a: float, b: float, rtol: float, atol: float) -> bool:
    """``|a - b| <= atol + rtol * max(|a|, |b|)``; two NaNs are equal, one is not."""
    a, b = float(a), float(b)
    if math.isnan(a) or math.isnan(b):
        return math.isnan(a) and math.isnan(b)
    return abs(a - b) <= atol + rtol * max(abs(a), abs(b))


@dataclass
class Difference:
    index_a: int
    index_b: int
    values: dict  # the point's swept values and initial state
    a: object
    b: object


@dataclass
class Column:
    """One compared column: how many pairs, which differ."""

    name: str
    compared: int = 0
    differences: list[Difference] = field(default_factory=list)

    @property
    def differ(self) -> int:
        return len(self.differences)

    def largest(self) -> float | None:
        """The largest ``|a - b|`` among the differences (None: none, or only a value against none)."""
        gaps = [abs(d.a - d.b) for d in self.differences
                if isinstance(d.a, float) and isinstance(d.b, float) and not (math.isnan(d.a) or math.isnan(d.b))]
        return max(gaps) if gaps else None


@dataclass
class Comparison:
    a: Sweep
    b: Sweep
    rtol: float
    atol: float
    allow_missing: bool
    common_axes: list[str]
    pairs: int
    only_a: list[tuple[int, dict]]
    only_b: list[tuple[int, dict]]
    columns: list[Column]  # classification first, then the metrics

    @property
    def missing(self) -> int:
        return len(self.only_a) + len(self.only_b)

    @property
    def agree(self) -> bool:
        return all(c.differ == 0 for c in self.columns) and (self.allow_missing or self.missing == 0)

    def verdict(self) -> str:
        a, b = Path(self.a.path).name, Path(self.b.path).name
        if self.a.path != self.b.path and a == b:
            a, b = self.a.path, self.b.path
        changed = self.columns[0].differ
        metrics = sum(c.differ for c in self.columns[1:])
        missing = f"{len(self.only_a)} points only in {a}, {len(self.only_b)} only in {b}"
        if self.agree:
            extra = f" ({missing}, allowed)" if self.missing else ""
            return f"{a} and {b} agree: {self.pairs} common points, same classes and metrics{extra}"
        return (f"{a} and {b} differ: {changed} of {self.pairs} common points changed class, {metrics} metric "
                f"differences beyond rtol {self.rtol:g} / atol {self.atol:g}, {missing}")

    def as_json(self, shown: int = SHOWN) -> dict:
        def diff(d: Difference) -> dict:
            return {"index_a": d.index_a, "index_b": d.index_b, "values": _plain(d.values), "a": _plain(d.a),
                    "b": _plain(d.b)}

        return {
            "a": self.a.path, "b": self.b.path, "rtol": self.rtol, "atol": self.atol,
            "axes": {"a": self.a.axes, "b": self.b.axes, "common": self.common_axes},
            "points": {"a": len(self.a), "b": len(self.b), "common": self.pairs, "only_a": len(self.only_a),
                       "only_b": len(self.only_b)},
            "only_a": [{"index": i, "values": _plain(v)} for i, v in self.only_a[:shown]],
            "only_b": [{"index": i, "values": _plain(v)} for i, v in self.only_b[:shown]],
            "columns": {c.name: {"compared": c.compared, "differ": c.differ, "largest_difference": c.largest(),
                                 "first": [diff(d) for d in c.differences[:shown]]} for c in self.columns},
            "classification_changes": self.columns[0].differ,
            "metric_differences": sum(c.differ for c in self.columns[1:]),
            "allow_missing": self.allow_missing, "agree": self.agree, "verdict": self.verdict(),
        }


def _plain(value):
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    if isinstance(value, float) and math.isnan(value):
        return None
    return value


def compare(a: Sweep, b: Sweep, rtol: float = RTOL, atol: float = ATOL, allow_missing: bool = False) -> Comparison:
    """Match the points of ``a`` and ``b`` and compare their classes and metrics (see the module notes)."""
    if a.n_states != b.n_states:
        raise UserError(f"{a.path} has {a.n_states} initial-state columns, {b.path} {b.n_states}: sweeps of "
                        "different loops cannot be matched")
    common = [k for k in a.axes if k in b.axes]
    keys_a, keys_b = _keys(a, common), _keys(b, common)
    classes = Column("classification")
    metrics = [Column(m) for m in _metrics()]
    pairs = 0
    for key, i in keys_a.items():
        j = keys_b.get(key)
        if j is None:
            continue
        pairs += 1
        values = a.point(i, common)
        ia, ib = int(a.data["index"][i]), int(b.data["index"][j])
        ca, cb = a.data["classification"][i], b.data["classification"][j]
        classes.compared += 1
        if ca != cb:
            classes.differences.append(Difference(ia, ib, values, ca, cb))
            continue  # its metrics measure different things: the class change says it
        for column in metrics:
            va, vb = a.data[column.name][i], b.data[column.name][j]
            column.compared += 1
            if not close(va, vb, rtol, atol):
                column.differences.append(Difference(ia, ib, values, float(va), float(vb)))
    only_a = [(int(a.data["index"][i]), a.point(i, common)) for k, i in keys_a.items() if k not in keys_b]
    only_b = [(int(b.data["index"][j]), b.point(j, common)) for k, j in keys_b.items() if k not in keys_a]
    return Comparison(a, b, rtol, atol, allow_missing, common, pairs, only_a, only_b, [classes, *metrics])
