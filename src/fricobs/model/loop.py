"""Closed-loop vector fields and their Jacobians, (3.2), (4.4), (5.1), (5.7).

Two coordinate systems (docs/numerics.md, 'Error and log-error coordinates'):

* ``ESTIMATE``: ``xb = [x1, x2, xh]``, position, velocity, estimated velocity,
  exactly as the thesis integrates it;
* ``ERROR``: ``xc = [x1, x2, e]`` with the observer error ``e = x2 - xh``. The
  friction difference ``r fc - f`` is then formed as
  ``-r e S(x2, e) + (r - 1) f(x2)`` with the cancellation-free mean slope ``S``,
  so ``e = 0`` is exactly invariant for ``r = 1`` and ``e`` is followed far
  below machine precision.
* ``LOGERR``: ``[x1, x2, w]`` with ``e = sigma exp(w)``, valid where the sign of
  ``e`` cannot change (``r = 1``, one viscous coefficient): ``w' = e'/e`` stays
  bounded, ``e`` can be followed to ``exp(-1e4)`` and beyond, and an implicit
  method cannot flip the sign of ``e`` (Radau IIA's stability function is
  negative for very stiff decay).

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

from .._jit import jit, kernel
from ..params import B_OBS, ESIGN, ETA, MODEL, N1, N2, SMOOTH, SWITCH, B, J, L, R
from . import controller, observer, plant
from . import friction as fr
from .layout import INTERNAL, Layout, State, compose, for_config
from .observer import pole as observer_pole
from .plant import viscous as plant_b

ERROR = 0
ESTIMATE = 1
LOGERR = 2  # [x1, x2, w] with e = p[ESIGN] exp(w); for r = 1 with one viscous coefficient (= common.LOGERR)
COORDINATES = {"error": ERROR, "estimate": ESTIMATE, "log-error": LOGERR}

LAYOUT = compose(plant.STATES, fr.STATES, observer.STATES, controller.STATES)
"""The closed loop's written states, its blocks' in order (docs/model.md, 'State layout'): ``[x1, x2, xh]``.
The kernels below step it in one of :data:`COORDINATES`; :func:`to_layout` converts back."""

ERROR_STATES = Layout([*plant.STATES, State("e", "rad/s", INTERNAL, "$e$", "observer error x2 - xh")])
"""The kernels' state in error coordinates ``[x1, x2, e]`` (for code that steps them directly, such as a
return map)."""


def layout(cfg=None) -> Layout:
    """The written state layout of ``cfg``'s closed loop (:func:`fricobs.model.layout.for_config`; without a
    config the thesis's ``[x1, x2, xh]``)."""
    return LAYOUT if cfg is None else for_config(cfg)


@kernel
def split(y, coords, p):
    """``(x1, x2, xh, e)`` of a state in any coordinate system."""
    if coords == ERROR:
        return y[0], y[1], y[1] - y[2], y[2]
    if coords == LOGERR:
        e = p[ESIGN] * np.exp(y[2])
        return y[0], y[1], y[1] - e, e
    return y[0], y[1], y[2], y[1] - y[2]


@jit
def smooth_torques(x1, x2, xh, e, p, coords):
    """:func:`torques` of the smooth model (3.1)."""
    r = p[R]
    uc = controller.pd(x1, xh, p)
    f = fr.smooth(x2, p)
    fc = fr.smooth(xh, p)
    if coords != ESTIMATE:
        d = -r * e * fr.smooth_mean_slope(x2, e, p) + (r - 1.0) * f
    else:
        d = r * fc - f
    return uc, uc + r * fc, f, fc, d


@jit
def switch_torques(x1, x2, xh, e, p, coords):
    """:func:`torques` of the switch treatment (4.50)/(4.52)."""
    r = p[R]
    uc = controller.pd(x1, xh, p)
    fc = fr.switch_compensation(uc, xh, p)
    u = uc + r * fc
    f = fr.switch(u, x2, p)
    eta = p[ETA]
    if coords != ESTIMATE and abs(x2) > eta and abs(xh) > eta and fr.same_side(x2, xh):
        # both in slip on one side: r fc - f = -r e sgn(x2) g-mean-slope + (r-1) f
        S = fr.stribeck_mean_slope(x2, e, p, fr.side(x2)) * fr.sgn(x2)
        d = -r * e * S + (r - 1.0) * f
    else:
        d = r * fc - f
    return uc, uc + r * fc, f, fc, d


