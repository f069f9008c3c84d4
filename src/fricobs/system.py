"""Closed-loop vector fields and their Jacobians, (3.2), (4.4), (5.1), (5.7).

Two coordinate systems (DESIGN.md section 2):

* ``ESTIMATE``: ``xb = [x1, x2, xh]``, position, velocity, estimated velocity,
  exactly as the thesis integrates it;
* ``ERROR``: ``xc = [x1, x2, e]`` with the observer error ``e = x2 - xh``. The
  friction difference ``r fc - f`` is then formed as
  ``-r e S(x2, e) + (r - 1) f(x2)`` with the cancellation-free mean slope ``S``,
  so ``e = 0`` is exactly invariant for ``r = 1`` and ``e`` is followed far
  below machine precision.

The closed loop, with the observer fed the controller torque ``uc``::

    uc  = -n1 x1 - n2 xh,        u = uc + r fc
    x1' = x2
    x2' = (u - b x2 - f) / J
    xh' = -b1 x1 + L x2 - b4 xh,  b1 = n1/J, b4 = (L J + b_obs + n2)/J

``b`` is the plant's viscous coefficient of the side ``x2`` is on, ``b_obs``
the observer's. These kernels cover the smooth model and the switch
treatment of the non-smooth model; the event treatment's slip phases use
:func:`slip_field` with the mode fixed.
"""

from __future__ import annotations

import numpy as np

from . import friction as fr
from ._jit import jit
from .params import B, B_OBS, ETA, J, L, MODEL, N1, N2, R, SMOOTH

ERROR = 0
ESTIMATE = 1
COORDINATES = {"error": ERROR, "estimate": ESTIMATE}


@jit
def plant_b(x2, p):
    """Plant viscous coefficient of the side ``x2`` is on, Nms/rad."""
    return p[fr.side(x2) + B]


@jit
def observer_pole(p):
    """``b4 = (L J + b_obs + n2) / J`` of (3.2), 1/s."""
    return (p[L] * p[J] + p[B_OBS] + p[N2]) / p[J]


@jit
def split(y, coords):
    """``(x1, x2, xh, e)`` of a state in either coordinate system."""
    if coords == ERROR:
        return y[0], y[1], y[1] - y[2], y[2]
    return y[0], y[1], y[2], y[1] - y[2]


@jit
def torques(x1, x2, xh, e, p, coords):
    """Torques of the loop: ``(uc, u, f, fc, d)`` with ``d = r fc - f``, Nm.

    In error coordinates ``d`` is formed without cancellation where both
    velocities are on one smooth branch of the friction curve.
    """
    r = p[R]
    uc = -p[N1] * x1 - p[N2] * xh
    if p[MODEL] == SMOOTH:
        f = fr.smooth(x2, p)
        fc = fr.smooth(xh, p)
        if coords == ERROR:
            d = -r * e * fr.smooth_mean_slope(x2, e, p) + (r - 1.0) * f
        else:
            d = r * fc - f
    else:  # switch treatment (4.50)/(4.52)
        fc = fr.switch_compensation(uc, xh, p)
        u = uc + r * fc
        f = fr.switch(u, x2, p)
        eta = p[ETA]
        if coords == ERROR and abs(x2) > eta and abs(xh) > eta and fr.same_side(x2, xh):
            # both in slip on one side: r fc - f = -r e sgn(x2) g-mean-slope + (r-1) f
            S = fr.stribeck_mean_slope(x2, e, p, fr.side(x2)) * fr.sgn(x2)
            d = -r * e * S + (r - 1.0) * f
        else:
            d = r * fc - f
    return uc, uc + r * fc, f, fc, d


