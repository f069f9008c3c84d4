"""A sweep start to finish: lock, journal, run the missing points, consolidate.

:func:`run` never writes HDF5 itself (the numerics do not import h5py): the
caller passes ``consolidate(table)``, which writes ``OUT.h5``, ``OUT.csv`` and
``OUT.md``; only after it returns is the journal removed. Rules for an
existing journal of the same output (``OUT.journal.sqlite``):

* ``--resume``: the journal's spec and base config must equal this sweep's
  (otherwise refused, saying what changed); only the missing points run. No
  journal: every point runs.
* ``--fresh``: the journal is discarded and every point runs.
* neither: refused (an interrupted sweep's finished points are never
  discarded silently), suggesting ``--resume`` or ``--fresh``.
"""

from __future__ import annotations

import hashlib
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from .. import __version__
from .._files import interrupt_cause
from ..errors import UserError
from . import executors
from .journal import Journal, OutputLock, changes, journal_path
from .spec import Spec, canonical_json
from .table import Table, build


@dataclass
class Outcome:
    """What one ``fricobs sweep`` call did (the ``--json`` contract keys first)."""

    output: Path
    points: int  # in the sweep
    done: int  # finished, over all calls
    ran: int  # computed in this call
    failed: int
    wall_s: float  # running the points in this call (executor start-up excluded)
    startup_s: float = 0.0  # starting the executor (pool, cluster, connection)
    executor: str = ""
    workers: int = 0
    resumed: int = 0  # points taken from the journal
    table: Table | None = None

    def as_json(self) -> dict:
        return {"output": str(self.output), "points": self.points, "done": self.done, "ran": self.ran,
                "failed": self.failed, "wall_s": self.wall_s, "startup_s": self.startup_s,
                "executor": self.executor, "workers": self.workers, "resumed": self.resumed}


class Interrupted(Exception):
    """SIGINT (or SIGTERM) during a sweep: the journal holds every point finished so far."""

    exit_code = 130

    def __init__(self, outcome: Outcome):
        self.outcome = outcome
        super().__init__(f"interrupted: {outcome.done} of {outcome.points} points are in the journal "
                         f"{journal_path(outcome.output)}; run the same command with --resume to finish")


def metadata(base, spec: Spec, output: Path) -> dict:
    text = base.to_yaml()
    canonical = spec.canonical(base)
    return {"spec": canonical, "spec_sha256": hashlib.sha256(canonical_json(canonical).encode()).hexdigest(),
            "config_yaml": text, "config_sha256": hashlib.sha256(text.encode()).hexdigest(),
            "config_source": base.source, "points": spec.count(base), "output": str(output),
            "fricobs_version": __version__}


def _open_journal(path: Path, meta: dict, output: Path, resume: bool, fresh: bool, notify) -> Journal:
    if not path.exists():
        if resume:
            notify(f"{output}: no journal to resume ({path.name}); running every point")
        return Journal.create(path, meta)
    if fresh:
        Journal.open(path).remove()
        notify(f"{output}: discarded the earlier journal {path.name} (--fresh)")
        return Journal.create(path, meta)
    journal = Journal.open(path)
    old = journal.meta()
    diff = changes(old, meta)
    if resume:
        if diff:
            journal.close()
            raise UserError([f"{output}: cannot resume: the journal {path} was written by a different sweep; what "
                             "changed since:"] + [f"  {line}" for line in diff]
                            + ["  undo the change to resume, or use --fresh to discard the journal and start over"])
        return journal
    done, total = journal.count(), old.get("points", "?")
    journal.close()
    what = "the same sweep" if not diff else "a different sweep (" + "; ".join(diff[:3]) + ")"
    raise UserError(f"{output}: the journal {path} of an unfinished sweep exists, {done} of {total} points done, "
                    f"for {what}: add --resume to finish it, or --fresh to discard it (or remove the file)")


def run(base, spec: Spec, output: str | Path, *, workers: int | None = None, scheduler: str | None = None,
        resume: bool = False, fresh: bool = False, progress: Callable[[int, int], None] | None = None,
        notify: Callable[[str], None] | None = None, consolidate: Callable[[Table], None] | None = None,
        batch_size: int = 8) -> Outcome:
    """Run (or finish) the sweep ``spec`` over ``base`` writing ``output``; see the module notes.

    ``progress(done, total)`` is called as points finish. Raises
    :class:`Interrupted` on KeyboardInterrupt (the journal is intact) and
    :class:`~fricobs.errors.UserError` for a locked output or a journal conflict.
    """
    output = Path(output)
    notify = notify or (lambda msg: None)
    points = spec.points(base)
    n = len(points)
    meta = metadata(base, spec, output)
    lock = OutputLock(output).acquire()
    try:
        journal = _open_journal(journal_path(output), meta, output, resume, fresh, notify)
        rows = journal.rows()
        missing = [i for i in range(n) if i not in rows]
        outcome = Outcome(output, n, len(rows), 0, 0, 0.0, resumed=len(rows))
        if progress:
            progress(len(rows), n)
        if missing:
            try:
                _execute(base, spec, points, missing, rows, journal, outcome, workers, scheduler, lock, progress,
                         batch_size)
            except (KeyboardInterrupt, SystemError) as exc:
                if interrupt_cause(exc) is None:
                    raise
                journal.close()
                raise Interrupted(outcome) from None
        table = build(spec, base, rows)
        outcome.table = table
        outcome.failed = table.failed
        if consolidate is not None:
            consolidate(table)
        journal.remove()
        return outcome
    finally:
        lock.release()


def _execute(base, spec, points, missing, rows, journal, outcome, workers, scheduler, lock, progress, batch_size):
    payload = (base.to_yaml(), base.source)
    t0 = time.perf_counter()
    executor = executors.make(payload, spec.tail, workers, scheduler, len(missing), inherited_fds=(lock.fd,))
    outcome.executor, outcome.workers = executor.name, executor.workers
    t1 = time.perf_counter()
    outcome.startup_s = t1 - t0
    try:
        groups = executors.batches(missing, executor.workers, per_point=isinstance(executor, executors.InProcess),
                                   size=batch_size)
        work = [[(i, points[i]) for i in group] for group in groups]
        for result in executor.run(work):
            journal.add(result)
            for row in result:
                rows[row["index"]] = row
            outcome.ran += len(result)
            outcome.done += len(result)
            outcome.wall_s = time.perf_counter() - t1
            if progress:
                progress(outcome.done, outcome.points)
    finally:
        executor.close()
