"""Local stability of the smooth loop's origin and its Hopf value (3.19)-(3.22), (5.2)-(5.6)."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np
from scipy.optimize import brentq

from ..model.layout import thesis_loop_only


@dataclass
class Stability:
    jacobian: list
    eigenvalues: list  # [re, im]
    stable: bool
    routh: dict  # a, b, c of lambda^3 + a lambda^2 + b lambda + c
    r: float
    r_hopf: float  # (5.6)
    r_hopf_numeric: float  # root of the largest real part
    omega_hopf: float  # |imag| of the critical pair at r_hopf, rad/s
    lambda3_hopf: float  # the real eigenvalue at r_hopf, 1/s
    b4_over_L: float  # the eps -> infinity limit of r_hopf
    fprime0: float  # f'(0) = 2 eps Fs / pi

    def as_dict(self) -> dict:
        return asdict(self)


def _coefficients(cfg):
    pos, neg = cfg.friction.sides()
    if pos.as_tuple() != neg.as_tuple():
        raise ValueError("the origin of the smooth loop is linearised for symmetric friction only")
    J, L, n1, n2 = cfg.plant.J, cfg.observer.L, cfg.controller.n1, cfg.controller.n2
    bo = cfg.observer_b()
    fp = 2.0 * cfg.friction.eps * pos.Fs / math.pi
    b1, b2, b3, b4 = n1 / J, pos.b / J, n2 / J, (L * J + bo + n2) / J
    return J, L, fp, b1, b2, b3, b4


def jacobian_at_origin(cfg, r: float) -> np.ndarray:
    """(5.2): the smooth loop's Jacobian at the origin for compensation scale ``r``."""
    J, L, fp, b1, b2, b3, b4 = _coefficients(cfg)
    return np.array([[0.0, 1.0, 0.0], [-b1, -b2 - fp / J, -b3 + r * fp / J], [-b1, L, -b4]])


def routh(cfg, r: float) -> dict:
    """Coefficients (5.3)-(5.5) of ``lambda^3 + a lambda^2 + b lambda + c``."""
    J, L, fp, b1, b2, b3, b4 = _coefficients(cfg)
    a = fp / J + b4 + b2
    b = b1 + b4 * fp / J - L * r * fp / J + b3 * L + b2 * b4
    c = b1 * (b4 - b3) + b1 * r * fp / J
    return {"a": a, "b": b, "c": c}


def hopf_value(cfg) -> float:
    """``r_b`` of (5.6): where ``a b = c`` (b is linear and decreasing in r, c increasing)."""
    J, L, fp, b1, b2, b3, b4 = _coefficients(cfg)
    a = fp / J + b4 + b2
    beta0 = b1 + b4 * fp / J + b3 * L + b2 * b4
    beta1 = L * fp / J
    c0, c1 = b1 * (b4 - b3), b1 * fp / J
    return (a * beta0 - c0) / (a * beta1 + c1)


def _max_real(cfg, r):
    return float(np.max(np.linalg.eigvals(jacobian_at_origin(cfg, r)).real))


def stability(cfg) -> Stability:
    """Eigenvalues, Routh test and Hopf value of the smooth loop's origin."""
    thesis_loop_only(cfg, "the stability of the origin (5.2)-(5.6)")
    r = cfg.compensation.r
    jac = jacobian_at_origin(cfg, r)
    eig = np.linalg.eigvals(jac)
    eig = eig[np.lexsort((eig.imag, eig.real))]
    co = routh(cfg, r)
    stable = co["a"] > 0 and co["c"] > 0 and co["a"] * co["b"] > co["c"]
    rb = hopf_value(cfg)
    # independent check: the root in r of the largest real part of the eigenvalues
    lo, hi = 0.5 * rb, 1.5 * rb
    rb_num = brentq(lambda s: _max_real(cfg, s), lo, hi, xtol=1e-14, rtol=1e-15) \
        if _max_real(cfg, lo) < 0 < _max_real(cfg, hi) else float("nan")
    eig_b = np.linalg.eigvals(jacobian_at_origin(cfg, rb))
    pair = eig_b[np.argmax(np.abs(eig_b.imag))]
    lam3 = eig_b[np.argmin(np.abs(eig_b.imag))].real
    J, L, fp, b1, b2, b3, b4 = _coefficients(cfg)
    return Stability(
        jacobian=jac.tolist(), eigenvalues=[[float(z.real), float(z.imag)] for z in eig], stable=bool(stable),
        routh=co, r=r, r_hopf=rb, r_hopf_numeric=rb_num, omega_hopf=float(abs(pair.imag)),
        lambda3_hopf=float(lam3), b4_over_L=b4 / L, fprime0=fp,
    )
