"""The arm of a config (``plant.kind: chain`` or ``urdf``), as the engine runs it: its rigid-body description,
the joints' parameter records, the parameter array and kernel model of :mod:`.arm`, the start state and the
conversion of kernel rows back to the layout of DESIGN.md section 9.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import params as P
from . import arm, rigid

_CHAINS: dict = {}


def chain(cfg) -> rigid.Chain:
    """The rigid-body model of ``cfg``'s arm: the planar chain of ``plant.links`` or the URDF's joints (read with
    pinocchio, cached by file, modification time, joints, locked positions and gravity)."""
    plant = cfg.plant
    if plant.kind == "chain":
        return rigid.planar([lk.model_dump() for lk in plant.links], plant.gravity or 0.0)
    from ..config import urdf_path

    path = urdf_path(plant.file, cfg.source)
    gravity = 9.81 if plant.gravity is None else plant.gravity
    key = (str(path.resolve()), path.stat().st_mtime_ns, tuple(cfg.joint_names),
           tuple(sorted((plant.locked or {}).items())), gravity)
    if key not in _CHAINS:
        _CHAINS[key] = rigid.from_urdf(path, joints=list(cfg.joint_names), locked=dict(plant.locked or {}),
                                       gravity=gravity)
    return _CHAINS[key]


def records(cfg) -> np.ndarray:
    """The joints' parameter records (``(n, NPAR)``, :mod:`fricobs.params`), each from the joint's own sections
    (:meth:`fricobs.config.Config.joint`); their ``J`` is unused (the arm's inertia is its mass matrix)."""
    return np.array([P.from_config(cfg.joint(i)) for i in range(len(cfg.joint_names))])


def coordinates(cfg) -> int:
    """The coordinates an arm is integrated in: ``[x1, x2, e]`` (``simulation.coordinates: error``, the
    default) or ``[x1, x2, xh]``."""
    return arm.ESTIMATE if cfg.simulation.coordinates == "estimate" else arm.ERROR


@dataclass
class Arm:
    """An arm's loop ready for the kernels."""

    chain: rigid.Chain
    records: np.ndarray  # (n, NPAR)
    pa: np.ndarray  # the parameter array of arm.field
    model: tuple  # the kernel model (arm.FAMILY)
    coords: int

    @property
    def n(self) -> int:
        return self.records.shape[0]


def build(cfg, coords: int | None = None) -> Arm:
    """The arm loop of ``cfg`` in ``coords`` (default: :func:`coordinates`)."""
    coords = coordinates(cfg) if coords is None else coords
    ch = chain(cfg)
    recs = records(cfg)
    law = recs[0, P.MODEL]
    exact = cfg.compensation.model is None and all(comp.model is None for *_, comp in cfg._joint_sections)
    pa = arm.pack(recs, cfg.q_ref(), rigid.pack(ch))
    return Arm(ch, recs, pa, arm.model(coords, int(law), ch.n, bool(cfg.controller.gravity), exact), coords)


def to_kernel(x, n: int, coords: int) -> np.ndarray:
    """A state of the layout (``[x1..., x2..., xh...]``) in the kernels' coordinates."""
    x = np.asarray(x, dtype=float).copy()
    if coords == arm.ERROR:
        x[2 * n:] = x[n:2 * n] - x[2 * n:]
    return x


def to_layout(ys, n: int, coords: int):
    """``(x, e, log10|e|)`` of kernel rows: ``x`` in the layout, ``e`` (N x n) as integrated in error
    coordinates."""
    ys = np.asarray(ys, dtype=float)
    x = ys.copy()
    if coords == arm.ERROR:
        e = ys[:, 2 * n:].copy()
        x[:, 2 * n:] = ys[:, n:2 * n] - e
    else:
        e = ys[:, n:2 * n] - ys[:, 2 * n:]
    with np.errstate(divide="ignore"):
        return x, e, np.log10(np.abs(e))


def torques(ys, a: Arm) -> dict[str, np.ndarray]:
    """Per row and joint (N x n): ``uc``, ``u``, ``friction``, ``compensation`` (unscaled, as in the one-link loop),
    ``gravity_compensation`` and ``stuck`` (the switch model holds the joint)."""
    out = np.empty((len(ys), arm.NTORQUES, a.n))
    arm.torques_along(np.ascontiguousarray(ys, dtype=float), a.pa, a.model, out)
    names = ("uc", "u", "friction", "compensation", "gravity_compensation", "stuck")
    return {name: out[:, k, :].copy() for k, name in enumerate(names)}
