"""Rigid-body dynamics of a kinematic tree of revolute and prismatic joints (a serial arm is the main case).

The equations of motion in the joint coordinates ``q`` (rad or m)::

    M(q) q'' + c(q, q') + g(q) = tau

``M`` is the joint-space inertia matrix (kg m^2, kg, kg m), ``c`` the Coriolis and centrifugal torques
(quadratic in ``q'``), ``g`` the gravity torques, ``tau`` the joint torques (Nm) or forces (N).

The tree
--------
:class:`Chain` describes it on the Python side. Joint ``i`` moves body ``i`` relative to body
``parent[i]`` (``-1``: the fixed base); a parent comes before its children. A point ``p`` in joint
``i``'s frame is, in its parent's frame::

    rot_i (E_i(q_i) p + d_i(q_i)) + trans_i

with ``E_i = exp(q_i [axis_i]x)``, ``d_i = 0`` for a revolute joint and ``E_i = 1``,
``d_i = q_i axis_i`` for a prismatic one. Body ``i`` has mass ``m_i`` (kg), centre of mass ``com_i``
(m) and rotational inertia ``inertia_i`` about it (kg m^2), both in joint ``i``'s frame. Gravity is the
acceleration vector ``gravity`` (m/s^2) in the base frame.

Builders: :func:`planar` (the planar serial arm), :func:`from_pinocchio` and :func:`from_urdf` (a
pinocchio model or a URDF file; pinocchio is an optional extra, imported only there).

The description the kernels read
--------------------------------
:func:`pack` flattens a chain into one float64 array ``desc``::

    desc[0]                     n, the number of joints
    desc[1:4]                   gravity (m/s^2), base frame
    desc[HEADER + RECORD i + k] the record of joint i, k =
        PARENT      0           parent index (-1: the base)
        KIND        1           0 revolute, 1 prismatic
        AXIS        2:5         unit axis, joint frame
        ROT         5:14        rot, row-major
        TRANS       14:17       trans (m)
        MASS        17          m (kg)
        COM         18:21       com (m), joint frame
        INERTIA     21:30       inertia about the com (kg m^2), joint frame axes, row-major

with ``HEADER = 4`` and ``RECORD = 30``.

The algorithms
--------------
The kernels work in the base frame with spatial vectors at its origin: a motion ``(w, v)`` (angular
velocity, velocity of the body point at the origin), a force ``(n, f)`` (moment about the origin,
force). A body's spatial inertia there is its mass ``m``, first moment ``h = m c`` and rotational
inertia ``I_o`` about the origin::

    I (w, v) = (I_o w + h x v,  m v - h x w)

Joint ``i``'s screw is ``S_i = (z_i, o_i x z_i)`` (revolute) or ``(0, z_i)`` (prismatic), ``z_i`` its
axis and ``o_i`` its origin in the base frame. Composite inertias then sum without transforms, and
``M_ij = S_j . (I^C_i S_i)`` for ``j`` an ancestor of ``i`` or ``i`` itself (composite rigid body
algorithm); the torques follow from recursive Newton-Euler::

    v_i = v_p + S_i q'_i,   a_i = a_p + S_i q''_i + v_i x S_i q'_i,   a_base = (0, -gravity)
    f_i = I_i a_i + v_i x* I_i v_i,   tau_i = S_i . (sum of f over the subtree of i)

with ``(w, v) x (w', v') = (w x w', w x v' + v x w')`` and ``(w, v) x* (n, f) = (w x n + v x f, w x f)``.
The gravity torques need no pass of their own: ``g_i = S_i . (h^C_i x (-gravity), -m^C_i gravity)``.

Newton-Euler is O(n); the inertia matrix costs O(n d), ``d`` the tree's depth (``n (n + 1) / 2``
entries for a serial chain). The kernels read and fill arrays the caller passes in (``q``, ``v``,
``a``, ``tau`` of ``n`` entries, ``M`` of ``(n, n)``); their work array, ``(n, 65)`` floats, is
allocated per call but by :func:`arm_terms_work`, which takes one from :func:`workspace`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .._jit import jit, kernel
from ..errors import UserError

HEADER = 4
"""Entries before the first joint record of a packed description: ``n`` and gravity."""
GRAVITY = 1
PARENT = 0
KIND = 1
AXIS = 2
ROT = 5
TRANS = 14
MASS = 17
COM = 18
INERTIA = 21
RECORD = 30
"""Entries per joint record of a packed description."""

REVOLUTE = 0
PRISMATIC = 1

# columns of the per-joint work array of the kernels
_R = 0  # base-frame rotation of the joint frame, row-major (9)
_O = 9  # base-frame origin (3)
_S = 12  # screw: angular, linear (6)
_BODY = 18  # body spatial inertia at the base origin: m, h (3), I_o (xx, yy, zz, xy, xz, yz)
_COMP = 28  # composite spatial inertia, same layout
_V = 38  # spatial velocity (6)
_A = 44  # spatial acceleration (6)
_F = 50  # spatial force (6)
_T = 56  # scratch (9)
_WORK = 65
WORK = _WORK  # columns of a work array (:func:`workspace`), for callers that carve it from their own memory
_KINEMATICS = 18


@dataclass
class Chain:
    """A kinematic tree of revolute and prismatic joints; see the module docstring for the conventions.

    Attributes
    ----------
    names : joint names, one per joint
    parent : (n,) int, parent joint index, -1 for the base, smaller than the joint's own index
    kind : (n,) int, 0 revolute, 1 prismatic
    axis : (n, 3) unit joint axes, joint frame
    rot, trans : (n, 3, 3), (n, 3) fixed placement of each joint frame in its parent's at q = 0 (m)
    mass : (n,) body masses, kg
    com : (n, 3) centres of mass, joint frame, m
    inertia : (n, 3, 3) rotational inertias about the centres of mass, joint frame axes, kg m^2
    gravity : (3,) gravity's acceleration vector in the base frame, m/s^2
    """

    names: tuple[str, ...]
    parent: np.ndarray
    kind: np.ndarray
    axis: np.ndarray
    rot: np.ndarray
    trans: np.ndarray
    mass: np.ndarray
    com: np.ndarray
    inertia: np.ndarray
    gravity: np.ndarray
    lower: np.ndarray | None = None  # (n,) position limits (rad or m; -inf: none), from a URDF's <limit>
    upper: np.ndarray | None = None

    def __post_init__(self):
        self.names = tuple(str(name) for name in self.names)
        n = len(self.names)
        self.lower = np.full(n, -np.inf) if self.lower is None else np.asarray(self.lower, dtype=np.float64)
        self.upper = np.full(n, np.inf) if self.upper is None else np.asarray(self.upper, dtype=np.float64)
        if self.lower.shape != (n,) or self.upper.shape != (n,) or np.any(self.lower > self.upper):
            raise ValueError(f"lower and upper must be ({n},) position limits with lower <= upper")
        if n == 0:
            raise ValueError("a chain needs at least one joint")
        if len(set(self.names)) != n:
            raise ValueError(f"joint names must be unique, got {self.names}")
        shapes = {
            "parent": (n,), "kind": (n,), "axis": (n, 3), "rot": (n, 3, 3), "trans": (n, 3),
            "mass": (n,), "com": (n, 3), "inertia": (n, 3, 3), "gravity": (3,),
        }
        for field, shape in shapes.items():
            value = np.asarray(getattr(self, field))
            if value.shape != shape:
                raise ValueError(f"{field} must have shape {shape} for {n} joints, got {value.shape}")
            if field in ("parent", "kind"):
                if not np.all(value == np.round(value)):
                    raise ValueError(f"{field} must hold integers, got {value}")
                value = value.astype(np.int64)
            else:
                value = np.array(value, dtype=np.float64)
                if not np.all(np.isfinite(value)):
                    raise ValueError(f"{field} must be finite")
            setattr(self, field, value)
        for i in range(n):
            name = self.names[i]
            if not -1 <= self.parent[i] < i:
                raise ValueError(f"joint {name!r}: parent {self.parent[i]} must be -1 (base) or an earlier joint")
            if self.kind[i] not in (REVOLUTE, PRISMATIC):
                raise ValueError(f"joint {name!r}: kind {self.kind[i]} must be 0 (revolute) or 1 (prismatic)")
            if abs(np.linalg.norm(self.axis[i]) - 1.0) > 1e-9:
                raise ValueError(f"joint {name!r}: axis {self.axis[i]} is not a unit vector")
            rot = self.rot[i]
            if np.abs(rot @ rot.T - np.eye(3)).max() > 1e-9 or np.linalg.det(rot) < 0.0:
                raise ValueError(f"joint {name!r}: rot is not a rotation matrix")
            if self.mass[i] < 0.0:
                raise ValueError(f"joint {name!r}: mass {self.mass[i]} is negative")
            inertia = self.inertia[i]
            if np.abs(inertia - inertia.T).max() > 1e-9 * max(1.0, np.abs(inertia).max()):
                raise ValueError(f"joint {name!r}: inertia is not symmetric")

    @property
    def n(self) -> int:
        """Number of joints (coordinates)."""
        return len(self.names)


def pack(chain: Chain) -> np.ndarray:
    """The flat description of ``chain`` that the kernels read (layout in the module docstring)."""
    n = chain.n
    desc = np.zeros(HEADER + RECORD * n)
    desc[0] = n
    desc[GRAVITY:GRAVITY + 3] = chain.gravity
    for i in range(n):
        r = HEADER + RECORD * i
        desc[r + PARENT] = chain.parent[i]
        desc[r + KIND] = chain.kind[i]
        desc[r + AXIS:r + AXIS + 3] = chain.axis[i]
        desc[r + ROT:r + ROT + 9] = chain.rot[i].ravel()
        desc[r + TRANS:r + TRANS + 3] = chain.trans[i]
        desc[r + MASS] = chain.mass[i]
        desc[r + COM:r + COM + 3] = chain.com[i]
        desc[r + INERTIA:r + INERTIA + 9] = chain.inertia[i].ravel()
    return desc


# ---------------------------------------------------------------------------------------------------
# kernels


@jit
def _cross(ax, ay, az, bx, by, bz):
    """``a x b`` as three scalars."""
    return ay * bz - az * by, az * bx - ax * bz, ax * by - ay * bx


@kernel
def _apply(w, i, c, ox, oy, oz, vx, vy, vz):
    """Spatial inertia at columns ``c`` of ``w[i]`` times the motion ``(o, v)``: ``(I_o o + h x v, m v - h x o)``."""
    m = w[i, c]
    hx, hy, hz = w[i, c + 1], w[i, c + 2], w[i, c + 3]
    ixx, iyy, izz, ixy, ixz, iyz = w[i, c + 4], w[i, c + 5], w[i, c + 6], w[i, c + 7], w[i, c + 8], w[i, c + 9]
    nx = ixx * ox + ixy * oy + ixz * oz + hy * vz - hz * vy
    ny = ixy * ox + iyy * oy + iyz * oz + hz * vx - hx * vz
    nz = ixz * ox + iyz * oy + izz * oz + hx * vy - hy * vx
    fx = m * vx - (hy * oz - hz * oy)
    fy = m * vy - (hz * ox - hx * oz)
    fz = m * vz - (hx * oy - hy * ox)
    return nx, ny, nz, fx, fy, fz


@jit
def _kinematics(desc, q, w):
    """Base-frame rotation, origin and screw of every joint at ``q`` into ``w[:, :18]``.

    With ``A = R_p rot_i`` and ``z_i = A axis_i``: ``R_i = A E_i(q_i)``, each column ``A_k`` of ``A``
    turned about ``z_i`` by Rodrigues' formula ``cos A_k + sin z x A_k + (1 - cos)(z . A_k) z``;
    ``o_i = o_p + R_p trans_i`` (plus ``q_i z_i`` for a prismatic joint).
    """
    n = int(desc[0])
    for i in range(n):
        r = HEADER + RECORD * i
        p = int(desc[r + PARENT])
        if p < 0:
            for k in range(9):
                w[i, _R + k] = desc[r + ROT + k]
            for k in range(3):
                w[i, _O + k] = desc[r + TRANS + k]
        else:
            for j in range(3):
                s = w[p, _O + j]
                for k in range(3):
                    s += w[p, _R + 3 * j + k] * desc[r + TRANS + k]
                    t = 0.0
                    for m in range(3):
                        t += w[p, _R + 3 * j + m] * desc[r + ROT + 3 * m + k]
                    w[i, _R + 3 * j + k] = t
                w[i, _O + j] = s
        ax, ay, az = desc[r + AXIS], desc[r + AXIS + 1], desc[r + AXIS + 2]
        zx = w[i, _R] * ax + w[i, _R + 1] * ay + w[i, _R + 2] * az
        zy = w[i, _R + 3] * ax + w[i, _R + 4] * ay + w[i, _R + 5] * az
        zz = w[i, _R + 6] * ax + w[i, _R + 7] * ay + w[i, _R + 8] * az
        if desc[r + KIND] == PRISMATIC:
            w[i, _O] += q[i] * zx
            w[i, _O + 1] += q[i] * zy
            w[i, _O + 2] += q[i] * zz
            w[i, _S], w[i, _S + 1], w[i, _S + 2] = 0.0, 0.0, 0.0
            w[i, _S + 3], w[i, _S + 4], w[i, _S + 5] = zx, zy, zz
        else:
            cq = np.cos(q[i])
            sq = np.sin(q[i])
            for k in range(3):
                cx, cy, cz = w[i, _R + k], w[i, _R + 3 + k], w[i, _R + 6 + k]
                ux, uy, uz = _cross(zx, zy, zz, cx, cy, cz)
                d = (1.0 - cq) * (zx * cx + zy * cy + zz * cz)
                w[i, _R + k] = cq * cx + sq * ux + d * zx
                w[i, _R + 3 + k] = cq * cy + sq * uy + d * zy
                w[i, _R + 6 + k] = cq * cz + sq * uz + d * zz
            w[i, _S], w[i, _S + 1], w[i, _S + 2] = zx, zy, zz
            w[i, _S + 3], w[i, _S + 4], w[i, _S + 5] = _cross(w[i, _O], w[i, _O + 1], w[i, _O + 2], zx, zy, zz)


@jit
def _bodies(desc, w):
    """Every body's spatial inertia at the base origin into ``w[:, _BODY:_BODY + 10]``, after
    :func:`_kinematics`: ``c = o + R com``, ``h = m c``, ``I_o = R I R^T + m (|c|^2 1 - c c^T)``."""
    n = int(desc[0])
    for i in range(n):
        r = HEADER + RECORD * i
        m = desc[r + MASS]
        for j in range(3):
            for k in range(3):
                s = 0.0
                for l in range(3):
                    s += w[i, _R + 3 * j + l] * desc[r + INERTIA + 3 * l + k]
                w[i, _T + 3 * j + k] = s
        cx, cy, cz = w[i, _O], w[i, _O + 1], w[i, _O + 2]
        for k in range(3):
            lc = desc[r + COM + k]
            cx += w[i, _R + k] * lc
            cy += w[i, _R + 3 + k] * lc
            cz += w[i, _R + 6 + k] * lc
        w[i, _BODY] = m
        w[i, _BODY + 1], w[i, _BODY + 2], w[i, _BODY + 3] = m * cx, m * cy, m * cz
        c2 = cx * cx + cy * cy + cz * cz
        for e in range(6):
            j = e if e < 3 else (0 if e < 5 else 1)
            k = e if e < 3 else (1 if e == 3 else 2)
            s = 0.0
            for l in range(3):
                s += w[i, _T + 3 * j + l] * w[i, _R + 3 * k + l]
            w[i, _BODY + 4 + e] = s
        w[i, _BODY + 4] += m * (c2 - cx * cx)
        w[i, _BODY + 5] += m * (c2 - cy * cy)
        w[i, _BODY + 6] += m * (c2 - cz * cz)
        w[i, _BODY + 7] -= m * cx * cy
        w[i, _BODY + 8] -= m * cx * cz
        w[i, _BODY + 9] -= m * cy * cz


@jit
def _composite(desc, w):
    """Composite inertias (each body plus its subtree) into ``w[:, _COMP:_COMP + 10]``, after :func:`_bodies`."""
    n = int(desc[0])
    for i in range(n):
        for k in range(10):
            w[i, _COMP + k] = w[i, _BODY + k]
    for i in range(n - 1, -1, -1):
        p = int(desc[HEADER + RECORD * i + PARENT])
        if p >= 0:
            for k in range(10):
                w[p, _COMP + k] += w[i, _COMP + k]


@jit
def _inertia_matrix(desc, w, M):
    """``M_ij = M_ji = S_j . (I^C_i S_i)`` for ``j`` on the path from ``i`` to the base, 0 off it;
    after :func:`_composite`."""
    n = int(desc[0])
    for i in range(n):
        for j in range(n):
            M[i, j] = 0.0
    for i in range(n):
        nx, ny, nz, fx, fy, fz = _apply(
            w, i, _COMP, w[i, _S], w[i, _S + 1], w[i, _S + 2], w[i, _S + 3], w[i, _S + 4], w[i, _S + 5]
        )
        j = i
        while j >= 0:
            s = (w[j, _S] * nx + w[j, _S + 1] * ny + w[j, _S + 2] * nz
                 + w[j, _S + 3] * fx + w[j, _S + 4] * fy + w[j, _S + 5] * fz)
            M[i, j] = s
            M[j, i] = s
            j = int(desc[HEADER + RECORD * j + PARENT])


@jit
def _gravity_torques(desc, w, g):
    """``g_i = S_i . (h^C_i x (-gravity), -m^C_i gravity)``, the torques holding the subtree of ``i``
    against gravity; after :func:`_composite`."""
    n = int(desc[0])
    gx, gy, gz = -desc[GRAVITY], -desc[GRAVITY + 1], -desc[GRAVITY + 2]
    for i in range(n):
        m = w[i, _COMP]
        nx, ny, nz = _cross(w[i, _COMP + 1], w[i, _COMP + 2], w[i, _COMP + 3], gx, gy, gz)
        g[i] = (w[i, _S] * nx + w[i, _S + 1] * ny + w[i, _S + 2] * nz
                + m * (w[i, _S + 3] * gx + w[i, _S + 4] * gy + w[i, _S + 5] * gz))


@jit
def _newton_euler(desc, w, qd, qdd, with_qdd, with_gravity, tau):
    """Recursive Newton-Euler (module docstring) after :func:`_bodies`: ``tau = M qdd + c + g``, the
    ``M qdd`` term only if ``with_qdd``, ``g`` only if ``with_gravity``."""
    n = int(desc[0])
    for i in range(n):
        p = int(desc[HEADER + RECORD * i + PARENT])
        s0, s1, s2, s3, s4, s5 = w[i, _S], w[i, _S + 1], w[i, _S + 2], w[i, _S + 3], w[i, _S + 4], w[i, _S + 5]
        qi = qd[i]
        if p < 0:
            vx, vy, vz, ux, uy, uz = s0 * qi, s1 * qi, s2 * qi, s3 * qi, s4 * qi, s5 * qi
            if with_gravity:
                ax, ay, az = 0.0, 0.0, 0.0
                bx, by, bz = -desc[GRAVITY], -desc[GRAVITY + 1], -desc[GRAVITY + 2]
            else:
                ax, ay, az, bx, by, bz = 0.0, 0.0, 0.0, 0.0, 0.0, 0.0
        else:
            vx, vy, vz = w[p, _V] + s0 * qi, w[p, _V + 1] + s1 * qi, w[p, _V + 2] + s2 * qi
            ux, uy, uz = w[p, _V + 3] + s3 * qi, w[p, _V + 4] + s4 * qi, w[p, _V + 5] + s5 * qi
            ax, ay, az = w[p, _A], w[p, _A + 1], w[p, _A + 2]
            bx, by, bz = w[p, _A + 3], w[p, _A + 4], w[p, _A + 5]
        if with_qdd:
            qa = qdd[i]
            ax += s0 * qa
            ay += s1 * qa
            az += s2 * qa
            bx += s3 * qa
            by += s4 * qa
            bz += s5 * qa
        ex, ey, ez = _cross(vx, vy, vz, s0 * qi, s1 * qi, s2 * qi)
        fx, fy, fz = _cross(vx, vy, vz, s3 * qi, s4 * qi, s5 * qi)
        gx, gy, gz = _cross(ux, uy, uz, s0 * qi, s1 * qi, s2 * qi)
        ax += ex
        ay += ey
        az += ez
        bx += fx + gx
        by += fy + gy
        bz += fz + gz
        w[i, _V], w[i, _V + 1], w[i, _V + 2], w[i, _V + 3], w[i, _V + 4], w[i, _V + 5] = vx, vy, vz, ux, uy, uz
        w[i, _A], w[i, _A + 1], w[i, _A + 2], w[i, _A + 3], w[i, _A + 4], w[i, _A + 5] = ax, ay, az, bx, by, bz
        n1, n2, n3, f1, f2, f3 = _apply(w, i, _BODY, ax, ay, az, bx, by, bz)
        l1, l2, l3, p1, p2, p3 = _apply(w, i, _BODY, vx, vy, vz, ux, uy, uz)
        c1, c2, c3 = _cross(vx, vy, vz, l1, l2, l3)
        d1, d2, d3 = _cross(ux, uy, uz, p1, p2, p3)
        e1, e2, e3 = _cross(vx, vy, vz, p1, p2, p3)
        w[i, _F], w[i, _F + 1], w[i, _F + 2] = n1 + c1 + d1, n2 + c2 + d2, n3 + c3 + d3
        w[i, _F + 3], w[i, _F + 4], w[i, _F + 5] = f1 + e1, f2 + e2, f3 + e3
    for i in range(n - 1, -1, -1):
        tau[i] = (w[i, _S] * w[i, _F] + w[i, _S + 1] * w[i, _F + 1] + w[i, _S + 2] * w[i, _F + 2]
                  + w[i, _S + 3] * w[i, _F + 3] + w[i, _S + 4] * w[i, _F + 4] + w[i, _S + 5] * w[i, _F + 5])
        p = int(desc[HEADER + RECORD * i + PARENT])
        if p >= 0:
            for k in range(6):
                w[p, _F + k] += w[i, _F + k]


@jit
def rnea(desc, q, v, a, with_gravity, tau):
    """Inverse dynamics ``tau = M(q) a + c(q, v) + g(q)`` (``g`` only if ``with_gravity``) by recursive
    Newton-Euler, Nm or N."""
    w = np.empty((int(desc[0]), _WORK))
    _kinematics(desc, q, w)
    _bodies(desc, w)
    _newton_euler(desc, w, v, a, True, with_gravity, tau)


@jit
def mass_matrix(desc, q, M):
    """The joint-space inertia matrix ``M(q)`` by the composite rigid body algorithm, both triangles."""
    w = np.empty((int(desc[0]), _WORK))
    _kinematics(desc, q, w)
    _bodies(desc, w)
    _composite(desc, w)
    _inertia_matrix(desc, w, M)


@jit
def workspace(desc):
    """A work array for :func:`arm_terms_work`, reusable across calls with the same ``desc``."""
    return np.empty((int(desc[0]), _WORK))


@jit
def arm_terms(desc, q, v1, v2, M, c1, c2, g):
    """In one pass over the kinematics of ``q``: ``M(q)``, the Coriolis and centrifugal torques
    ``c(q, v1)`` and ``c(q, v2)`` (no gravity) and the gravity torques ``g(q)``, Nm or N."""
    arm_terms_work(desc, q, v1, v2, M, c1, c2, g, workspace(desc))


@jit
def arm_terms_work(desc, q, v1, v2, M, c1, c2, g, w):
    """:func:`arm_terms` in the work array ``w`` of :func:`workspace`: no allocation, 0.07 us a call less
    (measured: 0.37 against 0.44 us for two joints, 1.20 against 1.26 us for seven)."""
    _kinematics(desc, q, w)
    _bodies(desc, w)
    _composite(desc, w)
    _inertia_matrix(desc, w, M)
    _gravity_torques(desc, w, g)
    _newton_euler(desc, w, v1, v1, False, False, c1)
    _newton_euler(desc, w, v2, v2, False, False, c2)


@jit
def cholesky(M, Lf):
    """Cholesky factor ``M = L L^T`` of a small symmetric positive definite ``M`` into the lower triangle
    of ``Lf`` (its upper triangle set to 0); reads ``M``'s lower triangle. False if ``M`` is not
    positive definite (a pivot ``<= 0`` or not finite)."""
    n = M.shape[0]
    for j in range(n):
        d = M[j, j]
        for k in range(j):
            d -= Lf[j, k] * Lf[j, k]
        if not d > 0.0:
            return False
        d = np.sqrt(d)
        Lf[j, j] = d
        for i in range(j + 1, n):
            s = M[i, j]
            for k in range(j):
                s -= Lf[i, k] * Lf[j, k]
            Lf[i, j] = s / d
        for i in range(j):
            Lf[i, j] = 0.0
    return True


@jit
def cholesky_solve(Lf, b, x):
    """Solve ``L L^T x = b`` with the factor of :func:`cholesky` (``x`` may be ``b``)."""
    n = Lf.shape[0]
    for i in range(n):
        s = b[i]
        for k in range(i):
            s -= Lf[i, k] * x[k]
        x[i] = s / Lf[i, i]
    for i in range(n - 1, -1, -1):
        s = x[i]
        for k in range(i + 1, n):
            s -= Lf[k, i] * x[k]
        x[i] = s / Lf[i, i]


@jit
def forward_dynamics(desc, q, v, tau, with_gravity, a):
    """Forward dynamics ``a = M(q)^-1 (tau - c(q, v) - g(q))`` (``g`` only if ``with_gravity``), rad/s^2
    or m/s^2. False (``a`` untouched) if ``M`` is not positive definite."""
    n = int(desc[0])
    w = np.empty((n, _WORK))
    M = np.empty((n, n))
    b = np.empty(n)
    _kinematics(desc, q, w)
    _bodies(desc, w)
    _composite(desc, w)
    _inertia_matrix(desc, w, M)
    _newton_euler(desc, w, v, v, False, with_gravity, b)
    if not cholesky(M, M):
        return False
    for i in range(n):
        b[i] = tau[i] - b[i]
    cholesky_solve(M, b, a)
    return True


@jit
def joint_origins(desc, q, out):
    """Base-frame positions ``(n, 3)`` of the joint frame origins at ``q``, m."""
    n = int(desc[0])
    w = np.empty((n, _KINEMATICS))
    _kinematics(desc, q, w)
    for i in range(n):
        for k in range(3):
            out[i, k] = w[i, _O + k]


@jit
def com_positions(desc, q, out):
    """Base-frame positions ``(n, 3)`` of the bodies' centres of mass at ``q``, ``o_i + R_i com_i``, m."""
    n = int(desc[0])
    w = np.empty((n, _KINEMATICS))
    _kinematics(desc, q, w)
    for i in range(n):
        r = HEADER + RECORD * i
        for j in range(3):
            s = w[i, _O + j]
            for k in range(3):
                s += w[i, _R + 3 * j + k] * desc[r + COM + k]
            out[i, j] = s


