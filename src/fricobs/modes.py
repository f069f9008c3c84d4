"""Stick/slip modes: the one place that numbers them.

Two views of the same mode machine (Modelica's friction element: backward,
stuck, forward):

* **recorded** along a trajectory and in result files: ``STICK`` (0),
  ``SLIP_POS`` (1, x2 > 0), ``SLIP_NEG`` (2, x2 < 0), named by :data:`NAMES`;
* **kernel** codes of the event treatment, which also track the side of the
  estimate ``xh`` (the compensation branch, rule (4.2)): ``KERNEL_STICK``
  (-1), ``KERNEL_CONTINUOUS`` (0, the smooth and switch models), and slip
  phases 1..4 for ``(sgn x2, sgn xh)`` = (+,+), (+,-), (-,+), (-,-);
* **sampled-data rows** of the plant alone with exact stick/slip (the estimate is
  held, so only the side of ``x2`` counts): ``KERNEL_STICK``, ``SAMPLED_SLIP_POS``
  (17), ``SAMPLED_SLIP_NEG`` (18), and ``KERNEL_CONTINUOUS`` for the smooth and
  switch plants.
"""

from __future__ import annotations

import numpy as np

STICK, SLIP_POS, SLIP_NEG = 0, 1, 2
NAMES = {STICK: "stick", SLIP_POS: "slip+", SLIP_NEG: "slip-"}

KERNEL_STICK = -1
KERNEL_CONTINUOUS = 0
SAMPLED_SLIP_POS = 17
SAMPLED_SLIP_NEG = 18


def recorded(kernel_modes: np.ndarray) -> np.ndarray:
    """Recorded modes (int8) of the event treatment's kernel mode codes."""
    k = np.asarray(kernel_modes)
    slip_pos = (k >= 1) & (k <= 2)
    return np.where(k == KERNEL_STICK, STICK, np.where(slip_pos, SLIP_POS, SLIP_NEG)).astype(np.int8)


def recorded_sampled(row_modes: np.ndarray, x2: np.ndarray) -> np.ndarray:
    """Recorded modes (int8) of the sampled-data driver's row codes of an exact stick/slip plant; rows of
    the continuous plant (``KERNEL_CONTINUOUS``) slip on the side of ``x2``."""
    k = np.asarray(row_modes)
    mode = np.where(k == KERNEL_STICK, STICK, np.where(k == SAMPLED_SLIP_NEG, SLIP_NEG, SLIP_POS)).astype(np.int8)
    mode[(k == KERNEL_CONTINUOUS) & (np.asarray(x2) < 0)] = SLIP_NEG
    return mode
