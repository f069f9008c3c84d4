"""The observer block: the reduced-order velocity observer (2.6)-(2.9).

State ``z`` with ``xh = z + L y``; driven by the measured position ``y`` and
the PD torque ``uc`` it is fed (not the compensated torque). In ``xh``::

    xh' = -b1 y + L x2 - b4 xh,   b1 = n1/J,  b4 = (L J + b_obs + n2)/J

(``L x2`` is ``L y'``; the block is a linear model with one viscous
coefficient ``b_obs``, DESIGN.md section 2). One state: ``xh``.
"""

from __future__ import annotations

from .._jit import kernel
from ..params import B_OBS, N1, N2, J, L
from .layout import BLOCK_STATES

STATES = BLOCK_STATES["observer.reduced"]
"""The reduced-order observer's state: the velocity estimate ``xh``."""


@kernel
def pole(p):
    """``b4 = (L J + b_obs + n2) / J`` of (3.2), 1/s."""
    return (p[L] * p[J] + p[B_OBS] + p[N2]) / p[J]


@kernel
def rate(y, v, xh, p):
    """``xh'`` for measured position ``y`` and its rate ``v = y'``, rad/s^2."""
    return -p[N1] / p[J] * y + p[L] * v - pole(p) * xh