@jit
def energy(desc, q, v):
    """Total energy ``v^T M(q) v / 2 - sum_i m_i gravity . c_i`` (J), ``c_i`` body ``i``'s centre of mass
    in the base frame: conserved by the unforced, frictionless dynamics."""
    n = int(desc[0])
    w = np.empty((n, _WORK))
    M = np.empty((n, n))
    _kinematics(desc, q, w)
    _bodies(desc, w)
    _composite(desc, w)
    _inertia_matrix(desc, w, M)
    kinetic = 0.0
    potential = 0.0
    for i in range(n):
        s = 0.0
        for j in range(n):
            s += M[i, j] * v[j]
        kinetic += v[i] * s
        for k in range(3):
            potential -= desc[GRAVITY + k] * w[i, _BODY + 1 + k]
    return 0.5 * kinetic + potential


# ---------------------------------------------------------------------------------------------------
# builders


def _field(link, key: str, required: bool = True):
    """``link[key]`` of a mapping, else ``link.key``; None if absent and not ``required``."""
    value = link.get(key) if isinstance(link, Mapping) else getattr(link, key, None)
    if value is None and required:
        raise ValueError(f"a planar link needs {key!r}, got {link!r}")
    return value


def planar(links: Sequence, gravity: float) -> Chain:
    """The planar serial arm in the ``x``-``y`` plane, ``y`` up.

    Parameters
    ----------
    links : dicts or objects with ``name`` (optional, default ``j1``, ``j2``, ...), ``m`` (kg), ``l``
        (m), ``lc`` (m) and ``I`` (kg m^2), from the base outwards.
    gravity : its magnitude (m/s^2, >= 0), along ``-y``: ``gravity = [0, -gravity, 0]``.

    Joint 1 sits at the origin and joint ``i + 1`` at the end of link ``i``, ``l_i`` along link ``i``'s
    ``x`` axis; every joint turns about ``z``, ``q_i`` the angle of link ``i`` from link ``i - 1``
    (``q_1`` from the horizontal ``x`` axis). Link ``i``'s centre of mass lies ``lc_i`` along its ``x``
    axis; its inertia about the centre of mass is ``diag(0, I_i, I_i)``, a slender rod along ``x``
    (only the ``zz`` entry enters planar motion). One link without gravity is the inertia
    ``J = I + m lc^2``.
    """
    if not links:
        raise ValueError("a planar arm needs at least one link")
    if not gravity >= 0.0:
        raise ValueError(f"gravity is a magnitude >= 0 (m/s^2), got {gravity}")
    n = len(links)
    names, trans, com, mass, inertia = [], np.zeros((n, 3)), np.zeros((n, 3)), np.zeros(n), np.zeros((n, 3, 3))
    for i, link in enumerate(links):
        name = _field(link, "name", required=False)
        names.append(f"j{i + 1}" if name is None else name)
        m, length, lc, rod = (float(_field(link, key)) for key in ("m", "l", "lc", "I"))
        if m < 0.0 or rod < 0.0 or length < 0.0:
            raise ValueError(f"link {names[-1]!r}: m, l and I must be >= 0, got m={m}, l={length}, I={rod}")
        if i + 1 < n:
            trans[i + 1, 0] = length
        com[i, 0] = lc
        mass[i] = m
        inertia[i] = np.diag([0.0, rod, rod])
    return Chain(
        names=tuple(names), parent=np.arange(n) - 1, kind=np.zeros(n, dtype=np.int64),
        axis=np.tile([0.0, 0.0, 1.0], (n, 1)), rot=np.tile(np.eye(3), (n, 1, 1)), trans=trans,
        mass=mass, com=com, inertia=inertia, gravity=np.array([0.0, -float(gravity), 0.0]),
    )


