"""Composed loops compiled for their own composition: the integrators' stage evaluations at the cost of a
hand-written field.

The composed kernel (:func:`fricobs.model.composed.field`) serves every combination of blocks with one
compiled copy: the friction laws and the blocks' columns are entries of the model tuple, read at run time.
That generality costs a stage evaluation about as much again as the field's own arithmetic (branches on the
entries, and a compiled call that passes the 37-entry record and the model on every stage).

:func:`model` compiles the field once more for one composition, its model tuple a constant (the branches of
the other blocks vanish at compile time), as a C callback whose arguments are four pointers (``t``, the
state, the record as an array, the output). Its address is the model's :data:`~fricobs.model.composed.FIELD`
entry; the integrators call it through :func:`stage_rhs` where they evaluate their stages, passing the record
as the array they fill once per call (:func:`record_array`). The arithmetic is the composed field's own, in
the same order, so a specialised run gives the same bits as the generic one (``tests/test_specialised.py``).

The callback is cached on disk like every kernel (numba keys a closure's cache entry by its captured
values), so a composition compiles once per numerics version, about a second. An address is valid in the
process that compiled or loaded it only: :func:`model` is called where a run is prepared, never pickled
with it.
"""

from __future__ import annotations

import numba
import numpy as np
from llvmlite import ir
from numba import types
from numba.extending import intrinsic, overload

from .._jit import kernel
from ..params import NPAR
from . import composed

_SIGNATURE = types.void(types.float64, types.CPointer(types.float64), types.CPointer(types.float64),
                        types.CPointer(types.float64))
_COMPILED: dict[tuple, object] = {}  # composition -> its callback (kept alive: the address is its code's)


def model(m: tuple) -> tuple:
    """The composed model ``m`` with its :data:`~fricobs.model.composed.FIELD` entry set to the address of
    the field compiled for its composition (compiled or loaded from the cache on first use). Without
    compilation (``NUMBA_DISABLE_JIT=1``) ``m`` itself: the integrators then call the generic field."""
    return with_compiled(m, composed.FIELD, _COMPILED, _callback)


def with_compiled(m: tuple, entry: int, compiled: dict, build) -> tuple:
    """The composed model ``m`` with its entry ``entry`` set to the address of ``build(composition)``, a C
    callback compiled once per composition and kept in ``compiled`` (alive: the address is its code's).
    Other models, and every model without compilation (``NUMBA_DISABLE_JIT=1``), as they are."""
    if len(m) != composed.FAMILY or numba.config.DISABLE_JIT:
        return m
    key = bare(m)
    if key not in compiled:
        compiled[key] = build(key)
    return m[:entry] + (compiled[key].address,) + m[entry + 1:]


def bare(m: tuple) -> tuple:
    """A composed model without its compiled addresses: its composition (the key of its compiled copies)."""
    return m[:composed.FIELD] + (0,) * (composed.FAMILY - composed.FIELD)


def compile_callback(func, signature):
    """``func`` compiled as a C callback of ``signature`` (cached on disk, numpy's error model)."""
    return numba.cfunc(signature, cache=True, nopython=True, error_model="numpy")(func)


def _callback(m: tuple):
    """The C callback ``(t, y*, p*, out*)`` of the composed field of ``m`` (a constant of its code)."""
    n = m[composed.N]

    def field_of_composition(t, y_ptr, p_ptr, out_ptr):
        y = numba.carray(y_ptr, (n,))
        p = numba.carray(p_ptr, (NPAR,))
        out = numba.carray(out_ptr, (n,))
        composed.field(t, y, p, m, out)

    return compile_callback(field_of_composition, _SIGNATURE)


@intrinsic
def call(typingctx, address, args):
    """Call the C function at ``address`` (an integer) with ``args``, a tuple of floats (passed as doubles)
    and float arrays (passed as their data pointers); it returns nothing."""
    for ty in args:
        if not (isinstance(ty, types.Float) or (isinstance(ty, types.Array) and ty.dtype == types.float64)):
            raise TypeError(f"a native call passes floats and float64 arrays, not {ty}")
    sig = types.void(address, args)

    def codegen(context, builder, signature, values):
        addr, packed = values
        double = ir.DoubleType()
        arg_values, arg_types = [], []
        for k, ty in enumerate(signature.args[1]):
            value = builder.extract_value(packed, k)
            if isinstance(ty, types.Array):
                arg_values.append(context.make_array(ty)(context, builder, value).data)
                arg_types.append(double.as_pointer())
            else:
                arg_values.append(context.cast(builder, value, ty, types.float64))
                arg_types.append(double)
        fnty = ir.FunctionType(ir.VoidType(), arg_types)
        builder.call(builder.inttoptr(addr, fnty.as_pointer()), arg_values)
        return context.get_dummy_value()

    return sig, codegen


def stage_rhs(t, y, p, p_array, model, u, out):
    """The integrators' stage evaluation: the specialised field of a composed model that has one (its
    :data:`~fricobs.model.composed.FIELD` entry), else :func:`fricobs.model.kernels.rhs`. ``p_array``: the
    record ``p`` as an array (:func:`record_array`). Selected by the model's family when a caller is
    compiled, and compiled into it; from Python, :func:`fricobs.model.kernels.rhs`."""
    from .kernels import rhs

    rhs(t, y, p, model, u, out)


@overload(stage_rhs, inline="always")
def _stage_rhs(t, y, p, p_array, model, u, out):
    from .kernels import rhs

    if model.count == composed.FAMILY:
        def impl(t, y, p, p_array, model, u, out):
            if model[composed.FIELD] != 0:
                call(model[composed.FIELD], (t, y, p_array, out))
            else:
                rhs(t, y, p, model, u, out)
    else:
        def impl(t, y, p, p_array, model, u, out):
            rhs(t, y, p, model, u, out)
    return impl


@kernel
def record_array(p):
    """The record ``p`` (a tuple) as an array, for :func:`stage_rhs` (filled once per integrator call)."""
    out = np.empty(len(p))
    for i, v in enumerate(p):
        out[i] = v
    return out


def address(model, entry):
    """The compiled address in entry ``entry`` of a composed ``model``; 0 (a constant) for other families."""
    return model[entry] if len(model) == composed.FAMILY else 0


@overload(address, inline="always")
def _address(model, entry):
    if model.count == composed.FAMILY:
        def impl(model, entry):
            return model[entry]
    else:
        def impl(model, entry):
            return 0
    return impl
