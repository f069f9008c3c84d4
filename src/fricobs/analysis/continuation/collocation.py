"""Periodic orbits by orthogonal collocation at Gauss points, with an adaptive mesh.

The orbit of period ``T`` is sought as ``y(tau)``, ``tau`` in [0, 1], solving
``y' = T f(y, p)`` with ``y(0) = y(1)``: piecewise polynomials of degree ``m``
on ``N`` mesh intervals, collocated at the ``m`` Gauss-Legendre points of each
interval (Doedel's lecture notes on AUTO; de Boor and Swartz). The period and the
continuation parameter are unknowns; the two missing equations are the
integral phase condition ``int <y, y_old'> dtau = 0`` and, in continuation,
the pseudo-arclength equation (:mod:`.branch`). Newton's method solves with
the Jacobian condensed interval by interval in compiled code
(:class:`Linearisation`, :func:`._kernels.condense`: AUTO's local elimination),
which also gives the tangent and the monodromy matrix, hence the Floquet
multipliers, from the same factorisation; SuperLU on the sparse matrix is the
fallback where a local block is singular.

Why collocation first: the unstable cycles near the Hopf point of (5.1) have
Floquet multipliers of 10-1000, which single shooting (:mod:`.shooting`) cannot
handle, and the thin atan layer of (3.1) near ``x2 = 0`` is resolved by
equidistributing the mesh (:func:`adapt`) instead of by an integrator's steps.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from . import _kernels as K
from .system import System


class NewtonFailure(RuntimeError):
    """The corrector did not converge."""


def dot(a: np.ndarray, b: np.ndarray) -> float:
    """``a . b`` without BLAS: a threaded BLAS dot product of these vector lengths was measured at 0.1-3 ms
    (its threads waiting for cores other processes hold) against 10 us here."""
    return float(np.einsum("i,i->", a, b))


# ----------------------------------------------------------------- basis


def lagrange(nodes: np.ndarray, x: np.ndarray) -> np.ndarray:
    """``W[q, i] = l_i(x_q)``, the Lagrange basis of ``nodes`` at ``x``."""
    x = np.atleast_1d(np.asarray(x, float))
    W = np.ones((x.size, nodes.size))
    for i in range(nodes.size):
        for l in range(nodes.size):
            if l != i:
                W[:, i] *= (x - nodes[l]) / (nodes[i] - nodes[l])
    return W


def lagrange_derivative(nodes: np.ndarray, x: np.ndarray) -> np.ndarray:
    """``D[q, i] = l_i'(x_q)``."""
    x = np.atleast_1d(np.asarray(x, float))
    D = np.zeros((x.size, nodes.size))
    for i in range(nodes.size):
        for k in range(nodes.size):
            if k == i:
                continue
            term = np.full(x.size, 1.0 / (nodes[i] - nodes[k]))
            for l in range(nodes.size):
                if l not in (i, k):
                    term *= (x - nodes[l]) / (nodes[i] - nodes[l])
            D[:, i] += term
    return D


def _radau_iia():
    """Radau IIA, three stages: nodes, Butcher matrix (from the collocation conditions), weights."""
    s6 = math.sqrt(6.0)
    c = np.array([(4.0 - s6) / 10.0, (4.0 + s6) / 10.0, 1.0])
    V = np.vander(c, 3, increasing=True)  # V[j, k] = c_j^k; a_ij: sum_j a_ij c_j^(k-1) = c_i^k / k
    A = np.array([[ci ** k / k for k in (1, 2, 3)] for ci in c]) @ np.linalg.inv(V)
    return c, A, A[-1].copy()


RADAU_C, RADAU_A, RADAU_B = _radau_iia()


