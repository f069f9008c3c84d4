"""Names shared by the config, the engine and the results: one list of each."""

from __future__ import annotations

from typing import Literal

METHODS = ("dopri5", "radau5", "dop853")
"""Compiled integrators (:mod:`fricobs.integrate`), by ``simulation.method`` name."""

MethodName = Literal["auto", "dopri5", "radau5", "dop853"]
assert MethodName.__args__ == ("auto", *METHODS)  # one list: keep the Literal in step
