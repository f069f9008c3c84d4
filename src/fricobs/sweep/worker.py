"""One sweep point, and batches of them, as run inside any executor.

A point's result depends only on its own config (the base config with the
point's overrides): never on the batch it ran in, the worker or the order.
Workers get the base config once, as its resolved YAML, and build each point
with :func:`fricobs.config.override` (no YAML, no process start per point).
"""

from __future__ import annotations

import hashlib
import math
import os
import signal
import threading
import time

from .. import config, experiment
from ..errors import RunError, UserError

METRICS = ("x1_final", "xh_final", "e_final", "x1_max_abs", "steady_state_error", "period")


def state_columns(layout) -> tuple[str, ...]:
    """``<name>_final`` of every state the metrics do not already give (x2, and z, xh1, q, ua of further
    blocks): the final state by name (docs/model.md, 'State layout')."""
    return tuple(f"{n}_final" for n in layout.names if f"{n}_final" not in METRICS)
COUNTERS = ("steps", "rhs_evals")
EXPLAINED = ("reason", "tail_suggested")
"""Why a point is ``unresolved`` and the tail that would resolve it (empty otherwise; not compared by
``fricobs compare``, so tables written before these columns existed still compare)."""
CLASSES = ("rest_origin", "rest_set", "periodic", "unresolved", "failed")
"""The classes a sweep point can get (the table's ``classification`` column)."""

_BASES: dict[str, config.Config] = {}
_CURRENT: list = []  # the process pool's base config (set by init_pool_worker)


def base_config(yaml_text: str, source: str) -> config.Config:
    """The base config from its resolved YAML, parsed once per process."""
    key = hashlib.sha256((source + "\0" + yaml_text).encode()).hexdigest()
    if key not in _BASES:
        _BASES[key] = config.loads(yaml_text, source)
    return _BASES[key]


def run_point(base, index: int, overrides: dict, tail: float | None) -> dict:
    """Run one point; a solver failure is a result (``status: failed``), not an exception."""
    t0 = time.perf_counter()
    try:
        run = experiment.run(config.override(base, overrides), tail=tail, detail=False)
    except (RunError, UserError) as exc:
        return {"index": index, "status": "failed", "classification": "failed",
                **{k: math.nan for k in METRICS}, **{k: -1 for k in COUNTERS}, "reason": "",
                "tail_suggested": math.nan, "message": str(exc).replace("\n", "; "), "wall_s": time.perf_counter() - t0}
    st, traj = run.steady, run.trajectory
    row = {"index": index, "status": "done", "classification": st.classification}
    for k in METRICS:
        value = getattr(st, k)
        row[k] = math.nan if value is None else float(value)
    for name in traj.layout.names:
        if f"{name}_final" not in METRICS:
            row[f"{name}_final"] = traj.layout.final(traj.x, name)
    row.update(steps=int(traj.stats["steps"]), rhs_evals=int(traj.stats["rhs_evals"]), reason=st.reason or "",
               tail_suggested=math.nan if st.tail_suggested is None else float(st.tail_suggested), message="",
               wall_s=float(traj.wall_s))
    return row


def warm_up(base) -> None:
    """Load (or compile) the base config's kernels: a forked worker then inherits them."""
    try:
        experiment.run(config.override(base, {"simulation.t_end": 1e-3}))
    except (RunError, UserError):
        pass


def warm_up_yaml(payload: tuple[str, str]) -> None:
    warm_up(base_config(*payload))


def run_batch(base, batch: list[tuple[int, dict]], tail: float | None) -> list[dict]:
    return [run_point(base, i, overrides, tail) for i, overrides in batch]


def run_batch_yaml(payload: tuple[str, str], batch: list[tuple[int, dict]], tail: float | None) -> list[dict]:
    """A batch on a worker that gets the base config as ``(yaml, source)`` (Dask)."""
    return run_batch(base_config(*payload), batch, tail)


# ------------------------------------------------------------------ process-pool workers


def init_pool_worker(payload: tuple[str, str], parent: int, inherited_fds: tuple[int, ...] = ()) -> None:
    """Process-pool initializer: parse the base config once, leave SIGINT to the parent,
    drop file descriptors inherited by ``fork`` (the output lock), exit if the parent dies."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)  # a forked worker inherits the parent's handler
    for fd in inherited_fds:
        try:
            os.close(fd)
        except OSError:
            pass
    _CURRENT[:] = [base_config(*payload)]

    def watch():
        while True:
            time.sleep(0.25)
            if os.getppid() != parent:
                os._exit(1)

    threading.Thread(target=watch, daemon=True, name="fricobs-parent-watch").start()


def pool_batch(batch: list[tuple[int, dict]], tail: float | None) -> list[dict]:
    return run_batch(_CURRENT[0], batch, tail)