@dataclass(frozen=True)
class Basis:
    """Interval basis of degree ``m``: values at ``m + 1`` equally spaced points, Gauss collocation."""

    m: int

    @cached_property
    def nodes(self) -> np.ndarray:
        return np.linspace(0.0, 1.0, self.m + 1)

    @cached_property
    def gauss(self) -> tuple[np.ndarray, np.ndarray]:
        x, w = np.polynomial.legendre.leggauss(self.m)
        return 0.5 * (x + 1.0), 0.5 * w

    @cached_property
    def Lz(self) -> np.ndarray:
        return lagrange(self.nodes, self.gauss[0])

    @cached_property
    def Dz(self) -> np.ndarray:
        return lagrange_derivative(self.nodes, self.gauss[0])

    @cached_property
    def quadrature(self) -> np.ndarray:
        """``int_0^1 l_i(s) ds`` (closed Newton-Cotes weights), exact through Gauss quadrature."""
        return self.gauss[1] @ self.Lz

    @cached_property
    def monomial(self) -> np.ndarray:
        """``C`` with ``coef = C @ values``: monomial coefficients (lowest first) of the interval polynomial."""
        return np.linalg.inv(np.vander(self.nodes, increasing=True))

    @cached_property
    def top(self) -> np.ndarray:
        """``d^m l_i / ds^m`` (constants): the m-th derivative of the interval polynomial."""
        out = np.empty(self.m + 1)
        for i in range(self.m + 1):
            den = np.prod([self.nodes[i] - self.nodes[l] for l in range(self.m + 1) if l != i])
            out[i] = math.factorial(self.m) / den
        return out

    def radau_weights(self, substeps: int) -> np.ndarray:
        """Lagrange weights at the Radau IIA stage points of ``substeps`` equal sub-steps."""
        out = np.empty((substeps, RADAU_C.size, self.m + 1))
        for q in range(substeps):
            out[q] = lagrange(self.nodes, (q + RADAU_C) / substeps)
        return out


@functools.cache
def basis(m: int) -> Basis:
    """The interval basis of degree ``m`` (one shared instance per degree, its tables computed once)."""
    return Basis(m)


# ----------------------------------------------------------------- orbits


@dataclass
class Orbit:
    """A periodic solution on a mesh: points ``Y`` (``N m`` x ``n``), period ``T``, parameter ``value``."""

    tau: np.ndarray  # mesh, N + 1 points from 0 to 1
    m: int
    Y: np.ndarray
    T: float
    value: float
    extra: dict = field(default_factory=dict)

    @property
    def N(self) -> int:
        return self.tau.size - 1

    @property
    def n(self) -> int:
        return self.Y.shape[1]

    @property
    def h(self) -> np.ndarray:
        return np.diff(self.tau)

    @property
    def basis(self) -> Basis:
        return basis(self.m)

    def __call__(self, t) -> np.ndarray:
        """States at scaled times ``t`` in [0, 1] (wrapped)."""
        t = np.mod(np.atleast_1d(np.asarray(t, float)), 1.0)
        out = np.empty((t.size, self.n))
        K.evaluate(self.Y, self.tau, self.m, self.basis.nodes, t, out)
        return out

    def sample(self, count: int = 200) -> np.ndarray:
        """``count`` states at equally spaced times over one period (the first repeated at the end)."""
        return self(np.linspace(0.0, 1.0, count))

    def weights(self) -> np.ndarray:
        """Quadrature weight of every point: ``int g(tau) dtau ~ sum_g W_g g(tau_g)``."""
        return point_weights(self.tau, self.m)

    def norm(self) -> float:
        """L2 norm ``sqrt(int |y|^2 dtau)`` of the orbit: its size (zero at the Hopf point)."""
        return math.sqrt(dot(self.weights(), np.sum(self.Y**2, axis=1)))

    def extremes(self, c: int) -> tuple[float, float]:
        """Exact ``(min, max)`` of component ``c``: roots of the derivative of each interval's polynomial.

        Only the intervals holding the largest and smallest point values and their
        neighbours can hold the extremes; their derivative polynomials' roots are the
        eigenvalues of their companion matrices, computed in one batched call.
        """
        b = self.basis
        P = self.Y.shape[0]
        N, m = self.N, self.m
        idx = (np.arange(N)[:, None] * m + np.arange(m + 1)[None, :]) % P
        vals = self.Y[idx, c]  # N x (m + 1)
        lo, hi = float(vals.min()), float(vals.max())
        cand = {int(np.argmax(vals.max(axis=1))), int(np.argmin(vals.min(axis=1)))}
        for j in list(cand):
            cand.update({(j - 1) % N, (j + 1) % N})
        rows = np.array(sorted(cand))
        coef = vals[rows] @ b.monomial.T  # monomial coefficients, lowest first
        der = coef[:, 1:] * np.arange(1, m + 1)[None, :]  # derivative, degree m - 1
        lead = der[:, -1]
        ok = np.abs(lead) > 1e-300 * np.max(np.abs(der), axis=1)
        if m >= 2 and np.any(ok):
            d = der[ok] / lead[ok, None]
            k = m - 1
            comp = np.zeros((d.shape[0], k, k))
            comp[:, 0, :] = -d[:, -2::-1]
            if k > 1:
                comp[:, np.arange(1, k), np.arange(k - 1)] = 1.0
            roots = np.linalg.eigvals(comp)
            real = (np.abs(roots.imag) < 1e-12) & (roots.real >= 0.0) & (roots.real <= 1.0)
            for i, j in zip(*np.nonzero(real), strict=True):
                x = roots[i, j].real
                v = float(np.polynomial.polynomial.polyval(x, coef[np.nonzero(ok)[0][i]]))
                lo, hi = min(lo, v), max(hi, v)
        return lo, hi

    def shifted(self, tau0: float) -> Orbit:
        """The same orbit started at scaled time ``tau0`` (on the same mesh shape)."""
        t = (point_times(self.tau, self.m) + tau0) % 1.0
        return Orbit(self.tau.copy(), self.m, self(t), self.T, self.value)


