"""The closed loop of an arm of n joints (docs/arms.md, 'The loop'): every block of the thesis's loop per joint,
coupled through the arm's rigid-body dynamics (:mod:`.rigid`).

Vectors over the joints, ``diag()`` of the per-joint values::

    M(x1) x2' = u - c(x1, x2) - g(x1) - B x2 - f(x2)        c: Coriolis and centrifugal torques
    xh  = zh + L x1,   zh' = -L xh + M^-1 (u - fhat - c(x1, xh) - g(x1) - B_obs xh)
    uc  = -N1 (x1 - q_ref) - N2 xh,   u = uc + fhat(xh) + gc(x1)
    fhat_i = r_i fc_i (joint i's compensation rule),   gc = g with controller.gravity, else 0

so ``xh' = L e + M^-1 (uc + gc - g - c(x1, xh) - B_obs xh)`` and the observer error ``e = x2 - xh`` obeys
``e' = -L e + M^-1 (c(x1, xh) - c(x1, x2) + (B_obs - B) x2 - B_obs e + d)`` with ``d = fhat - f``. In error
coordinates (``[x1, x2, e]``, the default) ``d`` is formed per joint without cancellation where the joint's
velocity and estimate lie on one smooth branch of its friction law, as in the one-link loop (:mod:`.loop`), so
``e = 0`` is exactly invariant for ``r = 1``: ``c(x1, xh) - c(x1, x2)`` is then a difference of equal numbers.

Friction per joint: smooth (3.1), or the switch model (4.50). With several joints a joint in its stick band
(``|x2_i| <= eta``) is held by the torque that keeps its acceleration zero given the others: with F the joints
that move (slip, or released) and S the stuck ones, ``M_FF a_F = tau_F - B_F x2_F - f_F`` with
``tau = u - c(x1, x2) - g(x1)``, and joint i in S needs ``h_i = tau_i - (M_SF a_F)_i``. If ``|h_i|`` is at most
its static level in the direction of ``h_i`` the joint sticks with ``f_i = h_i``; else it is released with
``f_i = Fs sgn(h_i)`` (the band's transition rule of (4.50)). The released joints join F and the holding torques
are recomputed until every joint left in S is within its level (a joint released in one evaluation stays
released in it, so this ends after at most n rounds). For one joint, ``h = u`` and this is (4.50) itself:
``f = u`` if ``|u| <= Fs``, else ``Fs sgn(u)``; then ``J x2' = -b x2`` in the band.

Parameters: one float array ``pa`` (:func:`pack`): ``[n, the joints' records (n x NPAR, :mod:`fricobs.params`),
q_ref (n), the rigid-body description (:func:`fricobs.model.rigid.pack`)]``; the kernel model (:func:`model`) is
a tuple of the family :data:`FAMILY` (its length) with the offsets and the run's choices.
"""

from __future__ import annotations

import numpy as np

from .._jit import jit, kernel
from ..params import B_OBS, ETA, FC, FS, NEG, NPAR, POS, SMOOTH, T_ORIGIN, B, L, R
from . import adaptive, controller, plant, rigid
from . import friction as fr

FAMILY = 15  # = kernels.ARM: the length of an arm's model tuple
PLANT_FAMILY = 16  # = kernels.ARM_PLANT: the arm alone under held torques (the sampled-data loop)
ERROR = 0  # coordinates [x1, x2, e] (= loop.ERROR)
ESTIMATE = 1  # [x1, x2, xh] (= loop.ESTIMATE)
# entries of the model tuple
COORDS, LAW, N, REC, QREF, DESC, GCOMP, EXACT, UHELD, SCRATCH, ADAPT, NOMINAL = 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12
SHIFT = 13
# ADAPT: 1 with an adaptive compensation (its states eh, theta.Fs, theta.Fc per joint after the loop's 3 n);
# NOMINAL: the offset of the joints' configured plant sets in pa (0: no drift; else their levels drift in time);
# SHIFT: 1 where the positions in the state are measured from the set point (``y[:n] = x1 - q_ref``: continuation
# about the set point, whose position error is then exact, not a difference of rounded positions)
NOMINAL_SETS = 6  # per joint: Fs, Fc, b of the positive set, then of the negative set
NV = 18  # rows of the per-joint buffer of :func:`terms`