_ALIGNED = {"X": 0, "Y": 1, "Z": 2}
_SUPPORTED = (
    "revolute (JointModelRX, RY, RZ, RevoluteUnaligned), continuous (JointModelRUBX, RUBY, RUBZ, "
    "RevoluteUnboundedUnaligned), prismatic (JointModelPX, PY, PZ, PrismaticUnaligned)"
)


def _joint_type(joint) -> tuple[int, np.ndarray] | None:
    """``(kind, unit axis)`` of a pinocchio joint model, None if not a supported one-coordinate joint.

    A continuous joint's configuration is ``(cos, sin)`` of its angle in pinocchio; here it is the angle.
    """
    short = joint.shortname().removeprefix("JointModel")
    if short in ("RX", "RY", "RZ", "RUBX", "RUBY", "RUBZ", "PX", "PY", "PZ"):
        axis = np.zeros(3)
        axis[_ALIGNED[short[-1]]] = 1.0
        return (PRISMATIC if short[0] == "P" else REVOLUTE), axis
    if short in ("RevoluteUnaligned", "PrismaticUnaligned"):
        axis = np.array(joint.extract().axis, dtype=float)
    elif short == "RevoluteUnboundedUnaligned":  # its Python binding has no axis: the angular part of S
        if joint.idx_q < 0:
            raise ValueError("a joint of a pinocchio model is needed (its configuration index is unset)")
        q = np.zeros(joint.idx_q + joint.nq)  # calc reads the model's whole configuration at idx_q
        q[joint.idx_q] = 1.0
        data = joint.createData()
        joint.calc(data, q)
        axis = np.array(data.S, dtype=float).ravel()[3:6]
    else:
        return None
    axis = axis / np.linalg.norm(axis)
    return (PRISMATIC if short.startswith("Prismatic") else REVOLUTE), axis


