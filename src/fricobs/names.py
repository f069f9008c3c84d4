"""Names shared by the config, the engine and the results: one list of each."""

from __future__ import annotations

from typing import Literal

METHODS = ("dopri5", "radau5", "dop853")
"""Compiled integrators (:mod:`fricobs.integrate`), by ``simulation.method`` name."""

MethodName = Literal["auto", "dopri5", "radau5", "dop853"]
assert MethodName.__args__ == ("auto", *METHODS)  # one list: keep the Literal in step

TRAJECTORY_COLUMNS = ("t", "x", "e", "log10_abs_e", "u", "uc", "friction", "compensation", "mode")
"""Per-row columns of a simulated trajectory: the engine's Trajectory fields and the datasets of
the result file's ``trajectory`` group."""