def scratch_size(n: int) -> int:
    """Floats of the work space at the end of an arm's parameter array (:func:`buffers`)."""
    return 2 * n * n + NV * n + 2 * n + n * rigid.WORK


def model(coords: int, law: int, n: int, gravity_compensation: bool, exact: bool, adapt: bool = False,
          drift: bool = False, shift: bool = False) -> tuple:
    """The kernel model of an arm of ``n`` joints in ``coords`` with the friction law ``law`` (``p[MODEL]``'s code:
    smooth or switch); ``exact``: the compensation is the plant's own friction model (the friction difference
    may then be formed without cancellation); ``adapt``: an adaptive compensation per joint; ``drift``: the
    plant's friction levels drift (:func:`pack` with ``drift=True`` keeps their configured values); ``shift``:
    the state's positions are measured from the set point (``x1 - q_ref``)."""
    rec = 1
    qref = rec + n * NPAR
    desc = qref + n
    scratch = desc + rigid.HEADER + rigid.RECORD * n
    held = scratch + scratch_size(n)
    nominal = held + n if drift else 0
    return (FAMILY, int(coords), int(law), int(n), rec, qref, desc, int(bool(gravity_compensation)),
            int(bool(exact)), held, scratch, int(bool(adapt)), nominal, int(bool(shift))) + (0,) * (FAMILY - 14)


def nstates(m: tuple) -> int:
    """States of the arm loop ``m``: ``3 n``, and ``3 n`` more with an adaptive compensation."""
    return 3 * int(m[N]) * (2 if m[ADAPT] else 1)


def plant_model(law: int, n: int, drift: bool = False) -> tuple:
    """The kernel model of an arm of ``n`` joints alone under the torques held in its parameter array
    (:func:`pack`: the entries after the work space), friction law ``law``; ``drift``: its levels drift."""
    m = model(ESTIMATE, law, n, False, False, False, drift)
    return m + (0,) * (PLANT_FAMILY - FAMILY)


def pack(records: np.ndarray, q_ref, desc: np.ndarray, drift: bool = False) -> np.ndarray:
    """The parameter array of an arm: the joints' records (an ``(n, NPAR)`` array), the set point, the
    rigid-body description, then a work space for the kernels (:func:`buffers`: a field evaluation allocates
    nothing; an allocation cost more than the rigid-body terms) and the torques held on the plant between samples
    (written by the sampled-data loop, read by :func:`plant_field`). One array per run: the kernels write
    into it."""
    records = np.asarray(records, dtype=float)
    n = records.shape[0]
    if desc.shape[0] != rigid.HEADER + rigid.RECORD * n:
        raise ValueError("the rigid-body description of an arm of n joints has HEADER + RECORD n entries")
    parts = [[float(n)], records.ravel(), np.asarray(q_ref, dtype=float).reshape(n), desc, np.zeros(scratch_size(n)),
             np.zeros(n)]
    if drift:  # the configured levels, from which each evaluation sets the drifted ones (:func:`_drift_to`)
        parts.append(np.concatenate([records[:, off + k] for off in (POS, NEG) for k in (FS, FC, B)]))
    return np.concatenate(parts)


def set_origin(pa: np.ndarray, m: tuple, origin: float) -> None:
    """Set every joint's record's time origin (the global time of an integrator call's local t = 0)."""
    for i in range(int(m[N])):
        pa[m[REC] + i * NPAR + T_ORIGIN] = origin


