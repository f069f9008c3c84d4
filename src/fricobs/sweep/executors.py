"""Where sweep points run: in this process, a local process pool, or a Dask cluster.

Every executor takes batches of ``(index, overrides)`` and yields lists of
result rows as they finish, in any order; the runner journals them. What to
run (the spec) is apart from where it runs: each point's result depends only
on its own config, so the table is the same for every executor.
"""

from __future__ import annotations

import logging
import multiprocessing
import os
import sys
from collections.abc import Iterator
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool

from ..errors import RunError, UserError
from . import worker

Batch = list[tuple[int, dict]]


def cores() -> int:
    """Cores this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


class InProcess:
    """Run the points here, one after another; each point is reported as it finishes."""

    name = "in-process"

    def __init__(self, payload: tuple[str, str], tail: float | None):
        self.base = worker.base_config(*payload)
        self.tail = tail
        self.workers = 1
        worker.warm_up(self.base)  # kernel loading counts as start-up, not as the first point's time

    def run(self, batches: list[Batch]) -> Iterator[list[dict]]:
        for batch in batches:
            for index, overrides in batch:
                yield [worker.run_point(self.base, index, overrides, self.tail)]

    def close(self) -> None:
        pass


class ProcessPool:
    """A local pool of ``workers`` processes; the base config is sent once per worker.

    ``start_method``: ``fork`` (default on Linux: workers start at once with the
    compiled kernels already loaded), ``forkserver`` or ``spawn`` (each worker
    imports fricobs and loads the kernels from the disk cache, about a second).
    """

    name = "process pool"

    def __init__(self, payload: tuple[str, str], tail: float | None, workers: int, start_method: str | None = None,
                 inherited_fds: tuple[int, ...] = ()):
        if start_method is None:
            start_method = "fork" if sys.platform == "linux" else "spawn"
        self.workers = workers
        self.tail = tail
        if start_method == "fork":
            worker.warm_up(worker.base_config(*payload))
        self.pool = ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context(start_method),
                                        initializer=worker.init_pool_worker,
                                        initargs=(payload, os.getpid(), tuple(inherited_fds)))

    def run(self, batches: list[Batch]) -> Iterator[list[dict]]:
        pending = {self.pool.submit(worker.pool_batch, batch, self.tail) for batch in batches}
        while pending:
            finished, pending = wait(pending, return_when=FIRST_COMPLETED)
            for future in finished:
                try:
                    yield future.result()
                except BrokenProcessPool as exc:
                    raise RunError(f"a sweep worker process died ({exc}); the journal keeps every finished "
                                   "point: run the same command with --resume") from None

    def close(self) -> None:
        """Stop at once: pending batches are cancelled, running ones abandoned (not journaled)."""
        processes = list((getattr(self.pool, "_processes", None) or {}).values())
        self.pool.shutdown(wait=False, cancel_futures=True)
        for proc in processes:
            if proc.is_alive():
                proc.terminate()
        for proc in processes:
            proc.join(5)
        # let the pool's manager thread see its workers gone and close its wakeup pipe now: left running, it
        # races the interpreter's exit hook that writes to that pipe (a rare "Bad file descriptor" traceback
        # after an interrupted sweep)
        manager = getattr(self.pool, "_executor_manager_thread", None)
        if manager is not None:
            manager.join(5)
            if not manager.is_alive():
                # and a finished manager has nothing left to wake: drop it from the exit hook's list, whose
                # write to its (by then closed) wakeup pipe still printed that traceback now and then
                from concurrent.futures import process as futures_process

                getattr(futures_process, "_threads_wakeups", {}).pop(manager, None)


class Dask:
    """A Dask distributed cluster: ``tcp://HOST:PORT`` (its workers need fricobs installed) or
    ``local`` (a :class:`distributed.LocalCluster` of ``workers`` single-threaded processes)."""

    name = "dask"

    def __init__(self, payload: tuple[str, str], tail: float | None, scheduler: str, workers: int):
        try:
            from distributed import Client, LocalCluster
        except ImportError as exc:  # pragma: no cover - a dependency of fricobs
            raise UserError(f"--scheduler {scheduler}: dask.distributed is not available ({exc})") from None
        self.tail = tail
        self.cluster = None
        self.scheduler = scheduler
        # the client logs every failed reconnection with a traceback; fricobs says what happened itself
        logging.getLogger("distributed.client").setLevel(logging.CRITICAL)
        try:
            if scheduler == "local":
                self.cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                            dashboard_address=None, silence_logs=logging.ERROR)
                self.client = Client(self.cluster)
            else:
                self.client = Client(scheduler, timeout="10s")
        except (OSError, TimeoutError) as exc:
            self.close()
            raise UserError(f"--scheduler {scheduler}: cannot connect to the Dask scheduler ({exc})") from None
        self.workers = max(1, len(self.client.scheduler_info().get("workers", {})))
        self.payload = self.client.scatter(payload, broadcast=True)
        self.client.run(worker.warm_up_yaml, payload)  # kernels loaded on every worker: start-up, not run time

    def run(self, batches: list[Batch]) -> Iterator[list[dict]]:
        from distributed import as_completed

        futures = [self.client.submit(worker.run_batch_yaml, self.payload, batch, self.tail, pure=False)
                   for batch in batches]
        self._futures = futures
        for future in as_completed(futures):
            try:
                result = future.result()
            except Exception as exc:  # a lost scheduler cancels every future; a worker's failure is no point's
                raise RunError(f"--scheduler {self.scheduler}: the Dask cluster failed ({type(exc).__name__}: "
                               f"{str(exc).splitlines()[0]}); the journal keeps every finished point: run the same "
                               "command with --resume (on a cluster, or on local processes with --workers N)"
                               ) from None
            yield result

    def close(self) -> None:
        client = getattr(self, "client", None)
        if client is not None:
            for future in getattr(self, "_futures", ()):
                future.cancel()
            client.close()
        if self.cluster is not None:
            self.cluster.close()


def make(payload: tuple[str, str], tail: float | None, workers: int | None, scheduler: str | None = None,
         points: int | None = None, inherited_fds: tuple[int, ...] = ()):
    """The executor for ``--workers`` / ``--scheduler``: one worker runs in-process."""
    if workers is not None and workers < 1:
        raise UserError(f"--workers {workers}: expected at least 1")
    if scheduler:
        return Dask(payload, tail, scheduler, workers or cores())
    workers = workers or cores()
    if points is not None:
        workers = max(1, min(workers, points))
    if workers == 1:
        return InProcess(payload, tail)
    return ProcessPool(payload, tail, workers, inherited_fds=inherited_fds)


def batches(indices: list[int], workers: int, per_point: bool = False, size: int = 8) -> list[list[int]]:
    """Split ``indices`` into interleaved batches of about ``size`` points.

    Interleaving (batch ``j`` holds every ``n``-th point from ``j``) mixes cheap
    and expensive parts of the grid in every batch, so the last batches finish
    together; there are at least four batches per worker.
    """
    if per_point or not indices:
        return [[i] for i in indices]
    n = max(min(len(indices), 4 * workers), -(-len(indices) // size))
    return [indices[j::n] for j in range(n)]
