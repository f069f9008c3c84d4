"""The kernel contract: every model the compiled integrators can run.

The integrators call ``rhs(t, y, p, model, u, out)`` and
``jacobian(t, y, p, model, u, out)``: time ``t`` (s), state ``y``, parameter
record ``p`` (:mod:`fricobs.params`, a tuple), a model, a held input ``u`` (Nm
for the plant; unused by closed loops) and the output array.

A model is a tuple of ints ``(family, a, b, 0, ...)`` whose *length is its family*:

* closed loops (:mod:`.loop`, 3 states), ``loop_model(coords, friction, mode)``:
  ``LOOP_SMOOTH`` and ``LOOP_SWITCH`` (the smooth model, the switch treatment) and
  ``LOOP_SLIP`` (a slip phase 1..4 of the event treatment, :mod:`fricobs.modes`), with
  ``a`` the coordinates ``ERROR`` / ``ESTIMATE`` / ``LOGERR`` and ``b`` the slip mode;
* the plant alone with ``u`` held (:mod:`.plant`, 2 states), ``plant_model(friction)``:
  ``PLANT_SMOOTH``, ``PLANT_SWITCH``, and ``PLANT_SLIP`` with ``a`` the side (+1 or -1:
  :data:`PLANT_SLIP_POS`, :data:`PLANT_SLIP_NEG`);
* :data:`VAN_DER_POL` (:mod:`.testset`), a model from outside the thesis;
* ``PLANT_LUGRE`` (:data:`PLANT_LUGRE_MODEL`): the plant with LuGre friction, ``[x1, x2, z]``, under a held
  torque (the sampled-data loop with ``friction.model: lugre``);
* ``ARM`` (:mod:`.arm`): the loop of an arm of n joints, ``3 n`` states; its parameter record is a float
  array (:func:`fricobs.model.arm.pack`), not the one-link tuple; ``ARM_PLANT``: the arm alone, ``2 n``
  states, under the torques held in that array (the sampled-data loop);
* ``LOOP_COMPOSED`` (:mod:`.composed`): a loop of any other blocks, each block's rows written once,
  with the friction law and the blocks' state columns as entries (:func:`fricobs.model.composed.model`),
  and, last, the addresses of its field and stage loop compiled for its composition (0: none;
  :mod:`.specialised`).

Why a tuple's length: numba rewrites ``len()`` of a tuple argument to a constant and
prunes the branches of the other families before it types them, and the friction
law passed down as a constant is pruned the same way inside the inlined blocks. A
kernel compiled for one family therefore contains only that family's equations:
the default command (the switch loop) compiles about a third of what one kernel for
every model did (``bench/cold_start.py``). The tuple's entries are the choices made
at run time (coordinates, slip mode, side). Why not function arguments: numba cannot
cache a function that takes another compiled function as an argument (measured: a
cache miss in every new process, because the argument's type is the function
object), and a cold compile costs seconds.
"""

from __future__ import annotations

import numpy as np

from .._jit import jit, kernel
from ..params import DRIFT, E_ABSOLUTE, EVENT, SMOOTH, SWITCH, T_ORIGIN
from . import adaptive, arm, composed, loop, plant, testset

# families: the length of the model tuple (at least 3: family, a, b)
LOOP_SMOOTH = 3
LOOP_SWITCH = 4
LOOP_SLIP = 5
PLANT_SMOOTH = 6
PLANT_SWITCH = 7
PLANT_SLIP = 8
VAN_DER_POL_FAMILY = 9
LOOP_COMPOSED = composed.FAMILY  # 17
PLANT_LUGRE = 13
ARM = arm.FAMILY  # 15
ARM_PLANT = arm.PLANT_FAMILY  # 16
FAMILY_NAMES = {ARM: "arm (several joints)", ARM_PLANT: "arm alone (held torques)", PLANT_LUGRE: "plant (LuGre)",
                LOOP_SMOOTH: "loop (smooth)", LOOP_SWITCH: "loop (switch)", LOOP_SLIP: "loop (slip phase)",
                PLANT_SMOOTH: "plant (smooth)", PLANT_SWITCH: "plant (switch)", PLANT_SLIP: "plant (slip phase)",
                VAN_DER_POL_FAMILY: "van der Pol", LOOP_COMPOSED: "loop (composed blocks)"}
NSTATES = {LOOP_SMOOTH: len(loop.LAYOUT), LOOP_SWITCH: len(loop.LAYOUT), LOOP_SLIP: len(loop.LAYOUT),
           PLANT_SMOOTH: len(plant.LAYOUT), PLANT_SWITCH: len(plant.LAYOUT), PLANT_SLIP: len(plant.LAYOUT),
           VAN_DER_POL_FAMILY: testset.VAN_DER_POL_STATES, PLANT_LUGRE: len(plant.LUGRE_LAYOUT)}
"""States of each family's kernels (the integrators' buffers are sized by it)."""


