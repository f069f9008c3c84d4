"""The kernel contract: every model the compiled integrators can run.

The integrators call ``rhs(t, y, p, model, u, out)`` and
``jacobian(t, y, p, model, u, out)``: time ``t`` (s), state ``y``, parameter
record ``p`` (:mod:`fricobs.params`, a tuple), a model code, a held input
``u`` (Nm for the plant; unused by closed loops) and the output array. The
model code selects the block or composition:

* closed loops (:mod:`.loop`), ``loop_model(coords, mode)``: coordinates
  ``ERROR`` / ``ESTIMATE`` / ``LOGERR`` (3 states), ``mode`` 0 for the smooth
  and switch models, 1..4 for the slip phases of the event treatment
  (:mod:`fricobs.modes`);
* the plant alone with ``u`` held (:mod:`.plant`, 2 states): ``PLANT``
  (smooth or switch friction) and ``PLANT_SLIP_POS`` / ``PLANT_SLIP_NEG``;
* ``VAN_DER_POL`` (:mod:`.testset`), a model from outside the thesis.

Why codes and not function arguments: numba cannot cache a function that
takes another compiled function as an argument (measured: a cache miss in
every new process, because the argument's type is the function object), and
a cold compile costs seconds. One compiled dispatch keeps the on-disk cache
working across processes and Dask workers.
"""

from __future__ import annotations

import numpy as np

from .._jit import jit, kernel
from ..params import E_ABSOLUTE
from . import loop, plant, testset

LOOP_MODES = 5  # mode 0 (continuous) and slip modes 1..4
PLANT = 16
PLANT_SLIP_POS = 17
PLANT_SLIP_NEG = 18
VAN_DER_POL = 20

NSTATES = {PLANT: 2, PLANT_SLIP_POS: 2, PLANT_SLIP_NEG: 2, VAN_DER_POL: 2}  # loops: 3


def loop_model(coords: int, mode: int = 0) -> int:
    """Model code of the closed loop in ``coords`` (:mod:`.loop`) and ``mode``."""
    return coords * LOOP_MODES + mode


@kernel
def coords_of(model):
    """Loop coordinates of a model code; -1 for models that are not closed loops."""
    if model < 3 * LOOP_MODES:
        return model // LOOP_MODES
    return -1


@jit
def rhs(t, y, p, model, u, out):
    """Write ``y'`` of ``model`` at ``(t, y)`` with input ``u`` into ``out``."""
    if model < 3 * LOOP_MODES:
        mode = model % LOOP_MODES
        if mode == 0:
            loop.field(y, p, model // LOOP_MODES, out)
        else:
            loop.slip_field(y, p, model // LOOP_MODES, mode, out)
    elif model == PLANT:
        plant.field(t, y, p, u, out)
    elif model == PLANT_SLIP_POS:
        plant.slip_field(t, y, p, u, 1.0, out)
    elif model == PLANT_SLIP_NEG:
        plant.slip_field(t, y, p, u, -1.0, out)
    else:
        testset.van_der_pol(t, y, p, out)


@jit
def jacobian(t, y, p, model, u, out):
    """Write the Jacobian ``d y' / d y`` of ``model`` into ``out``."""
    if model < 3 * LOOP_MODES:
        loop.jacobian(y, p, model // LOOP_MODES, out)
    elif model == PLANT:
        plant.jacobian(t, y, p, u, out)
    elif model == PLANT_SLIP_POS:
        plant.slip_jacobian(t, y, p, u, 1.0, out)
    elif model == PLANT_SLIP_NEG:
        plant.slip_jacobian(t, y, p, u, -1.0, out)
    else:
        testset.van_der_pol_jacobian(t, y, p, out)


@kernel
def error_weights(y, y_new, rtol, atol, scale, model, p):
    """Error weights ``atol + rtol |y|`` of a step.

    In log-error coordinates with ``simulation.error_accuracy: absolute`` the
    tolerances apply to the physical ``e = sigma exp(w)`` instead, as in error
    coordinates: ``|de| = |e| |dw|`` gives the weight ``atol/|e| + rtol`` for
    ``w``. With ``relative`` (default) ``w`` itself gets them, so ``e`` keeps a
    relative accuracy of about ``atol`` however small it gets.
    """
    for i in range(y.shape[0]):
        scale[i] = atol + rtol * max(abs(y[i]), abs(y_new[i]))
    if coords_of(model) == loop.LOGERR and p[E_ABSOLUTE] == 1.0:
        ew = np.exp(max(y[2], y_new[2]))
        scale[2] = atol / ew + rtol if ew > 0.0 else 1e300


X2 = 0  # event kinds: zero crossings of x2 (slip ends), xh (compensation branch), e (observer error)
XH = 1
ERR = 2


@jit
def event_value(y, p, model, kind):
    """Value of event function ``kind``; closed loops: ``x2``, ``xh`` or ``e``; plant: ``x2``."""
    c = coords_of(model)
    if c < 0:
        return y[1] if kind == X2 else 0.0
    x1, x2, xh, e = loop.split(y, c, p)
    if kind == X2:
        return x2
    if kind == XH:
        return xh
    return e