@jit
def field(y, p, coords, out):
    """Write the closed-loop vector field at ``y`` into ``out``."""
    x1, x2, xh, e = split(y, coords)
    uc, u, f, fc, d = torques(x1, x2, xh, e, p, coords)
    Jm = p[J]
    bp = plant_b(x2, p)
    x2dot = (uc - bp * x2 + d) / Jm
    out[0] = x2
    out[1] = x2dot
    if coords == ERROR:
        # e' = x2' - xh' with the b1 x1 terms cancelled analytically
        bo = p[B_OBS]
        out[2] = ((bo - bp) * x2 - (p[L] * Jm + bo) * e + d) / Jm
    else:
        out[2] = -p[N1] / Jm * x1 + p[L] * x2 - observer_pole(p) * xh


@jit
def _friction_partials(x1, x2, xh, p):
    """Partials of ``g2 = uc + r fc - f`` w.r.t. ``(x1, x2, xh)``."""
    n1 = p[N1]
    n2 = p[N2]
    r = p[R]
    if p[MODEL] == SMOOTH:
        return -n1, -fr.smooth_slope(x2, p), -n2 + r * fr.smooth_slope(xh, p)
    eta = p[ETA]
    uc = -n1 * x1 - n2 * xh
    fc = fr.switch_compensation(uc, xh, p)
    dfc_dxh = fr.slip_slope(xh, p) if abs(xh) > eta else 0.0
    if abs(x2) > eta:  # slip
        return -n1, -fr.slip_slope(x2, p), -n2 + r * dfc_dxh
    u = uc + r * fc
    if abs(u) <= fr.static_level(u, p):  # stick: f = u cancels the input
        return 0.0, 0.0, 0.0
    return -n1, 0.0, -n2 + r * dfc_dxh  # transition: f = Fs sgn(u)


@jit
def jacobian(y, p, coords, out):
    """Write the analytic Jacobian of :func:`field` at ``y`` into ``out`` (3x3)."""
    x1, x2, xh, e = split(y, coords)
    Jm = p[J]
    g1, g2, g3 = _friction_partials(x1, x2, xh, p)
    # Jacobian in xb = [x1, x2, xh]
    a10 = g1 / Jm
    a11 = (g2 - plant_b(x2, p)) / Jm
    a12 = g3 / Jm
    a20 = -p[N1] / Jm
    a21 = p[L]
    a22 = -observer_pole(p)
    if coords == ESTIMATE:
        out[0, 0], out[0, 1], out[0, 2] = 0.0, 1.0, 0.0
        out[1, 0], out[1, 1], out[1, 2] = a10, a11, a12
        out[2, 0], out[2, 1], out[2, 2] = a20, a21, a22
        return
    # xc = T xb with T = [[1,0,0],[0,1,0],[0,1,-1]] = T^-1: Jc = T Jb T
    out[0, 0], out[0, 1], out[0, 2] = 0.0, 1.0, 0.0
    out[1, 0], out[1, 1], out[1, 2] = a10, a11 + a12, -a12
    out[2, 0] = a10 - a20
    out[2, 1] = (a11 + a12) - (a21 + a22)
    out[2, 2] = -a12 + a22


def vector_field(y, p, coords: str = "error") -> np.ndarray:
    """Convenience wrapper: the vector field as a new array."""
    out = np.empty(3)
    field(np.asarray(y, dtype=float), p, COORDINATES[coords], out)
    return out


def jacobian_matrix(y, p, coords: str = "error") -> np.ndarray:
    """Convenience wrapper: the analytic Jacobian as a new 3x3 array."""
    out = np.empty((3, 3))
    jacobian(np.asarray(y, dtype=float), p, COORDINATES[coords], out)
    return out


def to_error(xb) -> np.ndarray:
    """``[x1, x2, xh] -> [x1, x2, e]``."""
    xb = np.asarray(xb, dtype=float)
    return np.array([xb[0], xb[1], xb[1] - xb[2]])


def to_estimate(xc) -> np.ndarray:
    """``[x1, x2, e] -> [x1, x2, xh]``."""
    xc = np.asarray(xc, dtype=float)
    return np.array([xc[0], xc[1], xc[1] - xc[2]])
