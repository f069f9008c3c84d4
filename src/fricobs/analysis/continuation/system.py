"""The vector field being continued: a model code of the kernel contract and a parameter record.

Continuation works on any model of :mod:`fricobs.model.kernels` (closed loops,
the van der Pol test model, the composed loops of further blocks): it needs the model
code, the parameter record and the index of the continuation parameter in it.
For the thesis's loop the state is ``[x1, x2, xh]`` (estimate coordinates, the
thesis's (5.1)); a composed loop steps its layout (``[x1, x2, xh1, xh, q]`` ...). A smooth
loop is the one with a well-defined Jacobian.
"""

from __future__ import annotations

import dataclasses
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
"""Config keys that can be continued, with their index in the parameter record. For an arm the key is the
common value (every joint's entry set to it) and ``<section>.joints.<name>.<key>`` one joint's."""


def split_joint_key(key: str) -> tuple[str, str | None]:
    """``(common key, joint name)`` of a continuation parameter: ``observer.joints.elbow.L`` gives
    ``("observer.L", "elbow")``, ``observer.L`` gives ``("observer.L", None)``."""
    parts = key.split(".")
    if len(parts) == 4 and parts[1] == "joints":
        return f"{parts[0]}.{parts[3]}", parts[2]
    return key, None


def known_parameter(key: str) -> bool:
    """Whether ``key`` names a continuation parameter (:data:`PARAMETERS`, or a joint's entry of one)."""
    return split_joint_key(key)[0] in PARAMETERS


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

    @property
    def joints(self) -> tuple[str, ...]:
        """The joints of an arm (:class:`ArmSystem`); none for the one-link loops."""
        return ()


@dataclass(frozen=True, eq=False)
class ArmSystem(System):
    """An arm's loop (:mod:`fricobs.model.arm`) about its set point: the state is ``[x1 - q_ref, x2, xh]`` (blocks
    of the joints), so the set point is the origin as for the one-link loop, and the position errors are exact.
    ``record`` is the arm's parameter array; the continuation parameter sits at ``indices`` in it (every joint's
    entry for a common value, one joint's for ``<section>.joints.<name>.<key>``)."""

    indices: tuple[int, ...] = ()
    q_ref: tuple[float, ...] = ()

    @property
    def joints(self) -> tuple[str, ...]:
        from ...model.layout import joints_of

        return joints_of(self.layout)

    def at(self, value: float) -> np.ndarray:
        """A copy of the parameter array with the parameter set to ``value`` (the kernels write their work space
        into it: each evaluation gets its own)."""
        pa = self.record.copy()
        pa[list(self.indices)] = float(value)
        return pa

    def with_value(self, value: float) -> ArmSystem:
        return dataclasses.replace(self, record=self.at(value))

    def physical(self, y: np.ndarray) -> np.ndarray:
        """States (rows) about the set point back in the layout's coordinates (positions plus ``q_ref``)."""
        y = np.array(y, dtype=float)
        n = len(self.q_ref)
        y[..., :n] += np.asarray(self.q_ref)
        return y


def arm_system(cfg, param: str = "compensation.r") -> ArmSystem:
    """The smooth arm loop of ``cfg`` about its set point (:class:`ArmSystem`), in estimate coordinates.

    Raises ``KeyError`` for a parameter that cannot be continued (or an unknown joint) and ``UserError`` for an
    arm whose set point is not an equilibrium of a smooth loop, or whose compensation adapts or whose friction
    drifts (the branch is of a fixed loop).
    """
    from ...errors import UserError
    from ...model import arm, robot
    from ..arm_stability import check

    key, joint = split_joint_key(param)
    if key not in PARAMETERS:
        raise KeyError(param)
    names = list(cfg.joint_names)
    if joint is not None and joint not in names:
        raise KeyError(f"{param}: no joint {joint!r} (the arm's joints: {', '.join(names)})")
    check(cfg)
    if cfg.compensation.adapt is not None or any(fr.drift is not None for fr, *_ in cfg._joint_sections):
        raise UserError(f"{cfg.source}: continuation follows a fixed loop: remove compensation.adapt and "
                        "friction.drift")
    section, name = key.split(".")
    if joint is None:
        values = {float(getattr(getattr(cfg.joint(i), section), name) or 0.0) for i in range(len(names))}
        if len(values) > 1:
            shown = ", ".join(f"{v:g}" for v in sorted(values))
            raise UserError(f"{cfg.source}: {section}.joints: {param} is continued as a common value (every "
                            f"joint's set to it); the joints' values differ ({shown}): continue one joint's, "
                            f"{section}.joints.<name>.{name}, or make them equal")
    a = robot.build(cfg, arm.ESTIMATE, shift=True)
    rec = a.model[arm.REC]
    chosen = range(len(names)) if joint is None else [names.index(joint)]
    indices = tuple(rec + i * P.NPAR + PARAMETERS[key] for i in chosen)
    layout = loop.layout(cfg)
    return ArmSystem(a.model, a.pa, indices[0], len(layout), param, layout, indices, tuple(cfg.q_ref()))


def loop_system(cfg, param: str = "compensation.r") -> System:
    """The smooth closed loop (5.1) of a config in estimate coordinates (its layout, ``[x1, x2, xh]``).

    Raises ``KeyError`` for a parameter that cannot be continued and
    ``ValueError`` for a non-smooth model (no Jacobian across ``x2 = 0``).
    """
    from ...model import assemble

    if getattr(cfg.plant, "arm", False):
        return arm_system(cfg, param)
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