@kernel
def _drift_to(t, pa, m):
    """Write every joint's plant levels at the local time ``t`` into its record (from the configured ones kept
    at ``m[NOMINAL]``): ``Fs``, ``Fc``, ``b`` of both sets times ``1 + (k - 1) s(t)``; the compensation's sets
    keep theirs. Nothing without a drift."""
    if m[NOMINAL] == 0:
        return
    n = m[N]
    for i in range(n):
        p = _record(pa, m, i)
        ks, kc, kb = adaptive.factors(t, p)
        for side in range(2):
            off = POS if side == 0 else NEG
            base = m[NOMINAL] + (3 * side) * n + i
            p[off + FS] = pa[base] * ks
            p[off + FC] = pa[base + n] * kc
            p[off + B] = pa[base + 2 * n] * kb


@kernel
def _record(pa, m, i):
    """Joint ``i``'s parameter record (a view of ``pa``)."""
    start = m[REC] + i * NPAR
    return pa[start:start + NPAR]


@kernel
def record_of(pa, m, i):
    """Joint ``i``'s parameter record (a view of ``pa``), for the sampled-data loop."""
    return _record(pa, m, i)


@kernel
def _split(y, m, x1, x2, xh, e):
    """Fill the joints' ``x1, x2, xh, e`` from a state in the model's coordinates."""
    n = m[N]
    for i in range(n):
        x1[i] = y[i]
        x2[i] = y[n + i]
        if m[COORDS] == ERROR:
            e[i] = y[2 * n + i]
            xh[i] = x2[i] - e[i]
        else:
            xh[i] = y[2 * n + i]
            e[i] = x2[i] - xh[i]


@jit
def solve_sub(M, idx, k, rhs, out, work):
    """Solve ``M[idx, idx] out = rhs`` for the first ``k`` indices ``idx`` (whole numbers, stored as floats):
    the sub-matrix copied into ``work`` and factored there (:func:`fricobs.model.rigid.cholesky`); ``rhs``, ``out``
    indexed 0..k-1. Returns False if the sub-matrix is not positive definite."""
    S = work[:k, :k]
    for a in range(k):
        for b in range(a + 1):
            S[a, b] = M[int(idx[a]), int(idx[b])]
    if not rigid.cholesky(S, S):
        return False
    rigid.cholesky_solve(S, rhs[:k], out[:k])
    return True


@jit
def _stick(M, tau, x2, f, stuck, pa, m, idx_f, rhs, a_f, work):
    """The switch model's friction of the joints in their stick band (see the module docstring): ``f`` holds the
    slipping joints' friction on entry and every joint's on return; ``stuck[i]`` is set for the joints held.
    ``tau = u - c(x1, x2) - g(x1)``; ``idx_f``, ``rhs``, ``a_f`` (n) and ``work`` (n x n): buffers."""
    n = m[N]
    for i in range(n):
        stuck[i] = 1.0 if abs(x2[i]) <= _record(pa, m, i)[ETA] else 0.0
    for _ in range(n + 1):
        k = 0
        for i in range(n):
            if stuck[i] == 0.0:
                idx_f[k] = i
                rhs[k] = tau[i] - plant.viscous(x2[i], _record(pa, m, i)) * x2[i] - f[i]
                k += 1
        if k == n:
            return
        if k > 0:
            solve_sub(M, idx_f, k, rhs, a_f, work)
        released = False
        for i in range(n):
            if stuck[i] == 1.0:
                h = tau[i]
                for j in range(k):
                    h -= M[i, int(idx_f[j])] * a_f[j]
                level = fr.static_level(h, _record(pa, m, i))
                if abs(h) <= level:
                    f[i] = h
                else:
                    f[i] = level * fr.sgn(h)
                    stuck[i] = 0.0
                    released = True
        if not released:
            return