def _motion(kind: int, axis: np.ndarray, value: float) -> tuple[np.ndarray, np.ndarray]:
    """Placement ``(E, d)`` of a joint's frame in its placed frame at coordinate ``value``."""
    if kind == PRISMATIC:
        return np.eye(3), value * axis
    x, y, z = axis
    cross = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    return np.eye(3) + np.sin(value) * cross + (1.0 - np.cos(value)) * cross @ cross, np.zeros(3)


def _merge(parts: list[tuple[float, np.ndarray, np.ndarray]]) -> tuple[float, np.ndarray, np.ndarray]:
    """Mass, centre of mass and inertia about it of rigidly joined bodies ``(m_k, c_k, I_k)`` (one frame):
    ``m = sum m_k``, ``c = sum m_k c_k / m``, ``I = sum I_k + m_k (|d_k|^2 1 - d_k d_k^T)``, ``d_k = c_k - c``."""
    mass = sum(m for m, _, _ in parts)
    com = sum(m * c for m, c, _ in parts) / mass if mass > 0.0 else np.zeros(3)
    inertia = np.zeros((3, 3))
    for m, c, rot_inertia in parts:
        d = c - com
        inertia += rot_inertia + m * (d @ d * np.eye(3) - np.outer(d, d))
    return mass, com, inertia