def point_times(tau: np.ndarray, m: int) -> np.ndarray:
    """Scaled times of the ``N m`` points of a mesh."""
    h = np.diff(tau)
    return (tau[:-1, None] + h[:, None] * np.linspace(0.0, 1.0, m + 1)[None, :-1]).ravel()


_WEIGHTS: dict[tuple[bytes, int], np.ndarray] = {}


def point_weights(tau: np.ndarray, m: int) -> np.ndarray:
    """Quadrature weight of every point of the mesh ``tau`` (see :meth:`Orbit.weights`); the last few meshes'
    weights are kept (a continuation step asks for them a dozen times)."""
    key = (np.ascontiguousarray(tau, float).tobytes(), m)
    W = _WEIGHTS.get(key)
    if W is None:
        if len(_WEIGHTS) > 16:
            _WEIGHTS.clear()
        W = _WEIGHTS[key] = _point_weights(tau, m)
        W.setflags(write=False)
    return W


def _point_weights(tau: np.ndarray, m: int) -> np.ndarray:
    q = basis(m).quadrature
    h = np.diff(tau)
    N = h.size
    W = np.zeros(N * m)
    for i in range(m + 1):
        idx = (np.arange(N) * m + i) % (N * m)
        np.add.at(W, idx, h * q[i])
    return W


# ----------------------------------------------------------------- mesh adaptation


def monitor(orbit: Orbit, scale: np.ndarray | None = None) -> np.ndarray:
    """Error monitor per interval: ``|y^(m+1)|^(1/(m+1))``, the (m+1)-th derivative from jumps of the m-th.

    With this density, equidistribution makes the local error ``h^(m+1) |y^(m+1)|``
    of every interval alike (de Boor's criterion, as in AUTO).
    """
    b = orbit.basis
    N, m, P = orbit.N, orbit.m, orbit.Y.shape[0]
    h = orbit.h
    idx = (np.arange(N)[:, None] * m + np.arange(m + 1)[None, :]) % P
    top = np.einsum("i,jic->jc", b.top, orbit.Y[idx]) / h[:, None] ** m  # m-th derivative per interval
    if scale is None:
        scale = np.maximum(np.max(np.abs(orbit.Y), axis=0), 1e-300)
    top = top / scale
    jump = np.abs(top - np.roll(top, 1, axis=0)) / (0.5 * (h + np.roll(h, 1)))[:, None]  # at mesh point j
    d = 0.5 * (jump + np.roll(jump, -1, axis=0))  # per interval
    return np.max(d, axis=1) ** (1.0 / (m + 1))


def _density(orbit: Orbit, floor: float) -> np.ndarray:
    dens = monitor(orbit)
    return dens + floor * max(float(np.mean(dens)), 1e-300)


