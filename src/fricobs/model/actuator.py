"""The actuator block: a first-order lag between the commanded torque and the torque on the link.

State ``ua`` (Nm), input ``u`` (the controller's total torque ``uc + r fc``), output ``ua`` (the
torque the plant feels)::

    ua' = (u - ua) / tau

``tau`` (s, ``actuator.tau``) is the amplifier's torque (current-loop) time constant. Not in the thesis:
the block that shows how a loop gains a block (``fricobs.model.layout.BLOCK_STATES``, a branch in
:mod:`.composed`, a record entry) without the engine, integrators, result files, sweeps or plots
changing.
"""

from __future__ import annotations

from .._jit import kernel
from ..params import TAU_ACT
from .layout import BLOCK_STATES

STATES = BLOCK_STATES["actuator.lag"]


@kernel
def rate(ua, u, p):
    """``ua'`` for the commanded torque ``u``, Nm/s."""
    return (u - ua) / p[TAU_ACT]


@kernel
def rate_partials(p):
    """``(d ua'/d u, d ua'/d ua)``, 1/s."""
    return 1.0 / p[TAU_ACT], -1.0 / p[TAU_ACT]
