"""The records the benchmark passes between its parts: one timed run, one tight reference."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

WITH_JAC = ("Radau", "BDF", "LSODA")
"""The scipy methods that get the analytic Jacobian."""


@dataclass
class Run:
    """One method on one case: best time, status, solver counters, end (and mid) state, errors."""

    engine: str  # "fricobs" | "scipy"
    method: str
    coords: str
    time_s: float | None = None  # best integration time; None: failed or over budget
    status: str = "ok"  # ok | failed | over budget
    detail: str = ""
    steps: int = 0
    nfev: int = 0
    njev: int = 0
    nlu: int = 0
    y_end: np.ndarray | None = None
    y_mid: np.ndarray | None = None
    repeats: int = 0
    call_s: float | None = None  # fricobs: whole simulate() call (incl. post-processing)
    compile_s: float | None = None
    err_end: float | None = None
    err_mid: float | None = None
    extra: dict = field(default_factory=dict)

    @property
    def label(self) -> str:
        """The row label of the per-case table."""
        if self.engine == "fricobs":
            tol = self.extra.get("tol_label", "")
            internal = self.extra.get("internal")
            via = f" -> {internal}" if internal and internal != self.coords else ""
            return f"fricobs {self.method} ({self.coords}{via}{tol})"
        return f"scipy {self.method}" + (" + jac" if self.method in WITH_JAC else "")


@dataclass
class Reference:
    """A tight reference state at time ``t`` and, when cross-checked, its spread against scipy."""

    t: float
    y: np.ndarray
    label: str
    check_label: str = ""
    spread: float | None = None  # max abs difference to the cross-check
