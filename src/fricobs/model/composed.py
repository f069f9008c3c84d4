"""The closed loop composed from its blocks, each block's rows written once (python-control's
``interconnect`` is the picture): any combination of blocks other than the thesis's own loop, whose
fused kernels (:mod:`.loop`) keep their error coordinates and hot paths.

The loop, in the layout's own coordinates (:func:`fricobs.model.layout.for_config`, docs/model.md, 'State layout')::

    uc = -n1 x1 - n2 xh [- ni q]                 PD (with integral action: the state q, q' = x1)
    fc = compensation(uc, xh),  u = uc + r fc    the static compensation rule of the loop's law, with the
                                                 compensation's own sets (compensation.model, else the plant's)
    ua' = actuator.rate(ua, u)                   (with an actuator block; the plant then feels ua)
    [x1, x2]' = plant under the torque it feels  static friction (smooth or switch), or LuGre with z
    xh' (reduced) or [xh1, xh]' (full-order)     the observer, fed uc

A composed model (:func:`model`) is a tuple of the family :data:`fricobs.model.kernels.LOOP_COMPOSED`
(its length) whose entries are the plant's and the compensation's friction laws and the columns of the
blocks' states (-1: the block is absent), so one compiled kernel serves every composition; the Jacobian
is a central difference of :func:`field` (the analytic one belongs to the fused thesis loop). A run's
integrator evaluates its stages with the field compiled for the run's own composition
(:mod:`.specialised`, the model's last entries), the same arithmetic without the branches of the others.
"""

from __future__ import annotations

import numpy as np

from .._jit import jit, kernel
from ..params import LUGRE, J, R
from . import actuator, adaptive, controller, observer, plant
from . import friction as fr
from .layout import Layout

FAMILY = 17  # = kernels.LOOP_COMPOSED: the length of a composed model tuple
NONE = -1  # column of a block that is absent
# entries of the model tuple (EH: the adaptation's first column, its factors after it; DRIFTING: 1 with a drift)
LAW, COMP, X1, X2, Z, XH1, XH, Q, UA, EH, DRIFTING, N, FIELD, STAGES = 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15


def model(cfg, layout: Layout, law, comp=None) -> tuple:
    """The composed kernel model of a layout: ``(FAMILY, coords, law, comp, i_x1, i_x2, i_z, i_xh1, i_xh,
    i_q, i_ua, i_eh, drifting, n, 0, 0, 0)`` (the last entry pads the tuple to its family's length). The two
    entries before it: the addresses of the field and of an integrator's stage
    loop compiled for this composition (:mod:`fricobs.model.specialised`; 0: none). ``law``: the plant's
    friction law (the record's ``p[MODEL]`` code, or :data:`fricobs.params.LUGRE`); ``comp``: the
    compensation's (default: ``law``, the thesis's rule that the loop compensates with its own model)."""
    from .loop import ESTIMATE

    if layout.index("x2") != layout.index("x1") + 1:
        raise ValueError("the plant's states [x1, x2] must be adjacent in a layout")
    if int(law) == LUGRE and "z" not in layout:
        raise ValueError("a LuGre plant needs its bristle state z in the layout")

    def col(name):
        return layout.index(name) if name in layout else NONE

    comp = law if comp is None else comp
    drifting = int(getattr(getattr(cfg, "friction", None), "drift", None) is not None)
    return (FAMILY, ESTIMATE, int(law), int(comp), col("x1"), col("x2"), col("z"), col("xh1"), col("xh"),
            col("q"), col("ua"), col("eh"), drifting, len(layout), 0, 0, 0)


def of_config(cfg, layout: Layout, record_law) -> tuple:
    """:func:`model` of a config: the plant's law is LuGre with ``friction.model: lugre`` (the record's law,
    ``record_law``, is then the compensation's), else the record's law for both."""
    if cfg is not None and cfg.friction.model == "lugre":
        return model(cfg, layout, LUGRE, record_law)
    return model(cfg, layout, record_law)


