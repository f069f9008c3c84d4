"""The loop of a config, as the engine runs it: its layout, the coordinates the kernels step, the kernel
model, the start state and the conversion of kernel rows back to the layout.

This is the one place that knows which kernels implement which combination of blocks, so the engine,
the integrators, the result files, sweeps and plots stay the same when a block family is added:

* the thesis's loop (plant with static friction, reduced observer, PD with compensation) runs on the
  fused kernels of :mod:`.loop`, in error, log-error or estimate coordinates (its hot paths and the
  cancellation-free friction difference need the fused form; ``tests/test_blocks.py`` checks it
  against the blocks' own rows);
* any other combination (see :func:`fricobs.model.layout.blocks_of`) runs on the composed loop of
  :mod:`.composed`, each block's rows written once, in the layout's own coordinates; so does a loop whose
  compensation has a friction model of its own (``compensation.model``: the fused kernels' differences
  ``f(c) - f(c - e)`` assume the compensation is the plant's friction).
"""

from __future__ import annotations

import numpy as np

from .. import params as P
from . import kernels, loop
from .layout import THESIS_BLOCKS, blocks_of, for_config


def is_thesis_loop(cfg) -> bool:
    """Whether ``cfg``'s loop is the thesis's blocks alone (the fused kernels of :mod:`.loop`)."""
    return blocks_of(cfg) == THESIS_BLOCKS


def coordinates(cfg, p) -> int:
    """Coordinates the kernels integrate in (:data:`fricobs.model.loop.COORDINATES`).

    ``simulation.coordinates: error`` integrates ``w = log|e|`` where the sign of ``e`` cannot change
    (smooth model, ``r = 1``, observer ``b`` equal to the plant's on both sides, ``e(0) != 0``): then
    ``e = 0`` cannot be crossed by rounding or by the integrator, and ``e`` is followed below 1e-308.
    A composed loop steps its layout itself (estimate coordinates).
    """
    if cfg.simulation.coordinates == "estimate" or not is_thesis_loop(cfg):
        return loop.ESTIMATE
    e0 = loop.observer_error(cfg.simulation.x0)
    one_b = p[P.POS + P.B] == p[P.B_OBS] == p[P.NEG + P.B]
    if cfg.friction.model == "smooth" and p[P.R] == 1.0 and one_b and e0 != 0.0:
        return loop.LOGERR
    return loop.ERROR


def kernel_model(cfg, coords: int, p, mode: int = 0) -> tuple:
    """The kernel model (:mod:`.kernels`) of ``cfg``'s loop in ``coords``; ``mode``: a slip phase 1..4 of
    the event treatment."""
    if is_thesis_loop(cfg):
        return kernels.loop_model(coords, p[P.MODEL], mode)
    from . import composed

    return composed.of_config(cfg, for_config(cfg), p[P.MODEL])


def prepare_record(cfg, coords: int, p: np.ndarray) -> None:
    """Set the record's entries that depend on the coordinates (log-error: the sign of ``e`` and the
    error accuracy)."""
    if coords == loop.LOGERR:
        p[P.ESIGN] = np.sign(float(loop.observer_error(cfg.simulation.x0)))
        p[P.E_ABSOLUTE] = 1.0 if cfg.simulation.error_accuracy == "absolute" else 0.0


def start(cfg, coords: int, p) -> np.ndarray:
    """The kernels' initial state of ``cfg`` in ``coords`` (after :func:`prepare_record`)."""
    return loop.kernel_state(np.asarray(cfg.simulation.x0, dtype=float), coords, p)


def rows_to_layout(cfg, ys, coords: int, p):
    """``(x, e, log10|e|)`` of kernel rows: ``x`` in ``cfg``'s layout, ``e`` as integrated. An adaptive
    compensation's factors are written as the compensation uses them, inside their bounds (the integrated
    factor stops at a bound with the step that reaches it, so it may lie beyond by that step's last
    increment, a few 1e-9 at most at the default tolerances)."""
    layout = for_config(cfg)
    x, e, log10_e = loop.to_layout(ys, coords, p, layout)
    adapt = cfg.compensation.adapt
    if adapt is not None:
        for name in ("theta.Fs", "theta.Fc"):
            i = layout.index(name)
            np.clip(x[:, i], adapt.lower, adapt.upper, out=x[:, i])
    return x, e, log10_e


def zero_error_restart_sign(cfg, coords: int, p) -> float:
    """The sign ``e`` keeps until the run stops and restarts where it reaches 0 (the thesis's strategy,
    section 3.6: its loop in estimate coordinates, smooth friction, ``r = 1``, ``e(0) != 0``); 0.0 for a
    run without such restarts."""
    e0 = float(loop.observer_error(cfg.simulation.x0, for_config(cfg)))
    restarts = is_thesis_loop(cfg) and coords == loop.ESTIMATE and cfg.friction.law == "smooth" and p[P.R] == 1.0
    return float(np.sign(e0)) if restarts else 0.0
