"""The closed loop composed from its blocks, each block's rows written once (python-control's
``interconnect`` is the picture): any combination of blocks other than the thesis's own loop, whose
fused kernels (:mod:`.loop`) keep their error coordinates and hot paths.

The loop, in the layout's own coordinates (:func:`fricobs.model.layout.for_config`)::

    uc, fc, u = controller.torque(x1, xh)        PD on the measured position and the estimate, plus r fc
    ua' = actuator.rate(ua, u)                   (with an actuator block; the plant then feels ua)
    [x1, x2]' = plant.field([x1, x2], u_plant)   the link with its friction under the torque it feels
    xh' = observer.rate(x1, x2, xh)              the reduced observer, fed uc

A composed model (:func:`model`) is a tuple of the family :data:`fricobs.model.kernels.LOOP_COMPOSED`
(its length) whose entries are the friction law and the columns of the blocks' states, so one compiled
kernel serves every composition; the Jacobian is a central difference of :func:`field` (the analytic
one belongs to the fused thesis loop).
"""

from __future__ import annotations

import numpy as np

from .._jit import jit, kernel
from . import actuator, controller, observer, plant
from .layout import Layout

FAMILY = 10  # = kernels.LOOP_COMPOSED: the length of a composed model tuple
NONE = -1  # column of a block that is absent
# entries of the model tuple
LAW, X1, X2, XH, UA, N = 2, 3, 4, 5, 6, 7


def model(cfg, layout: Layout, law) -> tuple:
    """The composed kernel model of a layout: ``(FAMILY, coords, law, i_x1, i_x2, i_xh, i_ua, n, 0, 0)``
    (``i_ua = -1`` without an actuator); ``law``: the record's ``p[MODEL]`` (smooth or switch)."""
    from .loop import ESTIMATE

    ia = layout.index("ua") if "ua" in layout else NONE
    if layout.index("x2") != layout.index("x1") + 1:
        raise ValueError("the plant's states [x1, x2] must be adjacent in a layout")
    entries = (FAMILY, ESTIMATE, int(law), layout.index("x1"), layout.index("x2"), layout.index("xh"), ia,
               len(layout))
    return entries + (0,) * (FAMILY - len(entries))


@kernel
def torques(y, p, m):
    """``(uc, u_plant, f, fc, u)``: PD torque, the torque the plant feels, its friction, the compensation
    and the controller's total torque ``uc + r fc``, Nm."""
    x1, x2, xh = y[m[X1]], y[m[X2]], y[m[XH]]
    uc, fc, u = controller.torque(x1, xh, p)
    u_plant = y[m[UA]] if m[UA] != NONE else u
    f = plant.friction(x2, u_plant, p, m[LAW])
    return uc, u_plant, f, fc, u


@jit
def field(t, y, p, m, out):
    """Write the composed loop's field at ``y`` into ``out``: each block's own rows."""
    x1, x2, xh = y[m[X1]], y[m[X2]], y[m[XH]]
    uc, fc, u = controller.torque(x1, xh, p)
    u_plant = u
    if m[UA] != NONE:
        ua = y[m[UA]]
        out[m[UA]] = actuator.rate(ua, u, p)
        u_plant = ua
    i = m[X1]
    plant.field(t, y[i:i + 2], p, u_plant, m[LAW], out[i:i + 2])
    out[m[XH]] = observer.rate(x1, x2, xh, p)


@jit
def jacobian(t, y, p, m, out):
    """Central-difference Jacobian of :func:`field` (relative steps of 1e-7, at least 1e-12)."""
    n = y.shape[0]
    yp = y.copy()
    fp = np.empty(n)
    fm = np.empty(n)
    for j in range(n):
        h = 1e-7 * max(abs(y[j]), 1e-5)
        yp[j] = y[j] + h
        field(t, yp, p, m, fp)
        yp[j] = y[j] - h
        field(t, yp, p, m, fm)
        yp[j] = y[j]
        for i in range(n):
            out[i, j] = (fp[i] - fm[i]) / (2.0 * h)