@kernel
def torques(x1, x2, xh, e, p, coords, law):
    """Torques of the loop: ``(uc, u, f, fc, d)`` with ``d = r fc - f``, Nm, for the friction
    law ``law`` (``p[MODEL]``'s code; a constant where the model's family fixes it, so that
    only its branch is compiled, :mod:`.kernels`).

    In error coordinates ``d`` is formed without cancellation where both
    velocities are on one smooth branch of the friction curve.
    """
    if law == SMOOTH:
        return smooth_torques(x1, x2, xh, e, p, coords)
    return switch_torques(x1, x2, xh, e, p, coords)


@kernel
def field(y, p, coords, law, out):
    """Write the closed-loop vector field at ``y`` into ``out`` (smooth model or switch
    treatment, by the friction law ``law``, see :func:`torques`). The compiled dispatch
    (:func:`fricobs.model.kernels.rhs`) calls :func:`smooth_field` or :func:`switch_field` itself,
    so that only one of them is inlined and compiled."""
    if law == SMOOTH:
        smooth_field(y, p, coords, out)
    else:
        switch_field(y, p, coords, out)


@kernel
def smooth_field(y, p, coords, out):
    """:func:`field` of the smooth model (3.1)."""
    x1, x2, xh, e = split(y, coords, p)
    Jm = p[J]
    bp = plant_b(x2, p)
    if coords != ESTIMATE:
        # the hot path of the smooth model: one mean slope, friction only where r != 1
        r = p[R]
        S, f = fr.smooth_mean_slope_and_value(x2, e, p)
        d = -r * e * S
        if r != 1.0:
            d += (r - 1.0) * f
        uc = controller.pd(x1, xh, p)
        out[0] = x2
        out[1] = (uc - bp * x2 + d) / Jm
        bo = p[B_OBS]
        if coords == ERROR:
            out[2] = ((bo - bp) * x2 - (p[L] * Jm + bo) * e + d) / Jm
        else:  # LOGERR (r = 1, bo = bp): w' = e'/e
            out[2] = -(p[L] * Jm + bo + S) / Jm
        return
    _generic_field(x1, x2, xh, e, p, coords, SMOOTH, bp, Jm, out)


@kernel
def switch_field(y, p, coords, out):
    """:func:`field` of the switch treatment (4.50)/(4.52)."""
    x1, x2, xh, e = split(y, coords, p)
    Jm = p[J]
    bp = plant_b(x2, p)
    if coords == ERROR and abs(x2) > p[ETA] and abs(xh) > p[ETA] and fr.same_side(x2, xh):
        # the hot path of the switch model: both in slip on one side
        r = p[R]
        sg = fr.sgn(x2)
        g_c, g_a, dg_de = fr.stribeck_pair(x2, e, p, fr.side(x2))
        d = -r * e * dg_de * sg + (r - 1.0) * g_c * sg
        uc = controller.pd(x1, xh, p)
        bo = p[B_OBS]
        out[0] = x2
        out[1] = (uc - bp * x2 + d) / Jm
        out[2] = ((bo - bp) * x2 - (p[L] * Jm + bo) * e + d) / Jm
        return
    _generic_field(x1, x2, xh, e, p, coords, SWITCH, bp, Jm, out)


@kernel
def _generic_field(x1, x2, xh, e, p, coords, law, bp, Jm, out):
    """The field from the loop's torques (:func:`torques`), where no hot path applies."""
    uc, u, f, fc, d = torques(x1, x2, xh, e, p, coords, law)
    x2dot = (uc - bp * x2 + d) / Jm
    out[0] = x2
    out[1] = x2dot
    if coords == ERROR:
        # e' = x2' - xh' with the b1 x1 terms cancelled analytically
        bo = p[B_OBS]
        out[2] = ((bo - bp) * x2 - (p[L] * Jm + bo) * e + d) / Jm
    elif coords == LOGERR:
        out[2] = log_error_rate(x2, e, p, law)
    else:
        out[2] = observer.rate(x1, x2, xh, p)


