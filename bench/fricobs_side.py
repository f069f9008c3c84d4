"""The fricobs side: ``fricobs.engine.simulate`` on a config built from the case's YAML text."""

from __future__ import annotations

import time

from cases import Case
from records import Run

from fricobs import config, engine


def fricobs_cfg(case: Case, coords: str, **kw):
    """The validated fricobs config of ``case`` in ``coords`` (keyword overrides as :meth:`Case.yaml` takes)."""
    return config.loads(case.yaml(coords=coords, **kw), source=f"bench:{case.key}")


def run_fricobs(case: Case, coords: str, quick: bool, compile_seen: dict, scale: float = 1.0,
                accuracy: str = "relative") -> tuple[Run, object]:
    """fricobs on ``case`` (tolerances times ``scale``): warm-up call, then the best ``wall_s``."""
    rtol, atol = case.rtol * scale, case.atol * scale
    cfg = fricobs_cfg(case, coords, rtol=rtol, atol=atol, accuracy=accuracy)
    method = engine.choose_method(cfg)
    run = Run("fricobs", method, coords, extra={"rtol": rtol, "atol": atol})
    try:
        t0 = time.perf_counter()
        first = engine.simulate(cfg)  # warm-up: compiles, or loads the compiled kernels from the cache
        first_call = time.perf_counter() - t0
    except Exception as exc:  # RunError (solver failure) or anything the engine raises
        run.status = "failed"
        run.detail = str(exc).split(": ", 1)[-1]
        return run, None
    run.extra["internal"] = first.extra.get("internal_coordinates", coords)
    if method not in compile_seen:
        run.compile_s = compile_seen[method] = first.compile_s
    best, best_call, n = first, first_call, 0
    min_repeats, time_cap = (3, 0.3) if quick else (7, 2.0)
    spent = 0.0
    while n < min_repeats or (spent < time_cap and n < 50):
        t0 = time.perf_counter()
        tr = engine.simulate(cfg)
        call = time.perf_counter() - t0
        spent += call
        n += 1
        best_call = min(best_call, call)
        if tr.wall_s < best.wall_s:
            best = tr
    run.repeats = n
    run.time_s = best.wall_s
    run.call_s = best_call
    st = best.stats
    run.steps, run.nfev, run.njev, run.nlu = st["steps"], st["rhs_evals"], st["jacobian_evals"], st["lu_decompositions"]
    run.extra["restarts"] = best.restarts
    run.y_end = best.x[-1].copy()
    if case.t_mid is not None:
        try:
            mid_cfg = fricobs_cfg(case, coords, rtol=rtol, atol=atol, t_end=case.t_mid, accuracy=accuracy)
            run.y_mid = engine.simulate(mid_cfg).x[-1].copy()
        except Exception:
            run.y_mid = None
    return run, best
