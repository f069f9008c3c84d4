"""Models from outside the thesis, run through the same compiled integrators.

They show (and test) that the integrators are generic over the model
contract of :mod:`fricobs.model.kernels`, not bound to the friction loop.

* Van der Pol, problem VDPOL of the Test Set for IVP Solvers (Mazzia and
  Magherini, Bari): ``y1' = y2``, ``y2' = ((1 - y1^2) y2 - y1) / eps``,
  ``eps = 1e-6``, ``y(0) = (2, 0)``, ``t`` in ``[0, 2]``; very stiff.
"""

from __future__ import annotations

from .._jit import kernel
from ..params import NPAR

VDP_EPS = 0  # index of eps in the parameter record
VAN_DER_POL_STATES = 2  # [y, y']


def van_der_pol_params(eps: float = 1e-6) -> tuple:
    """Parameter record (the loop's length, :data:`fricobs.params.NPAR`) for van der Pol."""
    p = [0.0] * NPAR
    p[VDP_EPS] = eps
    return tuple(p)


@kernel
def van_der_pol(t, y, p, out):
    out[0] = y[1]
    out[1] = ((1.0 - y[0] * y[0]) * y[1] - y[0]) / p[VDP_EPS]


@kernel
def van_der_pol_jacobian(t, y, p, out):
    eps = p[VDP_EPS]
    out[0, 0], out[0, 1] = 0.0, 1.0
    out[1, 0] = (-2.0 * y[0] * y[1] - 1.0) / eps
    out[1, 1] = (1.0 - y[0] * y[0]) / eps