@kernel
def buffers(pa, m):
    """The work arrays of :func:`terms` for the model ``m``, views of the work space in ``pa``: ``(mats (2, n, n),
    v (NV, n), ints (2, n): joint indices and flags as floats, rigid (n, rigid.WORK))``."""
    n = m[N]
    s = m[SCRATCH]
    mats = pa[s:s + 2 * n * n].reshape((2, n, n))
    s += 2 * n * n
    v = pa[s:s + NV * n].reshape((NV, n))
    s += NV * n
    ints = pa[s:s + 2 * n].reshape((2, n))
    s += 2 * n
    return mats, v, ints, pa[s:s + n * rigid.WORK].reshape((n, rigid.WORK))


@kernel
def _smooth_difference(x2, e, p):
    """``d = r f(xh) - f(x2)`` of smooth friction (3.1) at ``xh = x2 - e``, formed without cancellation
    (``-r e S + (r - 1) f(x2)``, ``S`` the mean slope), as in the one-link loop."""
    r = p[R]
    S, fv = fr.smooth_mean_slope_and_value(x2, e, p)
    d = -r * e * S
    if r != 1.0:
        d += (r - 1.0) * fv
    return d


@jit
def _friction(M, x2, u, c2, g, pa, m, mats, v, ints):
    """Every joint's friction into ``v[9]`` under the torques ``u`` (smooth (3.1), or the switch model with the
    stuck joints held, :func:`_stick`, on ``tau = u - c(x1, x2) - g(x1)``); ``ints[0]``: the stuck joints."""
    n = m[N]
    f = v[9]
    for i in range(n):
        p = _record(pa, m, i)
        ints[0, i] = 0.0
        if m[LAW] == SMOOTH:
            f[i] = fr.smooth(x2[i], p)
        elif abs(x2[i]) > p[ETA]:
            f[i] = fr.slip(x2[i], p)
        else:
            f[i] = 0.0
    if m[LAW] != SMOOTH:
        tau = v[13]
        for i in range(n):
            tau[i] = u[i] - c2[i] - g[i]
        _stick(M, tau, x2, f, ints[0], pa, m, ints[1], v[14], v[15], mats[1])


@jit
def terms(y, pa, m, mats, v, ints, w, full):
    """Everything the field and the torques need at ``y``, into the buffers of :func:`buffers`: ``mats[0]`` the
    mass matrix ``M(x1)``; rows of ``v``: 0 ``c(x1, x2)``, 1 ``c(x1, xh)``, 2 ``g(x1)``, 3-6 ``x1, x2, xh, e``,
    7 ``uc``, 8 the total torque ``u``, 9 the friction ``f``, 10 the compensation ``fc`` (unscaled), 11
    ``d = r fc - f`` (cancellation-free where it applies), 12 the gravity compensation ``gc``; ``ints[0]``: 1 where
    the switch model holds the joint. ``full`` False (the field of the smooth model): ``u``, ``f`` and ``fc`` are
    left out where ``d`` does not need them."""
    n = m[N]
    law = m[LAW]
    M = mats[0]
    c2, ch, g, x1, x2, xh, e, uc, u, f, fc, d, gc = v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7], v[8], v[9], \
        v[10], v[11], v[12]
    stuck = ints[0]
    _split(y, m, x1, x2, xh, e)
    qref = pa[m[QREF]:m[QREF] + n]
    if m[SHIFT] == 1:
        for i in range(n):
            x1[i] += qref[i]
    rigid.arm_terms_work(pa[m[DESC]:], x1, x2, xh, M, c2, ch, g, w)
    exact = m[COORDS] == ERROR and m[EXACT] == 1
    fast = law == SMOOTH and exact and not full
    for i in range(n):
        p = _record(pa, m, i)
        uc[i] = controller.pd(y[i] if m[SHIFT] == 1 else x1[i] - qref[i], xh[i], p)
        gc[i] = g[i] if m[GCOMP] == 1 else 0.0
        stuck[i] = 0.0
        if fast:
            d[i] = _smooth_difference(x2[i], e[i], p)
            continue
        if m[ADAPT] == 1:
            fc[i] = adaptive.compensation(uc[i], xh[i], y[4 * n + i], y[5 * n + i], p, law)
        else:
            fc[i] = controller.compensation_law(uc[i], xh[i], p, law)
        u[i] = uc[i] + p[R] * fc[i] + gc[i]
    if fast:
        return
    _friction(M, x2, u, c2, g, pa, m, mats, v, ints)
    for i in range(n):
        p = _record(pa, m, i)
        r = p[R]
        d[i] = r * fc[i] - f[i]
        if exact:
            if law == SMOOTH:
                d[i] = _smooth_difference(x2[i], e[i], p)
            elif abs(x2[i]) > p[ETA] and abs(xh[i]) > p[ETA] and fr.same_side(x2[i], xh[i]):
                sg = fr.sgn(x2[i])
                g_c, g_a, dg_de = fr.stribeck_pair(x2[i], e[i], p, fr.side(x2[i]))
                d[i] = -r * e[i] * dg_de * sg + (r - 1.0) * g_c * sg


