"""The arm of a config (``plant.kind: chain`` or ``urdf``), as the engine runs it: its rigid-body description,
the joints' parameter records, the parameter array and kernel model of :mod:`.arm`, the start state and the
conversion of kernel rows back to the arm's layout (docs/model.md, 'State layout').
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


def records(cfg, ch: rigid.Chain | None = None) -> np.ndarray:
    """The joints' parameter records (``(n, NPAR)``, :mod:`fricobs.params`), each from the joint's own sections
    (:meth:`fricobs.config.Config.joint`); their ``J`` is unused (the arm's inertia is its mass matrix). An
    adaptive compensation's entries are the joint's with the digital loop's defaults where the arm is sampled,
    and its default gain the rule of :func:`fricobs.config.adapt_gain` with the joint's inertia ``M_ii`` at the
    set point (``ch``: the arm's chain, default :func:`chain`)."""
    recs = np.array([P.from_config(cfg.joint(i)) for i in range(len(cfg.joint_names))])
    if cfg.compensation.adapt is not None:
        from ..config import adapt_gain

        ch = chain(cfg) if ch is None else ch
        M = np.empty((ch.n, ch.n))
        rigid.mass_matrix(rigid.pack(ch), np.asarray(cfg.q_ref(), dtype=float), M)
        for i in range(ch.n):
            joint = cfg.joint(i)
            adapt = joint.compensation.adapt
            if adapt is None:
                continue
            pos, neg = joint.friction.sides()
            cpos, cneg = joint.compensation.sides(pos, neg)
            L = joint.observer.L or 0.0
            gain = adapt_gain(M[i, i], L, joint.observer_b(), 0.5 * (cpos.Fs + cneg.Fs), joint.compensation.r)
            entries = adapt.as_tuple(L, gain, cfg.sampling)
            recs[i, P.GAMMA_S:P.GAMMA_S + len(entries)] = entries
    return recs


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


def build(cfg, coords: int | None = None, shift: bool = False) -> Arm:
    """The arm loop of ``cfg`` in ``coords`` (default: :func:`coordinates`); ``shift``: its positions measured from
    the set point (``x1 - q_ref``, :data:`fricobs.model.arm.SHIFT`)."""
    coords = coordinates(cfg) if coords is None else coords
    ch = chain(cfg)
    recs = records(cfg, ch)
    law = recs[0, P.MODEL]
    adapt = cfg.compensation.adapt is not None
    drift = any(fr.drift is not None for fr, *_ in cfg._joint_sections)
    # the cancellation-free friction difference assumes the compensation is the plant's own, fixed friction
    exact = cfg.compensation.model is None and all(comp.model is None for *_, comp in cfg._joint_sections) \
        and not adapt and not drift
    pa = arm.pack(recs, cfg.q_ref(), rigid.pack(ch), drift)
    return Arm(ch, recs, pa, arm.model(coords, int(law), ch.n, bool(cfg.controller.gravity), exact, adapt, drift,
                                       shift), coords)


def to_kernel(x, n: int, coords: int) -> np.ndarray:
    """A state of the layout (``[x1..., x2..., xh...]``, then an adaptation's states) in the kernels'
    coordinates."""
    x = np.asarray(x, dtype=float).copy()
    if coords == arm.ERROR:
        x[2 * n:3 * n] = x[n:2 * n] - x[2 * n:3 * n]
    return x


def to_layout(ys, n: int, coords: int, records: np.ndarray | None = None):
    """``(x, e, log10|e|)`` of kernel rows: ``x`` in the layout, ``e`` (N x n) as integrated in error
    coordinates. ``records``: with an adaptive compensation its factors are written inside each joint's bounds,
    as the compensation uses them (:func:`fricobs.model.assemble.rows_to_layout`)."""
    ys = np.asarray(ys, dtype=float)
    x = ys.copy()
    if coords == arm.ERROR:
        e = ys[:, 2 * n:3 * n].copy()
        x[:, 2 * n:3 * n] = ys[:, n:2 * n] - e
    else:
        e = ys[:, n:2 * n] - ys[:, 2 * n:3 * n]
    if records is not None and x.shape[1] == 6 * n:
        lo, hi = records[:, P.THETA_LO], records[:, P.THETA_HI]
        for k in (4, 5):
            np.clip(x[:, k * n:(k + 1) * n], lo, hi, out=x[:, k * n:(k + 1) * n])
    with np.errstate(divide="ignore"):
        return x, e, np.log10(np.abs(e))


def torques(ts, ys, a: Arm) -> dict[str, np.ndarray]:
    """Per row (at the global times ``ts``) and joint (N x n): ``uc``, ``u``, ``friction``, ``compensation``
    (unscaled, as in the one-link loop), ``gravity_compensation`` and ``stuck`` (the switch model holds the
    joint)."""
    out = np.empty((len(ys), arm.NTORQUES, a.n))
    arm.torques_along(np.ascontiguousarray(ts, dtype=float), np.ascontiguousarray(ys, dtype=float), a.pa, a.model,
                      out)
    names = ("uc", "u", "friction", "compensation", "gravity_compensation", "stuck")
    return {name: out[:, k, :].copy() for k, name in enumerate(names)}