@kernel
def _controller(y, p, m):
    """``(uc, fc, u)`` of the loop at ``y``: the PD (or PID) torque, the compensation (with the adaptation's
    factors where it has them) and ``uc + r fc``."""
    x1, xh = y[m[X1]], y[m[XH]]
    uc = controller.pd(x1, xh, p) if m[Q] == NONE else controller.pid(x1, xh, y[m[Q]], p)
    if m[EH] == NONE:
        fc = controller.compensation_law(uc, xh, p, m[COMP])
    else:
        fc = adaptive.compensation(uc, xh, y[m[EH] + 1], y[m[EH] + 2], p, m[COMP])
    return uc, fc, uc + p[R] * fc


@kernel
def _friction(y, pf, m, u_plant):
    """The plant's friction (LuGre: ``sigma0 z + sigma1 z'``) under ``u_plant`` with the plant's record
    ``pf`` (a drifting friction's at the time), Nm."""
    x2 = y[m[X2]]
    if m[LAW] == LUGRE:
        return fr.lugre(x2, y[m[Z]], pf)[1]
    return plant.friction(x2, u_plant, pf, m[LAW])


@kernel
def torques(t, y, p, m):
    """``(uc, u_plant, f, fc, u)`` at local time ``t``: PD torque, the torque the plant feels, its friction,
    the compensation and the controller's total torque ``uc + r fc``, Nm."""
    uc, fc, u = _controller(y, p, m)
    u_plant = y[m[UA]] if m[UA] != NONE else u
    if m[DRIFTING] != 0:
        f = _friction(y, adaptive.drifted(t, p), m, u_plant)
    else:
        f = _friction(y, p, m, u_plant)
    return uc, u_plant, f, fc, u


@kernel
def _plant_rows(t, y, pf, m, u_plant, out):
    """The plant's rows ``[x1, x2]'`` (and LuGre's ``z'``) with the plant's record ``pf``."""
    i = m[X1]
    if m[LAW] == LUGRE:
        x2 = y[m[X2]]
        dz, f = fr.lugre(x2, y[m[Z]], pf)
        out[m[Z]] = dz
        out[i] = x2
        out[i + 1] = (u_plant - plant.viscous(x2, pf) * x2 - f) / pf[J]
    else:
        plant.field(t, y[i:i + 2], pf, u_plant, m[LAW], out[i:i + 2])


@kernel
def field(t, y, p, m, out):
    """Write the composed loop's field at ``y`` into ``out``: each block's own rows. (Compiled into its
    callers: :func:`fricobs.model.kernels.rhs`, :func:`jacobian` and the specialised copies of
    :mod:`.specialised`.)"""
    x1, x2, xh = y[m[X1]], y[m[X2]], y[m[XH]]
    uc, fc, u = _controller(y, p, m)
    u_plant = u
    if m[UA] != NONE:
        ua = y[m[UA]]
        out[m[UA]] = actuator.rate(ua, u, p)
        u_plant = ua
    if m[DRIFTING] != 0:
        _plant_rows(t, y, adaptive.drifted(t, p), m, u_plant, out)
    else:
        _plant_rows(t, y, p, m, u_plant, out)
    if m[EH] != NONE:
        eh = y[m[EH]]
        out[m[EH]] = adaptive.filter_rate(x2, xh, eh, p)
        out[m[EH] + 1], out[m[EH] + 2] = adaptive.rates(uc, xh, eh, y[m[EH] + 1], y[m[EH] + 2], p, m[COMP])
    if m[XH1] != NONE:
        out[m[XH1]], out[m[XH]] = observer.full_rates(x1, uc, y[m[XH1]], xh, p)
    elif m[Q] == NONE:
        out[m[XH]] = observer.rate(x1, x2, xh, p)
    else:
        out[m[XH]] = observer.fed_rate(uc, x2, xh, p)
    if m[Q] != NONE:
        out[m[Q]] = x1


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