@jit
def field(t, y, pa, m, out):
    """Write the arm loop's field at ``y`` (in the model's coordinates) into ``out``."""
    n = m[N]
    _drift_to(t, pa, m)
    mats, v, ints, w = buffers(pa, m)
    terms(y, pa, m, mats, v, ints, w, False)
    M, Lf = mats[0], mats[1]
    c2, ch, g, x2, xh, e, uc, d, gc, rhs = v[0], v[1], v[2], v[4], v[5], v[6], v[7], v[11], v[12], v[16]
    rigid.cholesky(M, Lf)
    for i in range(n):
        p = _record(pa, m, i)
        rhs[i] = uc[i] + gc[i] - g[i] - c2[i] - plant.viscous(x2[i], p) * x2[i] + d[i]
        out[i] = x2[i]
    rigid.cholesky_solve(Lf, rhs, out[n:2 * n])
    for i in range(n):
        p = _record(pa, m, i)
        if m[COORDS] == ERROR:
            bo = p[B_OBS]
            rhs[i] = ch[i] - c2[i] + (bo - plant.viscous(x2[i], p)) * x2[i] - bo * e[i] + d[i]
        else:
            rhs[i] = uc[i] + gc[i] - g[i] - ch[i] - p[B_OBS] * xh[i]
    rigid.cholesky_solve(Lf, rhs, out[2 * n:3 * n])
    for i in range(n):
        if m[COORDS] == ERROR:
            out[2 * n + i] -= _record(pa, m, i)[L] * e[i]
        else:
            out[2 * n + i] += _record(pa, m, i)[L] * e[i]
    if m[ADAPT] == 1:  # each joint's adaptation (fricobs.model.adaptive), read from y, xh and uc
        for i in range(n):
            p = _record(pa, m, i)
            eh = y[3 * n + i]
            out[3 * n + i] = adaptive.filter_rate(x2[i], xh[i], eh, p)
            out[4 * n + i], out[5 * n + i] = adaptive.rates(uc[i], xh[i], eh, y[4 * n + i], y[5 * n + i], p, m[LAW])


@jit
def plant_terms(y, pa, m, mats, v, ints, w):
    """The arm alone (``y = [x1, x2]``) under the held torques ``u = pa[m[UHELD]:]``: into the buffers of
    :func:`buffers`: ``mats[0]`` ``M(x1)``, ``v`` rows 0 ``c(x1, x2)``, 2 ``g(x1)``, 8 ``u``, 9 the friction (the
    switch model's stuck joints held as in :func:`terms`), ``ints[0]`` the stuck joints."""
    n = m[N]
    M = mats[0]
    c2, ch, g, x1, x2, u = v[0], v[1], v[2], v[3], v[4], v[8]
    for i in range(n):
        x1[i] = y[i]
        x2[i] = y[n + i]
        u[i] = pa[m[UHELD] + i]
    rigid.arm_terms_work(pa[m[DESC]:], x1, x2, x2, M, c2, ch, g, w)
    _friction(M, x2, u, c2, g, pa, m, mats, v, ints)


