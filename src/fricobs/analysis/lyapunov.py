"""Observer-error Lyapunov regions: where dV/dt > 0 for V = e^2/2, (3.8)/(4.21).

On a grid of ``(x2, xh)`` (``e = x2 - xh``)::

    dV/dt = e [ -(b_obs + L J) e + (b_obs - b) x2 + r fc - f ] / J

Smooth model: ``f = f(x2)``, ``fc = f(xh)`` of (3.1). Non-smooth model: slip
values away from the axes; on ``x2 = 0`` the worst case over the stick force
``f in [-Fs, Fs]`` and on ``xh = 0`` over ``fc in {-Fs, 0, Fs}`` (section 4.3,
case III), as for the thesis's figure 4.5.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.friction import stribeck_curve
from ..model.layout import thesis_loop_only
from .critical_gain import critical_gain


def _g(v, side):
    Fs, Fc, vs, _, beta = side
    return stribeck_curve(v, Fs, Fc, vs, beta)


def _side_values(v, pos, neg, fn):
    return np.where(v >= 0, fn(v, pos), fn(v, neg))


@dataclass
class Regions:
    x2: np.ndarray
    xh: np.ndarray
    L: np.ndarray
    vdot: np.ndarray  # (nL, n_xh, n_x2)
    positive_area: np.ndarray  # fraction of grid points with dV/dt > 0, per L
    L_empty_grid: float | None  # smallest L on the list with no positive grid point
    L_empty_analytic: float | None  # smallest L on the list above the exact bound
    bound: float  # L_c (non-smooth) or the exact bound from inf f' (smooth)


def vdot_grid(cfg, L: float, x2: np.ndarray, xh: np.ndarray) -> np.ndarray:
    """dV/dt on the grid ``xh[:, None], x2[None, :]`` for observer gain ``L``."""
    pos, neg = (s.as_tuple() for s in cfg.friction.sides())
    J, r, bo = cfg.plant.J, cfg.compensation.r, cfg.observer_b()
    X2, XH = np.meshgrid(x2, xh)
    E = X2 - XH
    bp = np.where(X2 >= 0, pos[3], neg[3])
    if cfg.friction.model == "smooth":
        eps = cfg.friction.eps

        def smooth(v):
            return 2 / np.pi * _side_values(v, pos, neg, _g) * np.arctan(eps * v)

        f, fc = smooth(X2), smooth(XH)
    else:
        f = np.sign(X2) * _side_values(X2, pos, neg, _g)
        fc = np.sign(XH) * _side_values(XH, pos, neg, _g)
        # worst cases on the axes (case III of section 4.3): in stick (x2 = 0) the friction is
        # sat(u) at the static level in the direction of u, worst at -sgn(e) Fs, so that level is the
        # one of the side opposite to e; the compensation at xh = 0 is Fs sgn(uc), worst at +sgn(e) Fs
        Fs_along_e = np.where(E >= 0, pos[0], neg[0])
        Fs_against_e = np.where(E >= 0, neg[0], pos[0])
        f = np.where(X2 == 0, -np.sign(E) * Fs_against_e, f)
        fc = np.where(XH == 0, np.sign(E) * Fs_along_e, fc)
    return E * (-(bo + L * J) * E + (bo - bp) * X2 + r * fc - f) / J


def stretched_grid(half_width: float, n: int, stretch: float = 8.0) -> np.ndarray:
    """Symmetric grid with 0 on it, refined near 0 (``sinh`` spacing): the
    regions of L just below L_c are thin and lie close to the axes."""
    n = n + (1 - n % 2)
    s = np.linspace(-1.0, 1.0, n)
    return half_width * np.sinh(stretch * s) / np.sinh(stretch)


def regions(cfg, L_values, x2_max: float = 0.3, n: int = 301) -> Regions:
    """dV/dt over a symmetric stretched grid (axes on it) for each ``L`` in ``L_values``."""
    thesis_loop_only(cfg, "the Lyapunov regions (figures 3.2, 4.5)")
    x2 = stretched_grid(x2_max, n)
    xh = x2.copy()
    L_values = np.asarray(sorted(L_values), float)
    vdot = np.stack([vdot_grid(cfg, L, x2, xh) for L in L_values])
    area = (vdot > 0).mean(axis=(1, 2))  # fraction of grid points (not of the plane)
    cg = critical_gain(cfg)
    bound = cg.L_c_exact if cg.L_c_exact is not None else cg.L_c
    empty_grid = next((float(L) for L, a in zip(L_values, area, strict=True) if a == 0.0), None)
    empty_analytic = next((float(L) for L in L_values if L > bound), None)
    return Regions(x2, xh, L_values, vdot, area, empty_grid, empty_analytic, bound)