def from_pinocchio(model, joints: Sequence[str] | None = None, locked: Mapping[str, float] | None = None,
                   gravity: float = 9.81) -> Chain:
    """The chain of a pinocchio ``Model`` (as from ``pinocchio.buildModelFromUrdf``).

    Parameters
    ----------
    model : the pinocchio model (read only: ``names``, ``parents``, ``joints``, ``jointPlacements``,
        ``inertias``).
    joints : the actuated joints by name, in the chain's order (a parent before its children); default
        every revolute, continuous and prismatic joint in the model's order. A continuous joint's
        coordinate is its angle (pinocchio's ``(cos, sin)``).
    locked : positions (rad or m) of the other movable joints, default 0. A locked joint's motion there
        joins the fixed placement of the joints after it, and its body, with every body rigidly
        attached, merges into the nearest actuated ancestor's (parallel axis theorem) or the base's.
        A joint of another type (spherical, planar, free-flyer, ...) can only be locked, at its
        neutral (identity) placement, without a value here.
    gravity : its magnitude (m/s^2), along the base's ``-z``.
    """
    locked = dict(locked or {})
    names = [str(name) for name in model.names]
    index = {name: j for j, name in enumerate(names) if j > 0}
    types = {j: _joint_type(model.joints[j]) for j in range(1, model.njoints)}
    supported = [names[j] for j in range(1, model.njoints) if types[j] is not None]
    for name in list(joints or []) + list(locked):
        if name not in index:
            raise ValueError(f"unknown joint {name!r}; the model's movable joints: {', '.join(names[1:])}")
    if joints is None:
        joints = [name for name in supported if name not in locked]
    joints = [str(name) for name in joints]
    if len(set(joints)) != len(joints):
        raise ValueError(f"joints listed twice: {joints}")
    for name in joints:
        if types[index[name]] is None:
            raise ValueError(f"joint {name!r} is a {model.joints[index[name]].shortname()}: "
                             f"not supported; supported are {_SUPPORTED}")
        if name in locked:
            raise ValueError(f"joint {name!r} is both actuated and locked")
    for name in locked:
        if types[index[name]] is None:
            raise ValueError(f"joint {name!r} is a {model.joints[index[name]].shortname()}: it can be locked "
                             f"only at its neutral placement, without a value in 'locked'")
    order = {index[name]: k for k, name in enumerate(joints)}
    n = len(joints)
    if n == 0:
        raise ValueError(f"no actuated joints; supported are {_SUPPORTED}")

    # anchor[j]: chain index of the actuated joint whose frame joint j's frame is fixed in (-1: the base),
    # and (rel_rot, rel_trans)[j] that frame's placement in the anchor's (the identity for an actuated joint)
    anchor = {0: -1}
    rel = {0: (np.eye(3), np.zeros(3))}
    parent, kind, axis = np.zeros(n, dtype=np.int64), np.zeros(n, dtype=np.int64), np.zeros((n, 3))
    rot, trans = np.zeros((n, 3, 3)), np.zeros((n, 3))
    parts: list[list] = [[] for _ in range(n)]
    for j in range(1, model.njoints):
        p = int(model.parents[j])
        placement = model.jointPlacements[j]
        prot, ptrans = rel[p]
        jrot = prot @ np.array(placement.rotation)
        jtrans = prot @ np.array(placement.translation) + ptrans
        if j in order:
            k = order[j]
            if anchor[p] >= k:
                raise ValueError(f"joint {names[j]!r} is listed before its ancestor {joints[anchor[p]]!r}")
            parent[k], (kind[k], axis[k]), rot[k], trans[k] = anchor[p], types[j], jrot, jtrans
            anchor[j], rel[j] = k, (np.eye(3), np.zeros(3))
        else:
            if types[j] is None:
                erot, etrans = np.eye(3), np.zeros(3)
            else:
                erot, etrans = _motion(*types[j], float(locked.get(names[j], 0.0)))
            anchor[j], rel[j] = anchor[p], (jrot @ erot, jrot @ etrans + jtrans)
        if anchor[j] >= 0:
            body = model.inertias[j]
            brot, btrans = rel[j]
            parts[anchor[j]].append((float(body.mass), brot @ np.array(body.lever) + btrans,
                                     brot @ np.array(body.inertia) @ brot.T))
    mass, com, inertia = np.zeros(n), np.zeros((n, 3)), np.zeros((n, 3, 3))
    for k in range(n):
        mass[k], com[k], inertia[k] = _merge(parts[k])
    lower, upper = np.full(n, -np.inf), np.full(n, np.inf)
    for j, k in order.items():  # the URDF's <limit> (pinocchio: a huge number where there is none)
        jm = model.joints[j]
        if jm.nq == 1:
            lo, hi = float(model.lowerPositionLimit[jm.idx_q]), float(model.upperPositionLimit[jm.idx_q])
            if abs(lo) < 1e10 and abs(hi) < 1e10 and lo <= hi:
                lower[k], upper[k] = lo, hi
    return Chain(names=tuple(joints), parent=parent, kind=kind, axis=axis, rot=rot, trans=trans, mass=mass,
                 com=com, inertia=inertia, gravity=np.array([0.0, 0.0, -float(gravity)]), lower=lower, upper=upper)


def _pinocchio(what: str):
    try:
        import pinocchio
    except ImportError:
        raise UserError(f"{what} needs pinocchio: pip install 'fricobs[urdf]'") from None
    return pinocchio


def _urdf_model(path):
    pinocchio = _pinocchio("reading a URDF")
    path = Path(path)
    if not path.is_file():
        raise UserError(f"URDF file not found: {path}")
    return pinocchio.buildModelFromUrdf(str(path))


def from_urdf(path, joints: Sequence[str] | None = None, locked: Mapping[str, float] | None = None,
              gravity: float = 9.81) -> Chain:
    """The chain of the URDF file ``path`` (read by pinocchio); ``joints``, ``locked`` and ``gravity`` as in
    :func:`from_pinocchio`. URDF ``fixed`` joints are no joints: pinocchio merges their links' inertias."""
    return from_pinocchio(_urdf_model(path), joints=joints, locked=locked, gravity=gravity)


def urdf_joint_names(path) -> tuple[str, ...]:
    """Names of the URDF's joints that can be actuated (revolute, continuous, prismatic), in its model order."""
    model = _urdf_model(path)
    return tuple(str(model.names[j]) for j in range(1, model.njoints) if _joint_type(model.joints[j]) is not None)