def equidistribution(orbit: Orbit, floor: float = 0.05) -> float:
    """Largest share ``h_j M_j`` of the mesh density (:func:`adapt`) of one interval relative to the mean
    (1: equidistributed)."""
    share = _density(orbit, floor) * orbit.h
    return float(np.max(share) / max(float(np.mean(share)), 1e-300))


def adapt(orbit: Orbit, N: int | None = None, floor: float = 0.05) -> Orbit:
    """Re-distribute the mesh so that every interval carries an equal share of :func:`monitor`.

    ``floor`` (a fraction of the mean density) keeps intervals from growing without
    bound where the orbit is nearly polynomial. The orbit is interpolated onto the
    new mesh; a Newton correction follows in the caller.
    """
    N = orbit.N if N is None else N
    cum = np.concatenate([[0.0], np.cumsum(_density(orbit, floor) * orbit.h)])
    cum /= cum[-1]
    tau = np.interp(np.linspace(0.0, 1.0, N + 1), cum, orbit.tau)
    tau[0], tau[-1] = 0.0, 1.0
    Y = orbit(point_times(tau, orbit.m))
    return Orbit(tau, orbit.m, Y, orbit.T, orbit.value, dict(orbit.extra))


def uniform_mesh(N: int) -> np.ndarray:
    return np.linspace(0.0, 1.0, N + 1)


def from_samples(t: np.ndarray, y: np.ndarray, T: float, value: float, N: int, m: int) -> Orbit:
    """An orbit on a uniform mesh interpolated from samples ``y(t)``, ``t`` in [0, T] (one period)."""
    tau = uniform_mesh(N)
    times = point_times(tau, m) * T
    Y = np.column_stack([np.interp(times, t, y[:, c]) for c in range(y.shape[1])])
    return Orbit(tau, m, Y, T, value)


# ----------------------------------------------------------------- the discretised problem


