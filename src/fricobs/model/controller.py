"""The controller block: PD on the measured position and the estimated velocity
(2.12), plus model-based friction compensation scaled by ``r`` (5.1)/(5.7).

Inputs ``y`` (measured position, rad) and ``xh`` (estimated velocity, rad/s);
outputs ``uc`` (the PD torque, fed to the observer) and ``u = uc + r fc``
(the torque on the plant), Nm. No states.
"""

from __future__ import annotations

from .._jit import kernel
from ..params import MODEL, N1, N2, NI, SMOOTH, SWITCH, R
from . import friction as fr

STATES = ()  # = layout.BLOCK_STATES["controller.pd"]
"""PD control with compensation has no state (integral action, ``controller.pid``, adds ``q``)."""


@kernel
def pd(y, xh, p):
    """``uc = -n1 y - n2 xh`` (2.12), Nm."""
    return -p[N1] * y - p[N2] * xh


@kernel
def compensation_law(uc, xh, p, law):
    """Model-based compensation ``fc`` at the estimate ``xh`` by the law ``law`` (a
    :data:`fricobs.params.MODEL_CODES` code), Nm.

    Smooth: ``f(xh)`` (3.1). Non-smooth: rule (4.2), ``g(xh) sgn(xh)`` for ``xh != 0`` and
    ``Fs sgn(uc)`` at ``xh = 0`` (the switch treatment applies it on the band ``|xh| <= eta``, (4.52)).
    Every rule reads the compensation's own parameter sets (``compensation.model``; the plant's copies when
    that key is absent, the same numbers).
    """
    if law == SMOOTH:
        return fr.comp_smooth(xh, p)
    if law == SWITCH:
        return fr.model_switch_compensation(uc, xh, p)
    return fr.model_compensation(uc, xh, p)


@kernel
def compensation(uc, xh, p):
    """:func:`compensation_law` by the record's law ``p[MODEL]`` (the thesis's loop compensates with its own
    friction model), Nm."""
    return compensation_law(uc, xh, p, p[MODEL])


@kernel
def pid(y, xh, q, p):
    """``uc = -n1 y - n2 xh - ni q``: PD (2.12) with integral action on ``q`` (``q' = y``), Nm."""
    return pd(y, xh, p) - p[NI] * q


@kernel
def torque(y, xh, p):
    """``(uc, fc, u)``: PD torque, compensation and the total torque ``uc + r fc``, Nm."""
    uc = pd(y, xh, p)
    fc = compensation(uc, xh, p)
    return uc, fc, uc + p[R] * fc


@kernel
def digital_torque(y, xh, p):
    """:func:`torque` of the digital controller (docs/model.md, 'The sampled-data loop') at one sample: the
    compensation is ``f(xh)`` (smooth) or rule (4.2) itself, ``Fs sgn(uc)`` only at ``xh = 0``, for the switch treatment
    too (its band (4.52) belongs to the continuous loop, not to a controller that sees one sample)."""
    return digital_compensated(pd(y, xh, p), xh, p)


@kernel
def digital_compensated(uc, xh, p):
    """``(uc, fc, u)`` of the digital controller for a computed torque ``uc`` (PD or PID): the compensation
    of :func:`digital_torque` at ``xh`` and ``u = uc + r fc``."""
    fc = fr.comp_smooth(xh, p) if p[MODEL] == SMOOTH else fr.model_compensation(uc, xh, p)
    return uc, fc, uc + p[R] * fc