@kernel
def log_error_rate(x2, e, p, law):
    """``w' = e'/e`` for ``r = 1`` and ``b_obs`` equal to the plant's ``b``, 1/s.

    ``e' = -((L J + b) e + e S)/J`` with ``S`` the mean slope of the friction
    on ``[xh, x2]`` (smooth (3.1) or, both in slip on one side, the switch
    model's Stribeck branch); ``e`` may have underflowed to 0 (then ``S`` is
    the slope at ``x2``).
    """
    Jm = p[J]
    if law == SMOOTH:
        S = fr.smooth_mean_slope(x2, e, p)
    else:
        S = fr.stribeck_mean_slope(x2, e, p, fr.side(x2)) * fr.sgn(x2)
    return -(p[L] * Jm + p[B_OBS] + S) / Jm


@kernel
def _friction_partials(x1, x2, xh, p, law):
    """Partials of ``g2 = uc + r fc - f`` w.r.t. ``(x1, x2, xh)``."""
    n1 = p[N1]
    n2 = p[N2]
    r = p[R]
    if law == SMOOTH:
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


@kernel
def jacobian(y, p, coords, law, out):
    """Write the analytic Jacobian of :func:`field` at ``y`` into ``out`` (3x3); ``law`` as in
    :func:`torques` (any other than smooth: the switch model's partials)."""
    x1, x2, xh, e = split(y, coords, p)
    Jm = p[J]
    g1, g2, g3 = _friction_partials(x1, x2, xh, p, law)
    # Jacobian in xb = [x1, x2, xh]
    a10 = g1 / Jm
    a11 = (g2 - plant_b(x2, p)) / Jm
    a12 = g3 / Jm
    if coords == ESTIMATE:
        out[0, 0], out[0, 1], out[0, 2] = 0.0, 1.0, 0.0
        out[1, 0], out[1, 1], out[1, 2] = a10, a11, a12
        out[2, 0], out[2, 1], out[2, 2] = -p[N1] / Jm, p[L], -observer_pole(p)
        return
    # xc = [x1, x2, e], xh = x2 - e: d/dx2|c = d/dx2|b + d/dxh|b, d/de|c = -d/dxh|b.
    # The e' row is formed from e' = ((bo - bp) x2 - (L J + bo) e + d)/J itself, not
    # as a difference of rows, so its zeros are exact and Newton keeps e = 0 at 0.
    out[0, 0], out[0, 1], out[0, 2] = 0.0, 1.0, 0.0
    out[1, 0], out[1, 1], out[1, 2] = a10, a11 + a12, -a12
    bo = p[B_OBS]
    dd_dxh = g3 + p[N2]  # partials of d = r fc - f
    out[2, 0] = (g1 + p[N1]) / Jm
    out[2, 1] = (bo - plant_b(x2, p) + g2 + dd_dxh) / Jm
    out[2, 2] = (-(p[L] * Jm + bo) - dd_dxh) / Jm
    if coords == LOGERR:
        # w = log|e|: d/dw = e d/de; w' = e'/e. The x2-derivative of w' is formed
        # by a difference quotient of w' itself (no division by a tiny e)
        out[1, 2] *= e
        out[2, 0] = 0.0
        h = 1e-7 * (abs(x2) + 1e-9)
        out[2, 1] = (log_error_rate(x2 + h, e, p, law) - log_error_rate(x2 - h, e, p, law)) / (2.0 * h)
        out[2, 2] = out[2, 2] - log_error_rate(x2, e, p, law) if e != 0.0 else 0.0


def _record(p):
    return p if isinstance(p, tuple) else tuple(float(v) for v in p)


def vector_field(y, p, coords: str = "error") -> np.ndarray:
    """Convenience wrapper: the vector field as a new array."""
    out = np.empty(3)
    rec = _record(p)
    field(np.asarray(y, dtype=float), rec, COORDINATES[coords], rec[MODEL], out)
    return out


def jacobian_matrix(y, p, coords: str = "error") -> np.ndarray:
    """Convenience wrapper: the analytic Jacobian as a new 3x3 array."""
    out = np.empty((3, 3))
    rec = _record(p)
    jacobian(np.asarray(y, dtype=float), rec, COORDINATES[coords], rec[MODEL], out)
    return out


def observer_error(x, layout: Layout = LAYOUT) -> np.ndarray:
    """``e = x2 - xh`` of states in ``layout`` (rows or one vector), rad/s."""
    return layout.column(x, "x2") - layout.column(x, "xh")


