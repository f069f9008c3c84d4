"""Friction identification (thesis section 2.4, Table 2.1): read measurements, fit the Stribeck curve
(2.2) plus viscous friction per side, and virtual identification experiments on a config's model.

* :mod:`.data`: the two CSV files (constant-velocity torques, break-away torques), with
  file/line/column messages for bad data;
* :mod:`.fit`: bounded nonlinear least squares per side, standard errors from the Jacobian,
  identifiability warnings;
* :mod:`.virtual`: the protocol of section 2.4 run on a model (a velocity-controlled sampled plant).
"""

from .data import Breakaway, Steady, read_breakaway, read_steady
from .fit import PARAMS, Identification, SideFit, fit_side, identify

__all__ = ["PARAMS", "Breakaway", "Identification", "SideFit", "Steady", "fit_side", "identify",
           "read_breakaway", "read_steady"]