@jit
def plant_field(t, y, pa, m, out):
    """The arm alone under held torques: ``[x1, x2]' = [x2, M^-1 (u - c(x1, x2) - g(x1) - B x2 - f(x2))]``."""
    n = m[N]
    _drift_to(t, pa, m)
    mats, v, ints, w = buffers(pa, m)
    plant_terms(y, pa, m, mats, v, ints, w)
    M, Lf = mats[0], mats[1]
    c2, g, x2, u, f, rhs = v[0], v[2], v[4], v[8], v[9], v[16]
    rigid.cholesky(M, Lf)
    for i in range(n):
        rhs[i] = u[i] - c2[i] - g[i] - plant.viscous(x2[i], _record(pa, m, i)) * x2[i] - f[i]
        out[i] = x2[i]
    rigid.cholesky_solve(Lf, rhs, out[n:2 * n])


@kernel
def _either_field(t, y, pa, m, out):
    """:func:`field` or, for the arm alone (:data:`PLANT_FAMILY`), :func:`plant_field` (a constant choice)."""
    if len(m) == PLANT_FAMILY:
        plant_field(t, y, pa, m, out)
    else:
        field(t, y, pa, m, out)


@jit
def jacobian(t, y, pa, m, out):
    """Central-difference Jacobian of :func:`field` or :func:`plant_field` (by the model's family; relative
    steps of 1e-7, at least 1e-12)."""
    k = y.shape[0]
    yp = y.copy()
    fp = np.empty(k)
    fm = np.empty(k)
    for j in range(k):
        h = 1e-7 * max(abs(y[j]), 1e-5)
        yp[j] = y[j] + h
        _either_field(t, yp, pa, m, fp)
        yp[j] = y[j] - h
        _either_field(t, yp, pa, m, fm)
        yp[j] = y[j]
        for i in range(k):
            out[i, j] = (fp[i] - fm[i]) / (2.0 * h)


@jit
def plant_friction_along(ts, ys, us, pa, m, out, stuck):
    """Per dense row of the arm alone (``ys``: ``[x1, x2]``, at the global times ``ts``) with the torques ``us``
    held there: every joint's friction into ``out`` and 1.0 where the switch model holds it into ``stuck``
    (N x n each); a drifting friction's at each row's time."""
    n = m[N]
    mats, v, ints, w = buffers(pa, m)
    saved = pa[m[UHELD]:m[UHELD] + n].copy()
    origin = pa[m[REC] + T_ORIGIN]
    for r in range(ys.shape[0]):
        _drift_to(ts[r] - origin, pa, m)
        for i in range(n):
            pa[m[UHELD] + i] = us[r, i]
        plant_terms(ys[r], pa, m, mats, v, ints, w)
        for i in range(n):
            out[r, i] = v[9, i]
            stuck[r, i] = ints[0, i]
    for i in range(n):
        pa[m[UHELD] + i] = saved[i]


NTORQUES = 6
"""Per-joint columns of :func:`torques_along`: uc, u, friction, compensation, gravity compensation, stuck."""


@jit
def torques_along(ts, ys, pa, m, out):
    """Per row of ``ys`` (at the global times ``ts``) and joint: ``(uc, u, f, fc, gc, stuck)`` into ``out``
    (N x NTORQUES x n)."""
    n = m[N]
    mats, v, ints, w = buffers(pa, m)
    origin = pa[m[REC] + T_ORIGIN]
    for r in range(ys.shape[0]):
        _drift_to(ts[r] - origin, pa, m)
        terms(ys[r], pa, m, mats, v, ints, w, True)
        for i in range(n):
            out[r, 0, i] = v[7, i]
            out[r, 1, i] = v[8, i]
            out[r, 2, i] = v[9, i]
            out[r, 3, i] = v[10, i]
            out[r, 4, i] = v[12, i]
            out[r, 5, i] = ints[0, i]