class Problem:
    """The collocation equations of one system on one mesh, with Newton's method and tangents.

    Unknowns ``U = [Y.ravel(), T, value]``; equations: ``N m n`` collocation
    equations, then two linear conditions ``c . U = b`` supplied by the caller
    (the phase condition and, in continuation, the arclength equation).
    """

    def __init__(self, system: System, tau: np.ndarray, m: int):
        self.system = system
        self.tau = np.asarray(tau, float)
        self.m = m
        self.basis = basis(m)
        self.h = np.diff(self.tau)
        self.N = self.h.size
        self.n = system.n
        self.P = self.N * m
        self.size = self.P * self.n + 2
        self._order = None  # the sparse pattern, built only for the SuperLU fallback

    @property
    def nnz_colloc(self) -> int:
        return self.P * self.n * ((self.m + 1) * self.n + 2)

    def _build_pattern(self):
        N, m, n, P = self.N, self.m, self.n, self.P
        width = (m + 1) * n + 2
        rows = np.repeat(np.arange(P * n), width)
        j = np.repeat(np.arange(N), m * n)  # interval of every equation row
        pts = (j[:, None] * m + np.arange(m + 1)[None, :]) % P  # (P n) x (m + 1)
        ycols = (pts[:, :, None] * n + np.arange(n)[None, None, :]).reshape(P * n, -1)
        cols = np.column_stack([ycols, np.full(P * n, P * n), np.full(P * n, P * n + 1)]).ravel()
        dense_r = np.repeat(np.arange(P * n, P * n + 2), self.size)
        dense_c = np.tile(np.arange(self.size), 2)
        r = np.concatenate([rows, dense_r])
        c = np.concatenate([cols, dense_c])
        order = np.lexsort((r, c))  # column-major
        self._nnz_colloc = rows.size
        indptr = np.zeros(self.size + 1, np.int64)
        np.add.at(indptr, c + 1, 1)
        self._indptr = np.cumsum(indptr)
        self._indices = r[order].astype(np.int32)
        self._order = order

    # ---- pieces
    def unknowns(self, orbit: Orbit) -> np.ndarray:
        return np.concatenate([orbit.Y.ravel(), [orbit.T, orbit.value]])

    def orbit(self, U: np.ndarray, extra: dict | None = None) -> Orbit:
        return Orbit(self.tau.copy(), self.m, U[:-2].reshape(self.P, self.n).copy(), float(U[-2]), float(U[-1]),
                     extra or {})

    def residual_jacobian(self, U: np.ndarray):
        """Collocation residual and the values of its partials (in pattern order)."""
        Y = U[:-2].reshape(self.P, self.n)
        T, v = float(U[-2]), float(U[-1])
        dp = self.system.fd_step(v)
        res = np.empty(self.P * self.n)
        vals = np.empty(self.nnz_colloc)
        K.assemble(Y, self.h, T, self.system.at(v), self.system.at(v + dp), self.system.at(v - dp), dp,
                   self.system.model, self.basis.Lz, self.basis.Dz, res, vals)
        return res, vals

    def matrix(self, vals: np.ndarray, rows: list[np.ndarray]) -> sp.csc_matrix:
        if self._order is None:
            self._build_pattern()
        data = np.concatenate([vals] + rows)[self._order]
        return sp.csc_matrix((data, self._indices, self._indptr), shape=(self.size, self.size))

    def phase_row(self, ref: Orbit) -> np.ndarray:
        """Gradient of ``int <y, y_ref'> dtau`` w.r.t. ``U`` (a dense row; the condition is linear)."""
        b = self.basis
        Yr = ref.Y if ref.Y.shape[0] == self.P and np.array_equal(ref.tau, self.tau) else \
            ref(point_times(self.tau, self.m))
        z, w = b.gauss
        N, m, n, P = self.N, self.m, self.n, self.P
        idx = (np.arange(N)[:, None] * m + np.arange(m + 1)[None, :]) % P
        dref = np.einsum("ki,jic->jkc", b.Dz, Yr[idx])  # h_j * y_ref' at the Gauss points
        # sum_j h_j sum_k w_k <sum_i Lz[k,i] Y_ji, y_ref'(z_jk)>, and h_j y_ref' = dref
        coef = np.einsum("k,ki,jkc->jic", w, b.Lz, dref)  # N x (m+1) x n
        row = np.zeros(P * n)
        np.add.at(row.reshape(P, n), idx.ravel(), coef.reshape(N * (m + 1), n))
        return np.concatenate([row, [0.0, 0.0]])

    # ---- linear algebra
    def linearise(self, U: np.ndarray, res_vals=None) -> Linearisation:
        """The Jacobian at ``U``, condensed interval by interval (:class:`Linearisation`)."""
        res, vals = self.residual_jacobian(U) if res_vals is None else res_vals
        return Linearisation(self, vals, res)

    # ---- Newton
    def solve(self, U0: np.ndarray, conditions: list[tuple[np.ndarray, float]], *, tol: float = 1e-10,
              max_iter: int = 12, size: float | None = None):
        """Newton's method for the collocation equations plus two linear ``conditions`` ``(c, b)``.

        Convergence is relative: the state update is measured against ``size``
        (default: the largest state value of the orbit), so cycles of 1e-9 rad
        converge as well as cycles of 1 rad. Returns ``(U, iterations, lin)``
        with ``lin`` the last iteration's :class:`Linearisation`.
        """
        U = U0.copy()
        rows = np.array([c for c, _ in conditions])
        nY = self.P * self.n
        history: list[float] = []
        for it in range(1, max_iter + 1):
            lin = self.linearise(U)
            g = np.concatenate([lin.res, [dot(c, U) - b for c, b in conditions]])
            if not np.all(np.isfinite(g)):
                raise NewtonFailure("non-finite residual")
            dU = lin.solve(-g[:nY], rows, -g[nY:])
            if not np.all(np.isfinite(dU)):
                raise NewtonFailure("singular Jacobian")
            U += dU
            ysize = size if size is not None else max(float(np.max(np.abs(U[:nY]))), 1e-300)
            dy = float(np.max(np.abs(dU[:nY]))) / ysize
            dT = abs(dU[-2]) / abs(U[-2])
            dv = abs(dU[-1]) / max(abs(U[-1]), 1.0)
            # the parameter to 1e-3 tol: near the Hopf point r - r_b is ~1e-10 (quadratic convergence:
            # one more iteration at most)
            if dy < tol and dT < tol and dv < 1e-3 * tol:
                return U, it, lin
            if it >= 3 and dy > 1e3:
                break
            # stalled: the update no longer shrinks (halved at least every two iterations when converging);
            # the caller retries with a shorter step rather than spending the remaining iterations
            if it >= 4 and dy > 0.5 * history[-2]:
                break
            history.append(dy)
        raise NewtonFailure(f"no convergence in {max_iter} iterations (last relative update {dy:.2e})")

    def tangent(self, U: np.ndarray, phase: np.ndarray, direction: np.ndarray,
                lin: Linearisation | None = None) -> np.ndarray:
        """Null vector of the collocation Jacobian and phase row, with ``direction . t = 1``."""
        lin = lin or self.linearise(U)
        return lin.solve(np.zeros(self.P * self.n), np.array([phase, direction]), np.array([0.0, 1.0]))

    # ---- Floquet multipliers
    def monodromy(self, orbit: Orbit, substeps: int = 2) -> np.ndarray:
        """Monodromy matrix by L-stable Radau IIA integration of the variational equation along the orbit."""
        out = np.empty((self.n, self.n))
        K.monodromy(orbit.Y, self.h, orbit.T, self.system.at(orbit.value), self.system.model,
                    self.basis.radau_weights(substeps), RADAU_A, RADAU_B, substeps, out)
        return out