def to_error(xb) -> np.ndarray:
    """A state of :data:`LAYOUT` in error coordinates: ``[x1, x2, xh] -> [x1, x2, e]``."""
    xb = np.asarray(xb, dtype=float)
    return np.array([xb[0], xb[1], xb[1] - xb[2]])


def kernel_state(x0, coords, p) -> np.ndarray:
    """The kernels' state in ``coords`` of a state ``x0`` of :data:`LAYOUT`; in log-error coordinates
    ``p[ESIGN]`` must hold the sign of ``e`` (:func:`error_sign`)."""
    x0 = np.asarray(x0, dtype=float)
    if coords == LOGERR:
        return np.array([x0[0], x0[1], np.log(abs(x0[1] - x0[2]))])
    if coords == ERROR:
        return to_error(x0)
    return x0.copy()


def to_layout(ys, coords, p, layout: Layout = LAYOUT):
    """``(x, e, log10|e|)`` of kernel rows ``ys`` in ``coords``: ``x`` in ``layout`` (error and log-error
    coordinates: the thesis loop's :data:`LAYOUT`), ``e`` as integrated (not recomputed by subtraction
    where the kernels step it)."""
    if coords == LOGERR:
        w = ys[:, 2]
        e = p[ESIGN] * np.exp(w)
        x = np.column_stack([ys[:, 0], ys[:, 1], ys[:, 1] - e])
        return x, e, w / np.log(10.0)
    if coords == ERROR:
        x = np.column_stack([ys[:, 0], ys[:, 1], ys[:, 1] - ys[:, 2]])
        e = ys[:, 2].copy()
    else:
        x = ys.copy()
        e = observer_error(x, layout)
    with np.errstate(divide="ignore"):
        return x, e, np.log10(np.abs(e))


def with_held_estimate(plant_rows, xh) -> np.ndarray:
    """States of :data:`LAYOUT` from plant rows (``plant.LAYOUT``) and the estimate held on each row
    (the sampled-data loop's dense output)."""
    return LAYOUT.stack(**{name: plant.LAYOUT.column(plant_rows, name) for name in plant.LAYOUT.names}, xh=xh)


# --------------------------------------------- event treatment: slip phases

# slip modes 1..4 (fricobs.modes): (sgn x2, sgn xh) = (+,+), (+,-), (-,+), (-,-)


@kernel
def slip_mode(sx, sh):
    """Mode code of a slip phase with ``x2`` on side ``sx`` and ``xh`` on side ``sh``."""
    return 1 + (2 if sx < 0.0 else 0) + (1 if sh < 0.0 else 0)


@kernel
def mode_signs(mode):
    """``(sx, sh)`` of a slip mode code."""
    m = mode - 1
    return (-1.0 if m >= 2 else 1.0), (-1.0 if m % 2 == 1 else 1.0)


@kernel
def slip_torques(x1, x2, xh, e, p, coords, sx, sh):
    """``(uc, u, f, fc, d)`` in a slip phase of the event treatment (4.1)/(4.2)."""
    r = p[R]
    ox = fr.POS if sx > 0.0 else fr.NEG
    oh = fr.POS if sh > 0.0 else fr.NEG
    uc = controller.pd(x1, xh, p)
    f = sx * fr.stribeck_branch(x2, p, ox, sx)
    fc = sh * fr.stribeck_branch(xh, p, oh, sh)
    if coords == ERROR and sx == sh:
        if p[ox + fr.BETA] == 1.0:
            # g(xh) - g(x2) = dF exp(-sx x2/vs) expm1(sx e/vs), exact for any e
            vs = p[ox + fr.VS]
            dF = p[ox + fr.FS] - p[ox + fr.FC]
            dg = dF * np.exp(-sx * x2 / vs) * np.expm1(sx * e / vs)
        elif fr.same_side(x2, xh):
            dg = -e * fr.stribeck_mean_slope(x2, e, p, ox)
        else:
            dg = fc * sh - f * sx
        d = r * sx * dg + (r - 1.0) * f
    else:
        d = r * fc - f
    return uc, uc + r * fc, f, fc, d


