"""Local stability of the smooth loop's origin and its Hopf value (3.19)-(3.22), (5.2)-(5.6)."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np
from scipy.optimize import brentq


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
    """Eigenvalues, Routh test and Hopf value of the smooth loop's origin; a loop of other blocks:
    :func:`loop_stability` (the same found numerically)."""
    from ..model.assemble import is_thesis_loop

    if not is_thesis_loop(cfg):
        return loop_stability(cfg)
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


# ------------------------------------------------------------------ any smooth loop (composed blocks)


def smooth_loop(cfg) -> bool:
    """Whether ``cfg``'s loop has a smooth field at the origin: static smooth friction (3.1), or a LuGre
    plant with the smooth compensation (3.1); the other laws are discontinuous at ``x2 = 0`` or ``xh = 0``."""
    fr = cfg.friction
    return fr.model == "smooth" or (fr.model == "lugre" and cfg.compensation.law == "smooth")


@dataclass
class LoopStability:
    """The origin of a composed smooth loop, linearised numerically (the states of ``states``)."""

    states: list
    jacobian: list
    eigenvalues: list  # [re, im], sorted by real part
    stable: bool
    characteristic: list  # coefficients of det(lambda I - A), highest power first
    r: float
    r_hopf: float | None  # the smallest r >= 0 where a complex pair crosses the imaginary axis
    omega_hopf: float | None
    lambda3_hopf: float | None  # the largest real part of the other eigenvalues at r_hopf
    r_hopf_numeric: float | None  # the same root found a second way (bisection on the Routh-Hurwitz test)
    routh: None = None  # the cubic's test belongs to the thesis's loop

    def as_dict(self) -> dict:
        return asdict(self)


def loop_jacobian(cfg, r: float) -> np.ndarray:
    """The Jacobian at the origin of ``cfg``'s composed loop at compensation scale ``r``: the composed
    kernels' central differences (:func:`fricobs.model.composed.jacobian`), in the layout's states."""
    from .. import params as P
    from ..model import assemble, kernels, loop

    rec = P.from_config(cfg)
    rec[P.R] = r
    model = assemble.kernel_model(cfg, loop.ESTIMATE, rec)
    n = kernels.nstates(model)
    out = np.empty((n, n))
    kernels.jacobian(0.0, np.zeros(n), P.frozen(rec), model, 0.0, out)
    return out


def _hurwitz(coeffs) -> bool:
    """Routh-Hurwitz test of a monic polynomial (highest power first): every first-column entry > 0."""
    c = np.asarray(coeffs, dtype=float) / coeffs[0]
    n = len(c) - 1
    rows = [c[0::2].copy(), c[1::2].copy()]
    width = len(rows[0])
    rows = [np.pad(r, (0, width - len(r))) for r in rows]
    for _ in range(n - 1):
        a, b = rows[-2], rows[-1]
        if b[0] <= 0.0:
            return False
        nxt = np.zeros(width)
        nxt[:-1] = (b[0] * a[1:] - a[0] * b[1:]) / b[0]
        rows.append(nxt)
    return bool(all(r[0] > 0.0 for r in rows[: n + 1]))


def loop_stability(cfg, r_max: float = 5.0, grid: int = 501, jacobian=None) -> LoopStability:
    """Eigenvalues of the composed smooth loop's origin and its Hopf value of ``r``, found numerically: the
    largest real part of the eigenvalues is scanned over ``r`` in ``[0, r_max]`` and its first sign change
    refined by Brent's method; the Routh-Hurwitz test of the characteristic polynomial, bisected, gives
    the same root a second way. ``jacobian(cfg, r)``: the Jacobian at the equilibrium (default
    :func:`loop_jacobian`; an arm's: :func:`fricobs.analysis.arm_stability.jacobian`)."""
    from ..errors import UserError
    from ..model.layout import for_config

    if not smooth_loop(cfg):
        raise UserError(f"{cfg.source}: stability linearises a smooth loop only (friction.model: smooth, or lugre "
                        "with compensation.law: smooth); this loop's friction or compensation is discontinuous "
                        "at zero velocity")
    loop_jacobian_ = loop_jacobian if jacobian is None else jacobian
    r = cfg.compensation.r
    jac = loop_jacobian_(cfg, r)
    eig = np.linalg.eigvals(jac)
    eig = eig[np.lexsort((eig.imag, eig.real))]

    def top(s):
        return float(np.max(np.linalg.eigvals(loop_jacobian_(cfg, s)).real))

    def hurwitz(s):
        return _hurwitz(np.poly(loop_jacobian_(cfg, s)))

    rs = np.linspace(0.0, r_max, grid)
    tops = [top(s) for s in rs]
    r_b = omega = lam3 = r_b2 = None
    for a, b, ta, tb in zip(rs[:-1], rs[1:], tops[:-1], tops[1:], strict=True):
        if ta < 0.0 <= tb:
            r_b = float(brentq(top, a, b, xtol=1e-14, rtol=1e-15))
            e_b = np.linalg.eigvals(loop_jacobian_(cfg, r_b))
            k = int(np.argmax(e_b.real + 0.0 * e_b.imag))
            omega = float(abs(e_b[k].imag))
            rest = np.delete(e_b, [k, int(np.argmin(np.abs(e_b - np.conj(e_b[k]))))]) if omega > 0 else \
                np.delete(e_b, [k])
            lam3 = float(np.max(rest.real)) if rest.size else None
            lo, hi = a, b
            if hurwitz(lo) and not hurwitz(hi):
                for _ in range(200):
                    mid = 0.5 * (lo + hi)
                    lo, hi = (mid, hi) if hurwitz(mid) else (lo, mid)
                    if hi - lo <= 1e-15 * max(1.0, hi):
                        break
                r_b2 = 0.5 * (lo + hi)
            break
    return LoopStability(
        states=list(for_config(cfg).names), jacobian=jac.tolist(),
        eigenvalues=[[float(z.real), float(z.imag)] for z in eig], stable=bool(np.max(eig.real) < 0.0),
        characteristic=[float(c) for c in np.poly(jac)], r=r, r_hopf=r_b, omega_hopf=omega, lambda3_hopf=lam3,
        r_hopf_numeric=r_b2)
