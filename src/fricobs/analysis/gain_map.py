"""Gain maps of the steady-state error band (figure 5.6): max |x1*| over two config keys."""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from .. import config as config_mod
from .equilibria import equilibrium_set, max_abs_x1_grid

# keys the vectorised path understands; any other key is computed point by point
FAST_KEYS = {"observer.L", "controller.n1", "controller.n2", "compensation.r", "plant.J", "observer.b"}


@dataclass
class GainMap:
    axes: list  # [(key, values)]
    x1_max: np.ndarray
    extra: dict
    wall_s: float


def compute(cfg, axes) -> GainMap:
    """``axes``: two ``(key, (start, stop, num))`` over dotted config keys."""
    t0 = time.perf_counter()
    (k0, (a0, b0, n0)), (k1, (a1, b1, n1)) = axes
    v0, v1 = np.linspace(a0, b0, n0), np.linspace(a1, b1, n1)
    # validate every corner through the config models (clear errors for bad ranges)
    for x in (a0, b0):
        for y in (a1, b1):
            config_mod.override(cfg, {k0: float(x), k1: float(y)})
    if cfg.friction.model == "smooth":
        x1 = np.zeros((n0, n1))
    elif {k0, k1} <= FAST_KEYS:
        vals = {"plant.J": cfg.plant.J, "observer.L": cfg.observer.L, "controller.n1": cfg.controller.n1,
                "controller.n2": cfg.controller.n2, "observer.b": cfg.observer_b(),
                "compensation.r": cfg.compensation.r}
        G0, G1 = np.meshgrid(v0, v1, indexing="ij")
        vals[k0], vals[k1] = G0, G1
        pos, neg = (s.as_tuple() for s in cfg.friction.sides())
        x1 = max_abs_x1_grid(vals["plant.J"], vals["observer.L"], vals["controller.n1"], vals["controller.n2"],
                             vals["observer.b"], vals["compensation.r"], pos, neg)
        x1 = np.broadcast_to(x1, (n0, n1)).copy()
    else:
        x1 = np.empty((n0, n1))
        for i, x in enumerate(v0):
            for j, y in enumerate(v1):
                point = config_mod.override(cfg, {k0: float(x), k1: float(y)})
                x1[i, j] = equilibrium_set(point).x1_max_abs
    extra = {"key0": k0, "key1": k1, "r": cfg.compensation.r, "model": cfg.friction.label}
    return GainMap([(k0, v0), (k1, v1)], x1, extra, time.perf_counter() - t0)
