"""The sweep journal (SQLite, append-only) and the output lock.

Beside ``OUT.h5`` a running sweep keeps ``OUT.journal.sqlite``: a ``meta``
table (the spec, the base config, their hashes, the number of points) and a
``points`` table with one row per finished point, committed as the point's
result reaches the runner. The journal is in WAL mode with ``synchronous =
NORMAL``: a committed point survives SIGINT, SIGKILL or any crash of the
process (an operating-system crash or power loss may lose the last commits,
never corrupt the file). The journal is removed once ``OUT.h5``, ``OUT.csv``
and ``OUT.md`` are written, so it exists only for an unfinished sweep.

``OUT.lock`` holds an exclusive ``flock`` while a sweep writes ``OUT.h5``; the
kernel releases it when the process dies, so a killed sweep never leaves a
stale lock.
"""

from __future__ import annotations

import errno
import fcntl
import json
import os
import socket
import sqlite3
import time
from pathlib import Path

import yaml

from ..errors import UserError

FORMAT = 1


def journal_path(output: Path) -> Path:
    return output.with_name(output.stem + ".journal.sqlite")


def lock_path(output: Path) -> Path:
    return output.with_name(output.stem + ".lock")


class OutputLock:
    """Exclusive lock on writing one sweep output (``flock`` on ``OUT.lock``)."""

    def __init__(self, output: Path):
        self.output = output
        self.path = lock_path(output)
        self.fd: int | None = None

    def acquire(self) -> OutputLock:
        self.path.parent.mkdir(parents=True, exist_ok=True)
        while True:
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                holder = os.pread(fd, 400, 0).decode(errors="replace").strip() or "another process"
                os.close(fd)
                raise UserError(f"{self.output}: another sweep is writing this output ({holder}); wait for it to "
                                f"finish or stop it, or choose another -o") from None
            # the file may have been removed by the previous holder between open and flock
            try:
                same = os.fstat(fd).st_ino == os.stat(self.path).st_ino
            except FileNotFoundError:
                same = False
            if same:
                break
            os.close(fd)
        os.ftruncate(fd, 0)
        stamp = time.strftime("%Y-%m-%dT%H:%M:%S")
        os.pwrite(fd, f"pid {os.getpid()} on {socket.gethostname()}, since {stamp}\n".encode(), 0)
        self.fd = fd
        return self

    def release(self, remove: bool = True) -> None:
        if self.fd is None:
            return
        if remove:
            try:
                self.path.unlink()
            except FileNotFoundError:
                pass
        os.close(self.fd)
        self.fd = None

    def __enter__(self):
        return self.acquire()

    def __exit__(self, *exc):
        self.release()


class Journal:
    """One sweep's finished points, durable as they arrive."""

    def __init__(self, path: Path):
        self.path = path
        self.db = sqlite3.connect(path, isolation_level=None, check_same_thread=False)
        self.db.execute("PRAGMA journal_mode=WAL")
        self.db.execute("PRAGMA synchronous=NORMAL")

    @classmethod
    def create(cls, path: Path, meta: dict) -> Journal:
        path.parent.mkdir(parents=True, exist_ok=True)
        journal = cls(path)
        with journal.db:
            journal.db.execute("BEGIN")
            journal.db.execute("CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT NOT NULL)")
            journal.db.execute("CREATE TABLE points (idx INTEGER PRIMARY KEY, row TEXT NOT NULL)")
            journal.db.executemany("INSERT INTO meta VALUES (?, ?)",
                                   [(k, json.dumps(v)) for k, v in {"format": FORMAT, **meta}.items()])
        return journal

    @classmethod
    def open(cls, path: Path) -> Journal:
        try:
            journal = cls(path)
            journal.meta()
        except sqlite3.DatabaseError as exc:
            raise UserError(f"{path}: not a readable sweep journal ({exc}); remove it or use --fresh") from None
        return journal

    def meta(self) -> dict:
        return {k: json.loads(v) for k, v in self.db.execute("SELECT key, value FROM meta")}

    def rows(self) -> dict[int, dict]:
        return {idx: json.loads(row) for idx, row in self.db.execute("SELECT idx, row FROM points")}

    def count(self) -> int:
        return self.db.execute("SELECT COUNT(*) FROM points").fetchone()[0]

    def add(self, rows: list[dict]) -> None:
        """Commit ``rows`` (one transaction): after this returns they survive a crash. A full disk (or the
        file-size limit) raises ``OSError`` naming the journal; the points committed before stay."""
        try:
            with self.db:
                self.db.execute("BEGIN")
                self.db.executemany("INSERT OR REPLACE INTO points VALUES (?, ?)",
                                    [(int(r["index"]), json.dumps(r, allow_nan=True)) for r in rows])
        except sqlite3.OperationalError as exc:
            if "full" not in str(exc) and "disk" not in str(exc):
                raise
            raise OSError(errno.ENOSPC, f"{exc}; the points committed before are kept, finish with --resume "
                          "once there is room", str(self.path)) from None

    def close(self) -> None:
        self.db.close()

    def remove(self) -> None:
        self.close()
        for suffix in ("", "-wal", "-shm"):
            try:
                Path(str(self.path) + suffix).unlink()
            except FileNotFoundError:
                pass


# ------------------------------------------------------------------ what changed


def _flat(data, prefix="") -> dict:
    if isinstance(data, dict):
        out = {}
        for k, v in data.items():
            out.update(_flat(v, f"{prefix}.{k}" if prefix else str(k)))
        return out
    return {prefix: data}


def _short(values) -> str:
    text = json.dumps(values)
    return text if len(text) <= 60 else text[:57] + "..."


def changes(old: dict, new: dict) -> list[str]:
    """What differs between two journals' metadata: base-config keys and spec parts, one line each."""
    out = []
    if old.get("config_sha256") != new.get("config_sha256"):
        a = _flat(yaml.safe_load(old.get("config_yaml") or "") or {})
        b = _flat(yaml.safe_load(new.get("config_yaml") or "") or {})
        for key in sorted(set(a) | set(b)):
            if a.get(key) != b.get(key):
                out.append(f"base config {key}: {_short(a.get(key))} -> {_short(b.get(key))}")
        if not out:
            out.append("base config: its source or text changed")
    if old.get("spec_sha256") != new.get("spec_sha256"):
        sa, sb = old.get("spec") or {}, new.get("spec") or {}
        axes_a, axes_b = dict(map(tuple, sa.get("axes", []))), dict(map(tuple, sb.get("axes", [])))
        for key in list(axes_a) + [k for k in axes_b if k not in axes_a]:
            va, vb = axes_a.get(key), axes_b.get(key)
            if va is None:
                out.append(f"sweep axis {key} added ({len(vb)} values)")
            elif vb is None:
                out.append(f"sweep axis {key} removed")
            elif va != vb:
                out.append(f"sweep axis {key}: {len(va)} values {_short(va)} -> {len(vb)} values {_short(vb)}")
        if [k for k in axes_a] != [k for k in axes_b] and set(axes_a) == set(axes_b):
            out.append("sweep axes: order changed")
        for key in ("zip", "tail"):
            if sa.get(key) != sb.get(key):
                out.append(f"sweep {key}: {sa.get(key)} -> {sb.get(key)}")
        ia, ib = sa.get("initial_conditions"), sb.get("initial_conditions")
        if ia != ib:
            out.append(f"sweep initial_conditions: {len(ia or [])} -> {len(ib or [])} initial states"
                       + (" (values changed)" if len(ia or []) == len(ib or []) else ""))
        if not out:
            out.append("sweep spec changed")
    return out
