"""The identification data files: one clear message (file, line, column) for every kind of bad data.

``--steady FILE.csv``: columns ``velocity`` (rad/s) and ``torque`` (Nm, the mean torque at that constant
velocity), one experiment a row. ``--breakaway FILE.csv``: columns ``direction`` (+1 or -1) and ``torque``
(Nm, the break-away torque of one ramp), optionally ``resolution`` (Nm, the torque step of the ramp
between two samples: the break-away torque is known to within it). Other columns are ignored; lines
starting with ``#`` and empty lines are skipped.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import UserError


@dataclass
class Steady:
    """Constant-velocity experiments: ``velocity`` rad/s, ``torque`` Nm, ``lines`` (1-based, per row)."""

    path: str
    velocity: np.ndarray
    torque: np.ndarray
    lines: np.ndarray


@dataclass
class Breakaway:
    """Break-away ramps: ``direction`` +1/-1, ``torque`` Nm, ``resolution`` Nm (0 when not given)."""

    path: str
    direction: np.ndarray
    torque: np.ndarray
    resolution: np.ndarray
    lines: np.ndarray


def _rows(path: Path, required: tuple[str, ...], optional: tuple[str, ...] = ()):
    """``(header, [(line, {column: text})])`` of a CSV file, refusing a missing file or column."""
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise UserError(f"{path}: no such file") from None
    except IsADirectoryError:
        raise UserError(f"{path}: is a directory, expected a CSV file") from None
    except UnicodeDecodeError:
        raise UserError(f"{path}: not a text (UTF-8) CSV file") from None
    except OSError as exc:
        raise UserError(f"{path}: cannot read ({exc.strerror or exc})") from None
    lines = [(i + 1, line) for i, line in enumerate(text.splitlines()) if line.strip() and
             not line.lstrip().startswith("#")]
    if not lines:
        raise UserError(f"{path}: empty file; expected a header line with the columns {', '.join(required)}")
    head_line, head = lines[0]
    header = [h.strip() for h in next(csv.reader([head]))]
    missing = [c for c in required if c not in header]
    if missing:
        raise UserError(f"{path}:{head_line}: missing column{'s' if len(missing) > 1 else ''} "
                        f"{', '.join(repr(m) for m in missing)}; the header has {', '.join(map(repr, header))} "
                        f"(expected {', '.join(required)})")
    wanted = [c for c in required + optional if c in header]
    index = {c: header.index(c) for c in wanted}
    out = []
    for number, line in lines[1:]:
        cells = next(csv.reader([line]))
        row = {}
        for c in wanted:
            if index[c] >= len(cells) or not cells[index[c]].strip():
                raise UserError(f"{path}:{number}: column {c!r}: missing value")
            row[c] = cells[index[c]].strip()
        out.append((number, row))
    if not out:
        raise UserError(f"{path}: no data rows after the header (line {head_line})")
    return out


def _number(path, line, column, text) -> float:
    try:
        value = float(text)
    except ValueError:
        raise UserError(f"{path}:{line}: column {column!r}: expected a number, got {text!r}") from None
    if not math.isfinite(value):
        raise UserError(f"{path}:{line}: column {column!r}: expected a finite number, got {text!r}")
    return value


def read_steady(path: str | Path) -> Steady:
    """Read constant-velocity experiments (see the module notes)."""
    path = Path(path)
    rows = _rows(path, ("velocity", "torque"))
    v, tq, ln = [], [], []
    for line, row in rows:
        vel = _number(path, line, "velocity", row["velocity"])
        if vel == 0.0:
            raise UserError(f"{path}:{line}: column 'velocity': 0 rad/s is on neither side; a constant-velocity "
                            "experiment needs a velocity above or below zero")
        v.append(vel)
        tq.append(_number(path, line, "torque", row["torque"]))
        ln.append(line)
    return Steady(str(path), np.array(v), np.array(tq), np.array(ln))


def read_breakaway(path: str | Path) -> Breakaway:
    """Read break-away torques (see the module notes)."""
    path = Path(path)
    rows = _rows(path, ("direction", "torque"), ("resolution",))
    d, tq, res, ln = [], [], [], []
    for line, row in rows:
        direction = _number(path, line, "direction", row["direction"])
        if direction not in (1.0, -1.0):
            raise UserError(f"{path}:{line}: column 'direction': expected +1 or -1, got {row['direction']!r}")
        torque = _number(path, line, "torque", row["torque"])
        if torque * direction <= 0.0:
            raise UserError(f"{path}:{line}: column 'torque': a break-away torque in direction {int(direction):+d} "
                            f"must have that sign, got {row['torque']!r}")
        r = _number(path, line, "resolution", row["resolution"]) if "resolution" in row else 0.0
        if r < 0.0:
            raise UserError(f"{path}:{line}: column 'resolution': expected a number >= 0, got {row['resolution']!r}")
        d.append(direction)
        tq.append(torque)
        res.append(r)
        ln.append(line)
    return Breakaway(str(path), np.array(d), np.array(tq), np.array(res), np.array(ln))


def write_csv(path: str | Path, header: tuple[str, ...], columns: list[np.ndarray], comment: str = "") -> Path:
    """Write a CSV file atomically (full double precision)."""
    from .._files import atomic_path

    path = Path(path)
    with atomic_path(path) as tmp:
        with open(tmp, "w", encoding="utf-8", newline="") as f:
            for line in comment.splitlines():
                f.write(f"# {line}\n")
            w = csv.writer(f, lineterminator="\n")
            w.writerow(header)
            for row in zip(*columns, strict=True):
                w.writerow([f"{int(x):+d}" if h == "direction" else str(int(x)) if h == "samples" else repr(float(x))
                        for h, x in zip(header, row, strict=True)])
    return path
