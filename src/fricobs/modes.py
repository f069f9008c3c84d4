"""Stick/slip modes: the one place that numbers them.

Two views of the same mode machine (Modelica's friction element: backward,
stuck, forward):

* **recorded** along a trajectory and in result files: ``STICK`` (0),
  ``SLIP_POS`` (1, x2 > 0), ``SLIP_NEG`` (2, x2 < 0), named by :data:`NAMES`;
* **kernel** codes of the event treatment, which also track the side of the
  estimate ``xh`` (the compensation branch, rule (4.2)): ``KERNEL_STICK``
  (-1), ``KERNEL_CONTINUOUS`` (0, the smooth and switch models), and slip
  phases 1..4 for ``(sgn x2, sgn xh)`` = (+,+), (+,-), (-,+), (-,-).
"""

from __future__ import annotations

import numpy as np

STICK, SLIP_POS, SLIP_NEG = 0, 1, 2
NAMES = {STICK: "stick", SLIP_POS: "slip+", SLIP_NEG: "slip-"}

KERNEL_STICK = -1
KERNEL_CONTINUOUS = 0
SLIP_MODES = 4


def recorded(kernel_modes: np.ndarray) -> np.ndarray:
    """Recorded modes (int8) of the event treatment's kernel mode codes."""
    k = np.asarray(kernel_modes)
    slip_pos = (k >= 1) & (k <= 2)
    return np.where(k == KERNEL_STICK, STICK, np.where(slip_pos, SLIP_POS, SLIP_NEG)).astype(np.int8)
