"""Compiled integrators and the hybrid stick/slip driver.

One integrator per module; :data:`METHODS` maps names to codes and
:data:`STATUS_MESSAGES` status codes to messages (as in scipy's ``_ivp``).
Kernels never raise: they return a status code, the Python boundary in
:mod:`fricobs.engine` turns failures into errors.
"""

from .common import STATUS_MESSAGES

METHODS = {"dopri5": 0, "radau5": 1}

__all__ = ["METHODS", "STATUS_MESSAGES"]