def make_model(family: int, a: int = 0, b: int = 0) -> tuple:
    """The model tuple of ``family`` with entries ``a`` (coordinates or side) and ``b`` (slip mode)."""
    if family not in FAMILY_NAMES:
        raise ValueError(f"unknown model family {family}")
    return (int(family), int(a), int(b)) + (0,) * (family - 3)


def loop_model(coords: int, friction, mode: int = 0) -> tuple:
    """The closed loop in ``coords`` (:mod:`.loop`) with the friction law ``friction`` (the
    record's ``p[MODEL]``: smooth, switch or event) and, for the event treatment, slip ``mode`` 1..4."""
    friction = int(friction)
    if mode:
        if friction != EVENT:
            raise ValueError("slip phases (mode 1..4) belong to the event treatment")
        return make_model(LOOP_SLIP, coords, mode)
    if friction == EVENT:
        raise ValueError("the event treatment integrates slip phases (mode 1..4) only")
    return make_model(LOOP_SMOOTH if friction == SMOOTH else LOOP_SWITCH, coords)


def plant_model(friction) -> tuple:
    """The plant alone under a held torque, with smooth or switch friction (``p[MODEL]``)."""
    friction = int(friction)
    if friction == EVENT:
        raise ValueError("the event treatment's plant slips on one side: PLANT_SLIP_POS or PLANT_SLIP_NEG")
    return make_model(PLANT_SMOOTH if friction == SMOOTH else PLANT_SWITCH)


PLANT_LUGRE_MODEL = make_model(PLANT_LUGRE)
"""The plant with LuGre friction under a held torque (sampled-data loops): ``[x1, x2, z]``."""
PLANT_SLIP_POS = make_model(PLANT_SLIP, 1)
PLANT_SLIP_NEG = make_model(PLANT_SLIP, -1)
VAN_DER_POL = make_model(VAN_DER_POL_FAMILY)


def family(model: tuple) -> int:
    """The family of a model tuple (its length)."""
    return len(model)


def nstates(model: tuple) -> int:
    """Number of states the kernels of ``model`` step (a composed loop: its layout's, an entry of the tuple)."""
    if len(model) == ARM:
        return arm.nstates(model)
    if len(model) == ARM_PLANT:
        return 2 * int(model[arm.N])
    return int(model[composed.N]) if len(model) == LOOP_COMPOSED else NSTATES[len(model)]


@kernel
def slip_loop_model(coords, mode):
    """In compiled code: the loop in a slip phase ``mode`` (the tuple of :func:`loop_model`)."""
    return (LOOP_SLIP, coords, mode, 0, 0)


@kernel
def plant_slip_model(side):
    """In compiled code: the plant slipping on ``side`` (+1 or -1)."""
    return (PLANT_SLIP, side, 0, 0, 0, 0, 0, 0)


@kernel
def coords_of(model):
    """Loop coordinates of a model; -1 for models that are not closed loops."""
    if len(model) <= LOOP_SLIP:
        return model[1]
    return -1


@kernel
def _plant_rhs(t, y, p, model, u, out):
    """The field of the plant alone (families ``PLANT_*``) with the record ``p``."""
    if len(model) == PLANT_SMOOTH:
        plant.field(t, y, p, u, SMOOTH, out)
    elif len(model) == PLANT_SWITCH:
        plant.field(t, y, p, u, SWITCH, out)
    elif len(model) == PLANT_SLIP:
        plant.slip_field(t, y, p, u, 1.0 if model[1] > 0 else -1.0, out)
    else:
        plant.lugre_field(t, y, p, u, out)


@kernel
def _plant_jacobian(t, y, p, model, u, out):
    """The Jacobian of :func:`_plant_rhs`."""
    if len(model) == PLANT_SMOOTH:
        plant.jacobian(t, y, p, u, SMOOTH, out)
    elif len(model) == PLANT_SWITCH:
        plant.jacobian(t, y, p, u, SWITCH, out)
    elif len(model) == PLANT_SLIP:
        plant.slip_jacobian(t, y, p, u, 1.0 if model[1] > 0 else -1.0, out)
    else:
        plant.lugre_jacobian(t, y, p, u, out)


@kernel
def _plant_rows(t, y, p, model, u, out):
    """:func:`_plant_rhs` with the plant's levels at ``t`` where its friction drifts."""
    if p[DRIFT] != 0.0:
        _plant_rhs(t, y, adaptive.drifted(t, p), model, u, out)
    else:
        _plant_rhs(t, y, p, model, u, out)


@kernel
def _plant_jacobian_at(t, y, p, model, u, out):
    """:func:`_plant_jacobian` with the plant's levels at ``t`` where its friction drifts."""
    if p[DRIFT] != 0.0:
        _plant_jacobian(t, y, adaptive.drifted(t, p), model, u, out)
    else:
        _plant_jacobian(t, y, p, model, u, out)


