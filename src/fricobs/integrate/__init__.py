"""Compiled integrators and the hybrid stick/slip and sampled-data drivers.

One integrator per module (:mod:`.dopri5`, :mod:`.dop853`, :mod:`.radau5`), named in
:data:`fricobs.names.METHODS`; :data:`STATUS_MESSAGES` maps status codes to messages (as in
scipy's ``_ivp``). Kernels never raise: they return a status code, the Python boundary in
:mod:`fricobs.engine` turns failures into errors.

The integrator contract
-----------------------
Every method module has the same two entries: ``integrate_in`` (compiled; what compiled drivers
call) and ``integrate`` (a Python function over it, for Python callers; it returns an
:class:`Outcome`). Both take the same arguments, in this order::

    y0, t0, t1, h, p, model, u, rtol, atol, max_steps, dt_out, t_grid0,
    ev_kinds, ev_signs, ts, ys, nout, stats, prog, t_offset

(``dopri5.integrate_in`` takes its work arrays from ``dopri5.workspace`` as three more). A method
must:

1. Integrate the model ``model`` (a tuple of :mod:`fricobs.model.kernels`; its length is its family,
   which prunes the other models' code) with parameter record ``p`` and held input ``u`` from
   ``(t0, y0)`` towards ``t1``, calling only ``kernels.rhs`` / ``kernels.jacobian`` /
   ``kernels.error_weights`` (its stages through ``specialised.stage_rhs``, which is ``kernels.rhs``
   except for a composed loop with a field compiled for its composition, :mod:`fricobs.model.specialised`;
   a method may also offer ``specialise(model)``, its whole stage loop compiled for a composition, as
   :func:`fricobs.integrate.dop853.specialise` does): it knows nothing of friction, observers or
   layouts. The state size is ``y0.shape[0]``; nothing assumes 3.
2. Start from ``h`` if ``h > 0``, else choose the first step itself (Hairer's heuristic). Every call
   evaluates its first stage afresh at ``(t0, y0)``: nothing (no first-same-as-last stage, no
   Jacobian) is carried over from a previous call. That is what a driver relies on *after a switch*
   (a stick/slip transition, a sample instant, a chunk boundary): it calls again from the switch
   point with ``h = 0`` (step size reset) or with the step it wants, and the vector field's jump
   cannot leak into the new stage.
3. Control the step by the weighted RMS norm of the local error estimate with weights
   ``atol + rtol |y|`` (``kernels.error_weights``), reject steps whose error exceeds 1 or whose
   stages are not finite, and stop after ``max_steps`` accepted steps (counted in ``stats``).
4. Write output rows into ``ts`` (times) and ``ys`` (states) from row ``nout`` on, growing them
   (``common.grow``) as needed: every accepted step when ``dt_out`` is ``None`` or ``0.0``, else the
   grid ``t_grid0 + k dt_out`` inside ``(t0, t1]`` from its dense output. ``None`` prunes the grid
   code from the compiled specialisation.
5. Watch the event functions ``ev_kinds`` (``kernels.event_value``), each of which must keep the
   sign ``ev_signs``; locate the first sign change on the dense output (``events.after_step``) and
   stop there with status ``EVENT``. ``None`` for both: no events, and no event code compiled.
6. Add its counters to ``stats`` (:data:`.common.STAT_NAMES`: steps, rejected steps, right-hand
   sides, Jacobians, LU factorizations, events) and write ``t_offset + t`` to ``prog[0]`` after
   every accepted step (another thread shows progress from it).
7. Return ``(status, t, y, h, nout, ts, ys, event)``, an :class:`Outcome` from ``integrate``:
   ``status`` of :data:`STATUS_MESSAGES` (``DONE``, ``EVENT`` or a negative failure), the time and
   state reached, the step size the controller wanted there (before clipping to ``t1``: a run
   continued from ``t1`` starts with it), the row count, the (possibly reallocated) buffers, and the
   index of the event that stopped it (-1: none).
"""

from .common import STATUS_MESSAGES, Outcome

__all__ = ["STATUS_MESSAGES", "Outcome"]
