"""The observer block: the reduced-order velocity observer (2.6)-(2.9), and the full-order one.

State ``z`` with ``xh = z + L y``; driven by the measured position ``y`` and
the PD torque ``uc`` it is fed (not the compensated torque). In ``xh``::

    xh' = -b1 y + L x2 - b4 xh,   b1 = n1/J,  b4 = (L J + b_obs + n2)/J

(``L x2`` is ``L y'``; the block is a linear model with one viscous
coefficient ``b_obs``, docs/model.md, 'Friction and compensation'). One state: ``xh``.
"""

from __future__ import annotations

from .._jit import kernel
from ..params import B_OBS, L1, L2, N1, N2, J, L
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


@kernel
def fed_rate(uc, v, xh, p):
    """``xh'`` of the reduced observer fed the controller torque ``uc`` (any controller):
    ``(uc - b_obs xh) / J + L (v - xh)``, with ``v = y'``; :func:`rate` is this with the PD torque
    substituted, rad/s^2."""
    return (uc - p[B_OBS] * xh) / p[J] + p[L] * (v - xh)


FULL_STATES = BLOCK_STATES["observer.full"]
"""The full-order observer's states: the position estimate ``xh1`` and the velocity estimate ``xh``."""


@kernel
def full_rates(y, uc, xh1, xh, p):
    """``(xh1', xh')`` of the full-order (Luenberger) observer (docs/further.md)::

        xh1' = xh + l1 (y - xh1)
        xh'  = (uc - b_obs xh) / J + l2 (y - xh1)
    """
    innovation = y - xh1
    return xh + p[L1] * innovation, (uc - p[B_OBS] * xh) / p[J] + p[L2] * innovation