class Linearisation:
    """The collocation Jacobian at one point, condensed (:func:`._kernels.condense`): bordered solves and the
    monodromy matrix of the discretised variational equation from one factorisation.

    Where a local block is singular (not seen on the friction loop) the sparse
    matrix is factored by SuperLU instead and the monodromy is not available.

    The trivial and the slow multipliers agree with the Radau IIA integration of
    the variational equation (:meth:`Problem.monodromy`); the loop's fast mode
    (``lambda_3`` ~ -1e5 1/s) comes out as the product of Gauss collocation's
    stability function over the intervals, which tends to 1 in modulus for very
    stiff steps: 0.3-0.5 on coarse meshes instead of about 0. It stays inside the
    unit circle (the method is A-stable), so stability is read correctly;
    ``branch.Settings(monodromy="radau")`` gives the integrated value.
    """

    def __init__(self, prob: Problem, vals: np.ndarray, res: np.ndarray):
        self.prob, self.vals, self.res = prob, vals, res
        N, m, n = prob.N, prob.m, prob.n
        q = m * n
        self.lu = np.empty((N, q, q))
        self.piv = np.empty((N, q), np.int64)
        self.W = np.empty((N, q, n))
        self.V = np.empty((N, q, 2))
        self.mono = np.empty((n, n))
        self.ok = bool(K.condense(vals, N, m, n, self.lu, self.piv, self.W, self.V, self.mono))

    def solve(self, b: np.ndarray, rows: np.ndarray, bd: np.ndarray) -> np.ndarray:
        """Solve ``J x = b`` for the collocation rows with the two bordering ``rows`` ``x = bd``."""
        p = self.prob
        rows = np.ascontiguousarray(rows, float)
        x = np.empty(p.size)
        if self.ok and K.condensed_solve(self.lu, self.piv, self.W, self.V, np.ascontiguousarray(b, float), rows,
                                         np.ascontiguousarray(bd, float), p.N, p.m, p.n, x):
            return x
        lu = spla.splu(p.matrix(self.vals, list(rows)), permc_spec="MMD_AT_PLUS_A")
        return lu.solve(np.concatenate([b, bd]))

    @property
    def monodromy(self) -> np.ndarray | None:
        """The discrete monodromy matrix (product of the intervals' step maps), or None."""
        return self.mono.copy() if self.ok else None


def correct(system: System, orbit: Orbit, *, fix_value: bool = True, tol: float = 1e-10,
            max_iter: int = 20) -> tuple[Orbit, int]:
    """Newton-correct an approximate orbit at its parameter value (phase condition against itself)."""
    prob = Problem(system, orbit.tau, orbit.m)
    U0 = prob.unknowns(orbit)
    fix = np.zeros(prob.size)
    fix[-1] = 1.0
    U, it, _ = prob.solve(U0, [(prob.phase_row(orbit), 0.0), (fix, orbit.value)], tol=tol, max_iter=max_iter)
    return prob.orbit(U), it