@jit
def rhs(t, y, p, model, u, out):
    """Write ``y'`` of ``model`` at ``(t, y)`` with input ``u`` into ``out``."""
    if len(model) == LOOP_SMOOTH:
        loop.smooth_field(y, p, model[1], out)
    elif len(model) == LOOP_SWITCH:
        loop.switch_field(y, p, model[1], out)
    elif len(model) == LOOP_SLIP:  # a slip phase of the event treatment, its plant's levels drifting or not
        if p[DRIFT] != 0.0:
            loop.slip_field_drifting(y, p, adaptive.drifted(t, p), model[1], model[2], out)
        else:
            loop.slip_field(y, p, model[1], model[2], out)
    elif len(model) == PLANT_SMOOTH:  # the plant alone, its friction drifting or not (the sampled-data loop)
        _plant_rows(t, y, p, model, u, out)
    elif len(model) == PLANT_SWITCH:
        _plant_rows(t, y, p, model, u, out)
    elif len(model) == PLANT_SLIP:
        _plant_rows(t, y, p, model, u, out)
    elif len(model) == PLANT_LUGRE:
        _plant_rows(t, y, p, model, u, out)
    elif len(model) == LOOP_COMPOSED:
        composed.field(t, y, p, model, out)
    elif len(model) == ARM:
        arm.field(t, y, p, model, out)
    elif len(model) == ARM_PLANT:
        arm.plant_field(t, y, p, model, out)
    else:
        testset.van_der_pol(t, y, p, out)


@jit
def jacobian(t, y, p, model, u, out):
    """Write the Jacobian ``d y' / d y`` of ``model`` into ``out``."""
    if len(model) == LOOP_SMOOTH:
        loop.jacobian(y, p, model[1], SMOOTH, out)
    elif len(model) == LOOP_SWITCH:
        loop.jacobian(y, p, model[1], SWITCH, out)
    elif len(model) == LOOP_SLIP:
        loop.jacobian(y, p, model[1], EVENT, out)  # (unused: the event treatment's phases are explicit)
    elif len(model) == PLANT_SMOOTH:
        _plant_jacobian_at(t, y, p, model, u, out)
    elif len(model) == PLANT_SWITCH:
        _plant_jacobian_at(t, y, p, model, u, out)
    elif len(model) == PLANT_SLIP:
        _plant_jacobian_at(t, y, p, model, u, out)
    elif len(model) == PLANT_LUGRE:
        _plant_jacobian_at(t, y, p, model, u, out)
    elif len(model) == LOOP_COMPOSED:
        composed.jacobian(t, y, p, model, out)
    elif len(model) == ARM:
        arm.jacobian(t, y, p, model, out)
    elif len(model) == ARM_PLANT:
        arm.jacobian(t, y, p, model, out)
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
    if len(model) == LOOP_COMPOSED:
        x2, xh = y[model[composed.X2]], y[model[composed.XH]]
        return x2 if kind == X2 else (xh if kind == XH else x2 - xh)
    if len(model) > LOOP_SLIP:
        return y[1] if kind == X2 else 0.0
    x1, x2, xh, e = loop.split(y, model[1], p)
    if kind == X2:
        return x2
    if kind == XH:
        return xh
    return e


TORQUES = ("uc", "u", "friction", "compensation")
"""The columns :func:`trajectory_torques` writes, in order: PD torque, total torque, friction, compensation (Nm)."""


@jit
def trajectory_torques(ts, ys, p, model, modes, out):
    """``(uc, u, f, fc)`` (:data:`TORQUES`) of a closed loop ``model`` for every row of ``ys`` at the times ``ts``
    (read by a drifting friction, with ``p[T_ORIGIN]`` their origin) into ``out`` (N x 4);
    ``modes``: the event treatment's kernel mode of each row (:mod:`fricobs.modes`; unused by the
    smooth and switch models)."""
    coords = model[1]
    for i in range(ys.shape[0]):
        if len(model) == LOOP_SMOOTH:
            x1, x2, xh, e = loop.split(ys[i], coords, p)
            uc, u, f, fc, d = loop.smooth_torques(x1, x2, xh, e, p, coords)
        elif len(model) == LOOP_SWITCH:
            x1, x2, xh, e = loop.split(ys[i], coords, p)
            uc, u, f, fc, d = loop.switch_torques(x1, x2, xh, e, p, coords)
        elif len(model) == LOOP_COMPOSED:
            uc, u, f, fc, u_command = composed.torques(ts[i], ys[i], p, model)
        elif p[DRIFT] != 0.0:  # the event treatment's, the plant's levels at the row's time
            uc, u, f, fc = loop.event_torques_drifting(ys[i], p, adaptive.drifted(ts[i] - p[T_ORIGIN], p), coords,
                                                       modes[i])
        else:
            uc, u, f, fc = loop.event_torques(ys[i], p, coords, modes[i])
        out[i, 0] = uc
        out[i, 1] = u
        out[i, 2] = f
        out[i, 3] = fc
