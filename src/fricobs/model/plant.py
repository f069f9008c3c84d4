"""The plant block: the link with its friction, driven by a held torque ``u``.

State ``[x1, x2]`` (position, rad; velocity, rad/s)::

    x1' = x2
    J x2' = u - b x2 - f

``b`` is the viscous coefficient of the side ``x2`` is on, ``f`` the friction
of the configured model: smooth (3.1), the switch model (4.50) (in the band
``|x2| <= eta`` with ``|u| <= Fs`` it balances ``u``), or, for the exact
event treatment, one slip branch ``s g(x2)`` continued across ``x2 = 0``
(``s = +1`` or ``-1``; the stick phases, ``x2 = 0`` while ``|u|`` is at most
the static level, are the driver's, see :mod:`fricobs.integrate.hybrid`).

This is the block a digital controller drives: the plant alone, stepped
between samples with ``u`` held.
"""

from __future__ import annotations

import numpy as np

from .._jit import kernel
from ..params import ETA, NEG, POS, SMOOTH, VS, B, J
from . import friction as fr
from .layout import BLOCK_STATES, Layout

STATES = BLOCK_STATES["plant"]
"""The plant's states: position ``x1`` and velocity ``x2`` of the link."""
LAYOUT = Layout(STATES)


@kernel
def viscous(x2, p):
    """Viscous coefficient of the side ``x2`` is on, Nms/rad."""
    return p[fr.side(x2) + B]


@kernel
def friction(x2, u, p, law):
    """Friction of the smooth or switch model (the friction law ``law``, ``p[MODEL]``'s code) at
    velocity ``x2`` under torque ``u``, Nm."""
    if law == SMOOTH:
        return fr.smooth(x2, p)
    return fr.switch(u, x2, p)


@kernel
def friction_slope(x2, u, p, law):
    """``d f / d x2`` of :func:`friction` (0 in the switch model's stick band), Nms/rad."""
    if law == SMOOTH:
        return fr.smooth_slope(x2, p)
    if abs(x2) > p[ETA]:
        return fr.slip_slope(x2, p)
    return 0.0


@kernel
def field(t, x, p, u, law, out):
    """Plant field with the held torque ``u`` (smooth or switch friction, by ``law``)."""
    x2 = x[1]
    out[0] = x2
    out[1] = (u - viscous(x2, p) * x2 - friction(x2, u, p, law)) / p[J]


@kernel
def jacobian(t, x, p, u, law, out):
    """Jacobian of :func:`field` with respect to ``[x1, x2]``."""
    x2 = x[1]
    out[0, 0], out[0, 1] = 0.0, 1.0
    out[1, 0] = 0.0
    out[1, 1] = -(viscous(x2, p) + friction_slope(x2, u, p, law)) / p[J]


@kernel
def slip_field(t, x, p, u, s, out):
    """Plant field in a slip phase on side ``s`` (+1 or -1) of the event treatment."""
    x2 = x[1]
    off = POS if s > 0.0 else NEG
    g = fr.stribeck_branch(x2, p, off, s)
    out[0] = x2
    out[1] = (u - p[off + B] * x2 - s * g) / p[J]


@kernel
def slip_jacobian(t, x, p, u, s, out):
    x2 = x[1]
    off = POS if s > 0.0 else NEG
    h = 1e-7 * (abs(x2) + p[off + VS])
    dg = (fr.stribeck_branch(x2 + h, p, off, s) - fr.stribeck_branch(x2 - h, p, off, s)) / (2.0 * h)
    out[0, 0], out[0, 1] = 0.0, 1.0
    out[1, 0] = 0.0
    out[1, 1] = -(p[off + B] + s * dg) / p[J]


LUGRE_STATES = BLOCK_STATES["plant"] + BLOCK_STATES["friction.lugre"]
"""The plant with LuGre friction between samples: ``[x1, x2, z]``."""
LUGRE_LAYOUT = Layout(LUGRE_STATES)


@kernel
def lugre_field(t, x, p, u, out):
    """Plant field with LuGre friction (docs/further.md) under the held torque ``u``: ``[x1, x2, z]'``."""
    x2 = x[1]
    dz, f = fr.lugre(x2, x[2], p)
    out[0] = x2
    out[1] = (u - viscous(x2, p) * x2 - f) / p[J]
    out[2] = dz


@kernel
def lugre_jacobian(t, x, p, u, out):
    """Central-difference Jacobian of :func:`lugre_field` (relative steps of 1e-7, at least 1e-12)."""
    fp = np.empty(3)
    fm = np.empty(3)
    xp = x.copy()
    for j in range(3):
        h = 1e-7 * max(abs(x[j]), 1e-5)
        xp[j] = x[j] + h
        lugre_field(t, xp, p, u, fp)
        xp[j] = x[j] - h
        lugre_field(t, xp, p, u, fm)
        xp[j] = x[j]
        for i in range(3):
            out[i, j] = (fp[i] - fm[i]) / (2.0 * h)


def stuck(u, p) -> bool:
    """Whether a plant at rest (x2 = 0) stays stuck under torque ``u`` (4.1)."""
    return bool(abs(u) <= fr.static_level(u, p))
