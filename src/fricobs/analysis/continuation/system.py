"""The vector field being continued: a model code of the kernel contract and a parameter record.

Continuation works on any model of :mod:`fricobs.model.kernels` (closed loops,
the van der Pol test model, the composed loops of further blocks): it needs the model
code, the parameter record and the index of the continuation parameter in it.
For the thesis's loop the state is ``[x1, x2, xh]`` (estimate coordinates, the
thesis's (5.1)); a composed loop steps its layout (``[x1, x2, xh1, xh, q]`` ...). A smooth
loop is the one with a well-defined Jacobian.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ... import params as P
from ...model import kernels, loop
from ...model.layout import POSITION, Layout

PARAMETERS = {
    "compensation.r": P.R,
    "observer.L": P.L,
    "controller.n2": P.N2,
    "friction.eps": P.EPS,
    "controller.ni": P.NI,
    "observer.l1": P.L1,
    "observer.l2": P.L2,
}
"""Config keys that can be continued, with their index in the parameter record."""


@dataclass(frozen=True)
class System:
    """A model to continue: ``y' = f(y, p)`` with ``p[index]`` free."""

    model: tuple  # a model of fricobs.model.kernels
    record: tuple  # parameter record (fricobs.params layout), continuation parameter at its start value
    index: int  # position of the continuation parameter in the record
    n: int  # number of states
    name: str = "compensation.r"  # the parameter's config key (labels only)
    layout: Layout | None = None  # the states by name (None: a test model, states by position only)

    def index_of(self, name: str) -> int:
        """Column of state ``name`` (models with a layout)."""
        if self.layout is None:
            raise KeyError(f"the model {kernels.FAMILY_NAMES[kernels.family(self.model)]} has no named states")
        return self.layout.index(name)

    @property
    def amplitude(self) -> int:
        """The state whose maximum measures a cycle and starts a shot: the position where the model has one,
        else its first state."""
        return self.layout.index(self.layout.by_role(POSITION).name) if self.layout is not None else 0

    @property
    def value(self) -> float:
        return float(self.record[self.index])

    def at(self, value: float) -> tuple:
        """The record with the continuation parameter set to ``value``."""
        rec = list(self.record)
        rec[self.index] = float(value)
        return tuple(rec)

    def with_value(self, value: float) -> System:
        return System(self.model, self.at(value), self.index, self.n, self.name, self.layout)

    def field(self, y, value: float) -> np.ndarray:
        out = np.empty(self.n)
        kernels.rhs(0.0, np.asarray(y, float), self.at(value), self.model, 0.0, out)
        return out

    def jacobian(self, y, value: float) -> np.ndarray:
        out = np.empty((self.n, self.n))
        kernels.jacobian(0.0, np.asarray(y, float), self.at(value), self.model, 0.0, out)
        return out

    def fd_step(self, value: float) -> float:
        """Step of the central difference in the parameter."""
        return 1e-6 * max(abs(value), 1e-3)


def loop_system(cfg, param: str = "compensation.r") -> System:
    """The smooth closed loop (5.1) of a config in estimate coordinates (its layout, ``[x1, x2, xh]``).

    Raises ``KeyError`` for a parameter that cannot be continued and
    ``ValueError`` for a non-smooth model (no Jacobian across ``x2 = 0``).
    """
    from ...model import assemble

    if param not in PARAMETERS:
        raise KeyError(param)
    if assemble.is_thesis_loop(cfg):
        if cfg.friction.model != "smooth":
            raise ValueError("collocation needs the smooth friction model (3.1): set friction.model: smooth and eps")
        rec = P.frozen(P.from_config(cfg))
        layout = loop.layout(cfg)
        return System(kernels.loop_model(loop.ESTIMATE, rec[P.MODEL]), rec, PARAMETERS[param], len(layout), param,
                      layout)
    from ..stability import smooth_loop

    if not smooth_loop(cfg):
        raise ValueError("collocation needs a smooth loop: friction.model: smooth (with eps), or lugre with "
                         "compensation.law: smooth (with compensation.eps)")
    # a loop of further blocks: the composed kernels in the layout's own states (central-difference Jacobian)
    p = P.from_config(cfg)
    layout = loop.layout(cfg)
    return System(assemble.kernel_model(cfg, loop.ESTIMATE, p), P.frozen(p), PARAMETERS[param], len(layout), param,
                  layout)