@kernel
def _slip_rates(x1, x2, xh, e, uc, d, bp, p, coords, out):
    """The rates of a slip phase from its PD torque ``uc``, friction difference ``d`` and the plant's viscous
    coefficient ``bp`` on the phase's side (the observer's model: ``p``'s)."""
    Jm = p[J]
    out[0] = x2
    out[1] = (uc - bp * x2 + d) / Jm
    if coords == ERROR:
        bo = p[B_OBS]
        out[2] = ((bo - bp) * x2 - (p[L] * Jm + bo) * e + d) / Jm
    else:
        out[2] = observer.rate(x1, x2, xh, p)


@kernel
def slip_field(y, p, coords, mode, out):
    """Vector field of a slip phase (mode 1..4) of the event treatment."""
    sx, sh = mode_signs(mode)
    x1, x2, xh, e = split(y, coords, p)
    uc, u, f, fc, d = slip_torques(x1, x2, xh, e, p, coords, sx, sh)
    _slip_rates(x1, x2, xh, e, uc, d, p[(fr.POS if sx > 0.0 else fr.NEG) + B], p, coords, out)


@kernel
def slip_torques_drifting(x1, x2, xh, e, p, q, coords, sx, sh):
    """:func:`slip_torques` under a drifting friction: the plant's friction from ``q`` (the record with the
    plant's levels at the time, :func:`fricobs.model.adaptive.drifted`), the compensation from ``p`` (its
    nominal levels), so ``d = r fc - f`` is the plain difference (the curves are no longer one)."""
    ox = fr.POS if sx > 0.0 else fr.NEG
    oh = fr.POS if sh > 0.0 else fr.NEG
    uc = controller.pd(x1, xh, p)
    f = sx * fr.stribeck_branch(x2, q, ox, sx)
    fc = sh * fr.stribeck_branch(xh, p, oh, sh)
    return uc, uc + p[R] * fc, f, fc, p[R] * fc - f


@kernel
def slip_field_drifting(y, p, q, coords, mode, out):
    """:func:`slip_field` under a drifting friction (``q``: the plant's levels at the time, see
    :func:`slip_torques_drifting`); the observer's model keeps ``p``'s."""
    sx, sh = mode_signs(mode)
    x1, x2, xh, e = split(y, coords, p)
    uc, u, f, fc, d = slip_torques_drifting(x1, x2, xh, e, p, q, coords, sx, sh)
    _slip_rates(x1, x2, xh, e, uc, d, q[(fr.POS if sx > 0.0 else fr.NEG) + B], p, coords, out)


@kernel
def event_torques_drifting(y, p, q, coords, mode):
    """:func:`event_torques` under a drifting friction (``q``: the plant's levels at the row's time): the
    compensation and ``u`` from ``p``, the friction (in stick: ``u`` held up to the static level) from ``q``."""
    x1, x2, xh, e = split(y, coords, p)
    if mode > 0:
        sx, sh = mode_signs(mode)
        uc, u, f, fc, d = slip_torques_drifting(x1, x2, xh, e, p, q, coords, sx, sh)
    else:
        uc, fc, u = controller.torque(x1, xh, p)
        f = fr.nonsmooth(u, 0.0, q)
    return uc, u, f, fc


@jit
def rhs(y, p, coords, mode, out):
    """Dispatch: mode 0 is the continuous model (smooth or switch, by ``p[MODEL]``), 1..4 slip
    phases. (The integrators call :func:`fricobs.model.kernels.rhs`, which compiles one model.)"""
    if mode == 0:
        field(y, p, coords, p[MODEL], out)
    else:
        slip_field(y, p, coords, mode, out)


@kernel
def event_torques(y, p, coords, mode):
    """``(uc, u, f, fc)`` of a state of the event treatment in its kernel mode (-1: stick, see hybrid;
    1..4 slip). (The smooth and switch models' are :func:`smooth_torques`, :func:`switch_torques`.)"""
    x1, x2, xh, e = split(y, coords, p)
    if mode > 0:
        sx, sh = mode_signs(mode)
        uc, u, f, fc, d = slip_torques(x1, x2, xh, e, p, coords, sx, sh)
    else:  # stick (event treatment): x2 = 0, friction balances u (4.1)
        uc, fc, u = controller.torque(x1, xh, p)
        f = fr.nonsmooth(u, 0.0, p)
    return uc, u, f, fc
