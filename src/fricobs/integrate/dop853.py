"""Explicit Dormand-Prince 8(5,3) (DOP853) with its 7th-order dense output, for tight tolerances.

The 12-stage pair of Prince & Dormand (1981) as Hairer and Wanner's code
``dop853`` uses it (*Solving ODEs I*, section II.10): an 8th-order solution,
the error estimate that blends the 5th- and 3rd-order embedded solutions
(``err5^2 / sqrt(err5^2 + 0.01 err3^2)``, robust where the 5th-order
estimate alone is accidentally small), and a 7th-order continuous extension
that costs three more stages, evaluated only on steps that hold an output
grid point or an event. At rtol about 1e-12 it takes several times fewer
steps than :mod:`.dopri5` where the step size is set by accuracy (not by
stiffness), for about twice the right-hand sides per step.

Same contract as :func:`fricobs.integrate.dopri5.integrate` (output, events,
status codes, the step size a continued run should start with).
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numba import types

from .._jit import jit, kernel
from ..model import composed, specialised
from ..model.kernels import error_weights, rhs
from ..model.specialised import record_array, stage_rhs
from ..params import NPAR
from . import common as C
from .dopri5 import initial_step
from .events import after_step, count


def _fill(a, row, entries):
    for col, value in entries.items():
        a[row, col] = value


# nodes c_i and the extended tableau: stages 0..11 the method, 12 the FSAL stage f(t+h, y_new)
# (row 12 of A holds the weights b), 13..15 the extra stages of the dense output
NODES = np.array([
    0.0, 0.05260015195876773, 0.0789002279381516, 0.1183503419072274, 0.2816496580927726, 0.3333333333333333, 0.25,
    0.3076923076923077, 0.6512820512820513, 0.6, 0.8571428571428571, 1.0, 1.0, 0.1, 0.2, 0.7777777777777778,
])
A = np.zeros((16, 16))
_fill(A, 1, {0: 0.05260015195876773})
_fill(A, 2, {0: 0.0197250569845379, 1: 0.0591751709536137})
_fill(A, 3, {0: 0.02958758547680685, 2: 0.08876275643042054})
_fill(A, 4, {0: 0.2413651341592667, 2: -0.8845494793282861, 3: 0.924834003261792})
_fill(A, 5, {0: 0.037037037037037035, 3: 0.17082860872947386, 4: 0.12546768756682242})
_fill(A, 6, {0: 0.037109375, 3: 0.17025221101954405, 4: 0.06021653898045596, 5: -0.017578125})
_fill(A, 7, {
    0: 0.03709200011850479, 3: 0.17038392571223998, 4: 0.10726203044637328, 5: -0.015319437748624402,
    6: 0.008273789163814023,
})
_fill(A, 8, {
    0: 0.6241109587160757, 3: -3.3608926294469414, 4: -0.868219346841726, 5: 27.59209969944671,
    6: 20.154067550477894, 7: -43.48988418106996,
})
_fill(A, 9, {
    0: 0.47766253643826434, 3: -2.4881146199716677, 4: -0.590290826836843, 5: 21.230051448181193,
    6: 15.279233632882423, 7: -33.28821096898486, 8: -0.020331201708508627,
})
_fill(A, 10, {
    0: -0.9371424300859873, 3: 5.186372428844064, 4: 1.0914373489967295, 5: -8.149787010746927,
    6: -18.52006565999696, 7: 22.739487099350505, 8: 2.4936055526796523, 9: -3.0467644718982196,
})
_fill(A, 11, {
    0: 2.273310147516538, 3: -10.53449546673725, 4: -2.0008720582248625, 5: -17.9589318631188, 6: 27.94888452941996,
    7: -2.8589982771350235, 8: -8.87285693353063, 9: 12.360567175794303, 10: 0.6433927460157636,
})
_fill(A, 12, {
    0: 0.054293734116568765, 5: 4.450312892752409, 6: 1.8915178993145003, 7: -5.801203960010585,
    8: 0.3111643669578199, 9: -0.1521609496625161, 10: 0.20136540080403034, 11: 0.04471061572777259,
})
_fill(A, 13, {
    0: 0.056167502283047954, 6: 0.25350021021662483, 7: -0.2462390374708025, 8: -0.12419142326381637,
    9: 0.15329179827876568, 10: 0.00820105229563469, 11: 0.007567897660545699, 12: -0.008298,
})
_fill(A, 14, {
    0: 0.03183464816350214, 5: 0.028300909672366776, 6: 0.053541988307438566, 7: -0.05492374857139099,
    10: -0.00010834732869724932, 11: 0.0003825710908356584, 12: -0.00034046500868740456, 13: 0.1413124436746325,
})
_fill(A, 15, {
    0: -0.42889630158379194, 5: -4.697621415361164, 6: 7.683421196062599, 7: 4.06898981839711,
    8: 0.3567271874552811, 12: -0.0013990241651590145, 13: 2.9475147891527724, 14: -9.15095847217987,
})
E3 = np.array([
    -0.18980075407240762, 0.0, 0.0, 0.0, 0.0, 4.450312892752409, 1.8915178993145003, -5.801203960010585,
    -0.4226823213237919, -0.1521609496625161, 0.20136540080403034, 0.02265179219836082, 0.0,
])
E5 = np.array([
    0.01312004499419488, 0.0, 0.0, 0.0, 0.0, -1.2251564463762044, -0.4957589496572502, 1.6643771824549864,
    -0.35032884874997366, 0.3341791187130175, 0.08192320648511571, -0.022355307863886294, 0.0,
])
D = np.zeros((4, 16))
_fill(D, 0, {
    0: -8.428938276109013, 5: 0.5667149535193777, 6: -3.0689499459498917, 7: 2.38466765651207, 8: 2.117034582445028,
    9: -0.871391583777973, 10: 2.2404374302607883, 11: 0.6315787787694688, 12: -0.08899033645133331,
    13: 18.148505520854727, 14: -9.194632392478356, 15: -4.436036387594894,
})
_fill(D, 1, {
    0: 10.427508642579134, 5: 242.28349177525817, 6: 165.20045171727028, 7: -374.5467547226902,
    8: -22.113666853125306, 9: 7.733432668472264, 10: -30.674084731089398, 11: -9.332130526430229,
    12: 15.697238121770845, 13: -31.139403219565178, 14: -9.35292435884448, 15: 35.81684148639408,
})
_fill(D, 2, {
    0: 19.985053242002433, 5: -387.0373087493518, 6: -189.17813819516758, 7: 527.8081592054236,
    8: -11.57390253995963, 9: 6.8812326946963, 10: -1.0006050966910838, 11: 0.7777137798053443,
    12: -2.778205752353508, 13: -60.19669523126412, 14: 84.32040550667716, 15: 11.99229113618279,
})
_fill(D, 3, {
    0: -25.69393346270375, 5: -154.18974869023643, 6: -231.5293791760455, 7: 357.6391179106141,
    8: 93.40532418362432, 9: -37.45832313645163, 10: 104.0996495089623, 11: 29.8402934266605,
    12: -43.53345659001114, 13: 96.32455395918828, 14: -39.17726167561544, 15: -149.72683625798564,
})
B = A[12, :12].copy()
# stage s combines stage 0 and stages FIRST[s] .. s - 1 (the coefficients between are zero)
FIRST = np.array([0, 1, 1, 2, 2, 3, 3, 3, 3, 3, 3, 3, 5, 6, 5, 5])
assert all(not A[s, 1:FIRST[s]].any() for s in range(1, 16))
assert not (B[1:5].any() or E5[1:5].any() or E3[1:5].any() or E5[12] or E3[12] or D[:, 1:5].any())
# step-size factor limits of Hairer's dop853 (fac1 = 0.333, fac2 = 6, safe = 0.9): an 8th-order
# error estimate grows fast, so a step is allowed to grow less per step than in dopri5
SAFETY, FAC_MIN, FAC_MAX = 0.9, 1.0 / 3.0, 6.0
N_STAGES = 12
ORDER = 7  # of the error estimate, for the step-size exponent
DEGREE = 7  # of the dense output polynomial


@kernel
def _stage_point(s, h, y, K, yt):
    """``yt = y + h sum_j a_sj K[j]``, the point of stage ``s``."""
    n = y.shape[0]
    first = FIRST[s]
    for i in range(n):
        acc = A[s, 0] * K[0, i]
        for j in range(first, s):
            acc += A[s, j] * K[j, i]
        yt[i] = y[i] + h * acc


@kernel
def _stage(s, t, h, y, K, yt, p, p_array, model, u):
    """``K[s] = f(t + c_s h, y + h sum_j a_sj K[j])`` (``p_array``: the record as an array, for the
    specialised field of a composed loop, :mod:`fricobs.model.specialised`)."""
    _stage_point(s, h, y, K, yt)
    stage_rhs(t + NODES[s] * h, yt, p, p_array, model, u, K[s])


_STAGES_SIGNATURE = types.void(types.float64, types.float64, *(types.CPointer(types.float64),) * 4)
_STAGE_LOOPS: dict[tuple, object] = {}  # composition -> its compiled stage loop (kept alive: its address)


def specialise(m: tuple) -> tuple:
    """A composed model ``m`` with its :data:`~fricobs.model.composed.STAGES` entry set to the address of
    this method's stage loop compiled for its composition (:mod:`fricobs.model.specialised`): stages 1..12
    of a step in one native call, the field inlined with its composition a constant. Other models as they
    are."""
    return specialised.with_compiled(m, composed.STAGES, _STAGE_LOOPS, _stage_loop)


def _stage_loop(m: tuple):
    """The C callback ``(t, h, y*, K*, yt*, p*)`` computing stages 1..12 of a step of the composed model
    ``m``. Stage 12 is ``f(t + h, y_new)``: row 12 of ``A`` holds the weights ``b``, so its point, left in
    ``yt``, is the new solution, summed term by term as :func:`integrate_in` sums it."""
    n = m[composed.N]
    rows = A.shape[0]

    def stages_of_composition(t, h, y_ptr, k_ptr, yt_ptr, p_ptr):
        y = numba.carray(y_ptr, (n,))
        K = numba.carray(k_ptr, (rows, n))
        yt = numba.carray(yt_ptr, (n,))
        p = numba.carray(p_ptr, (NPAR,))
        for s in range(1, N_STAGES + 1):
            _stage_point(s, h, y, K, yt)
            composed.field(t + NODES[s] * h, yt, p, m, K[s])

    return specialised.compile_callback(stages_of_composition, _STAGES_SIGNATURE)


@jit
def _dense(t, h, y, y_new, K, yt, p, p_array, model, u, coef):
    """Monomial coefficients (``coef[k]`` of ``theta^k``) of the 7th-order dense output.

    Hairer's form ``y + theta (F0 + (1-theta) (F1 + theta (F2 + (1-theta) (F3 + theta (F4 +
    (1-theta) (F5 + theta F6))))))`` is expanded from the inside, so that the shared event
    location and grid output (:func:`fricobs.integrate.events.after_step`) evaluate it by Horner.
    Compiled on its own (called from two places, on the few steps that need it).
    """
    for s in range(13, 16):
        _stage(s, t, h, y, K, yt, p, p_array, model, u)
    n = y.shape[0]
    F = np.empty(7)
    for i in range(n):
        dy = y_new[i] - y[i]
        F[0] = dy
        F[1] = h * K[0, i] - dy
        F[2] = 2.0 * dy - h * (K[0, i] + K[12, i])
        for r in range(4):
            acc = D[r, 0] * K[0, i]
            for j in range(5, 16):  # columns 1-4 of D are zero
                acc += D[r, j] * K[j, i]
            F[3 + r] = h * acc
        # P(theta), built from the innermost factor out; P <- theta P or (1 - theta) P, then + F_k
        for k in range(DEGREE + 1):
            coef[k, i] = 0.0
        coef[0, i] = F[6]
        deg = 0
        for k in range(5, -2, -1):
            by_theta = (5 - k) % 2 == 0  # theta, (1 - theta), theta, ... from the inside out
            for m in range(deg + 1, 0, -1):  # shift: theta P
                coef[m, i] = coef[m - 1, i] if by_theta else coef[m, i] - coef[m - 1, i]
            coef[0, i] = 0.0 if by_theta else coef[0, i]
            deg += 1
            coef[0, i] += F[k] if k >= 0 else y[i]
    return 3


@jit
def integrate_in(y0, t0, t1, h, p, model, u, rtol, atol, max_steps, dt_out, t_grid0,
                 ev_kinds, ev_signs, ts, ys, nout, stats, prog, t_offset):
    """Integrate from ``(t0, y0)`` to ``t1`` or to the first event (Dormand-Prince 8(5,3); the contract of
    :mod:`fricobs.integrate`)."""
    n = y0.shape[0]
    y = y0.copy()
    K = np.empty((16, n))
    yt, y_new, scale, ybuf = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    coef = np.zeros((DEGREE + 1, n))
    nev = count(ev_kinds)
    g_new = np.empty(max(nev, 1))
    p_array = record_array(p)
    t = t0
    rhs(t, y, p, model, u, K[0])
    stats[C.RHS] += 1
    span = t1 - t0
    if h <= 0.0:
        h = initial_step(t, y, K[0], p, model, u, rtol, atol, ORDER, span, stats)
    h = min(h, span)
    facmax = FAC_MAX
    steps = 0
    while True:
        h_wanted = h
        status, h, last = C.step_guard(steps, max_steps, t, h, t1)
        if status != C.RUNNING:
            return status, t, y, h, nout, ts, ys, -1
        stage_loop = specialised.address(model, composed.STAGES)
        if stage_loop != 0:  # a composed loop's stages compiled for its composition (:func:`specialise`)
            specialised.call(stage_loop, (t, h, y, K, yt, p_array))
            for i in range(n):
                y_new[i] = yt[i]
        else:
            for s in range(1, N_STAGES):
                _stage(s, t, h, y, K, yt, p, p_array, model, u)
            for i in range(n):
                acc = B[0] * K[0, i]
                for j in range(5, N_STAGES):  # b_1 .. b_4 are zero
                    acc += B[j] * K[j, i]
                y_new[i] = y[i] + h * acc
            stage_rhs(t + h, y_new, p, p_array, model, u, K[12])
        stats[C.RHS] += N_STAGES
        steps += 1
        error_weights(y, y_new, rtol, atol, scale, model, p)
        e5 = 0.0
        e3 = 0.0
        for i in range(n):
            a5 = E5[0] * K[0, i]
            a3 = E3[0] * K[0, i]
            for j in range(5, 12):  # the other weights of both estimates are zero
                a5 += E5[j] * K[j, i]
                a3 += E3[j] * K[j, i]
            e5 += (a5 / scale[i]) ** 2
            e3 += (a3 / scale[i]) ** 2
        den = e5 + 0.01 * e3
        if den > 0.0:
            en = abs(h) * e5 / math.sqrt(den * n)
        else:  # 0: an exact step; NaN (a stage overflowed): rejected below, not taken as exact
            en = 0.0 if den == 0.0 else np.nan
        accepted, h_next = C.control_step(en, h, y_new, 1.0 / (ORDER + 1), SAFETY, FAC_MIN, facmax)
        if not accepted:
            stats[C.REJECTED] += 1
            h = h_next
            facmax = 1.0
            continue
        stats[C.STEPS] += 1
        t_new = t1 if last else t + h
        # the dense output only where it is used: events, or a grid point inside this step (without
        # either, ev_kinds and dt_out are None and both calls are pruned: _dense is not compiled)
        if ev_kinds is not None and nev > 0:
            stats[C.RHS] += _dense(t, h, y, y_new, K, yt, p, p_array, model, u, coef)
        elif dt_out is not None and dt_out > 0.0:
            tg = t_grid0 + (np.floor((t - t_grid0) / dt_out) + 1.0) * dt_out
            if t < tg <= t_new:
                stats[C.RHS] += _dense(t, h, y, y_new, K, yt, p, p_array, model, u, coef)
        k_ev, t_stop, ts, ys, nout = after_step(t, h, t_new, coef, y_new, p, model, ev_kinds, ev_signs, g_new,
                                                ybuf, dt_out, t_grid0, ts, ys, nout)
        if k_ev >= 0:
            stats[C.EVENTS] += 1
            return C.EVENT, t_stop, ybuf.copy(), h, nout, ts, ys, k_ev
        for i in range(n):
            y[i] = y_new[i]
            K[0, i] = K[12, i]
        t = t_new
        prog[0] = t_offset + t
        if not C.all_finite(y):
            return C.NOT_FINITE, t, y, h, nout, ts, ys, -1
        if last:
            return C.DONE, t, y, max(h, h_wanted), nout, ts, ys, -1
        h = h_next
        facmax = FAC_MAX


integrate = C.python_entry(integrate_in)
