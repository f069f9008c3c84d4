"""Compiled integrators and the hybrid stick/slip driver.

One integrator per module, named in :data:`fricobs.names.METHODS`;
:data:`STATUS_MESSAGES` maps status codes to messages (as in scipy's ``_ivp``).
Kernels never raise: they return a status code, the Python boundary in
:mod:`fricobs.engine` turns failures into errors.
"""

from .common import STATUS_MESSAGES

__all__ = ["STATUS_MESSAGES"]
