"""Local stability of an arm's set point with smooth friction, and its Hopf value of the common ``r``.

At the set point (``x1 = q_ref``, ``x2 = xh = 0``) with gravity compensated by the controller's model
(``controller.gravity: true``, or no gravity) the arm loop is at rest: ``uc = 0``, ``fhat(0) = 0`` and
``u = g(q_ref)``. Linearised there, in the layout's states ``[x1, x2, xh]`` (blocks of n), with
``M = M(q_ref)``, ``F = diag(f_i'(0))``, ``f_i'(0) = 2 eps_i Fs_i / pi`` (the plant's friction (3.1)),
``Fc = diag`` of the same for the compensation's sets::

    A = [[ 0,          I,               0                        ],
         [-M^-1 N1,   -M^-1 (B + F),    M^-1 (r Fc - N2)          ],
         [-M^-1 N1,    L,              -L - M^-1 (N2 + B_obs)     ]]

The velocity terms ``c`` are quadratic in the velocities and the gravity terms cancel (``g - gc = 0`` with the
same model), so they leave no trace; nor does ``M``'s dependence on ``x1`` (it multiplies accelerations that are
zero at rest). For one joint this is (5.2). ``r`` is the common compensation scale (every joint's ``r`` set to
it); the Hopf value is found as for the composed loops (:func:`fricobs.analysis.stability.loop_stability`: the
largest real part's first sign change by Brent's method, and bisection on the Routh-Hurwitz test).
``tests/test_arm_gain.py`` checks ``A`` against the compiled loop's central differences.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import UserError
from ..model import rigid, robot


def check(cfg) -> None:
    """Refuse an arm whose set point is not an equilibrium of a smooth loop."""
    if cfg.friction.model != "smooth":
        raise UserError(f"{cfg.source}: friction.model: stability linearises an arm with smooth friction (3.1); "
                        "the switch model is discontinuous at zero velocity")
    if (cfg.plant.gravity or 0.0) != 0.0 or cfg.plant.kind == "urdf":
        if not cfg.controller.gravity and _gravity_at_set_point(cfg) > 0.0:
            raise UserError(f"{cfg.source}: controller.gravity: the set point is an equilibrium only with gravity "
                            "compensated (controller.gravity: true) or without gravity")


def _gravity_at_set_point(cfg) -> float:
    chain = robot.chain(cfg)
    n = chain.n
    M, c1, c2, g = np.empty((n, n)), np.empty(n), np.empty(n), np.empty(n)
    z = np.zeros(n)
    rigid.arm_terms(rigid.pack(chain), np.array(cfg.q_ref()), z, z, M, c1, c2, g)
    return float(np.max(np.abs(g)))


def jacobian(cfg, r: float) -> np.ndarray:
    """``A`` of the module docstring at the common compensation scale ``r``."""
    chain = robot.chain(cfg)
    n = chain.n
    M, c1, c2, g = np.empty((n, n)), np.empty(n), np.empty(n), np.empty(n)
    z = np.zeros(n)
    rigid.arm_terms(rigid.pack(chain), np.array(cfg.q_ref()), z, z, M, c1, c2, g)
    Minv = np.linalg.inv(M)
    joints = [cfg.joint(i) for i in range(n)]
    n1 = np.diag([j.controller.n1 for j in joints])
    n2 = np.diag([j.controller.n2 for j in joints])
    L = np.diag([j.observer.L for j in joints])
    B = np.diag([j.friction.sides()[0].b for j in joints])
    Bo = np.diag([j.observer_b() for j in joints])
    F = np.diag([2.0 * j.friction.eps * j.friction.sides()[0].Fs / math.pi for j in joints])
    Fc = np.diag([2.0 * j.friction.eps * j.compensation.sides(*j.friction.sides())[0].Fs / math.pi for j in joints])
    Z, eye = np.zeros((n, n)), np.eye(n)
    return np.block([[Z, eye, Z],
                     [-Minv @ n1, -Minv @ (B + F), Minv @ (r * Fc - n2)],
                     [-Minv @ n1, L, -L - Minv @ (n2 + Bo)]])


def stability(cfg, r_max: float = 5.0, grid: int = 501):
    """Eigenvalues at the set point and the Hopf value of the common ``r``
    (:class:`fricobs.analysis.stability.LoopStability`); ``cfg``'s own ``r`` must be common to its joints."""
    from .stability import loop_stability

    check(cfg)
    rs = {j.compensation.r for j in (cfg.joint(i) for i in range(len(cfg.joint_names)))}
    if len(rs) > 1:
        raise UserError(f"{cfg.source}: compensation.joints: stability takes a common r (every joint's r set to "
                        "it); remove the per-joint r")
    return loop_stability(cfg, r_max, grid, jacobian=jacobian)
