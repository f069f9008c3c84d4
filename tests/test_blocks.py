"""The model layer's blocks and the generic kernel contract.

* the integrators run a model from outside the thesis: the stiff van der Pol
  problem of the Test Set for IVP Solvers, against its published reference;
* the plant alone, stepped with a held torque, against closed forms;
* the closed loop agrees with the composition of its blocks.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from conftest import make_params
from fricobs import params as P
from fricobs.integrate import common as C
from fricobs.integrate import dopri5, radau5
from fricobs.model import controller, kernels, loop, observer, plant, testset

# Test Set for IVP Solvers (Bari), problem VDPOL: reference at t = 2 computed with RADAU in
# quadruple precision (uround 1e-19, rtol = atol = 1.1e-18)
VDP_REFERENCE = np.array([0.1706167732170483e01, -0.8928097010247975e00])


def run_kernel(kernel, y0, t_end, p, model, u=0.0, rtol=1e-10, atol=1e-10, max_steps=10**6):
    stats = np.zeros(C.NSTATS, np.int64)
    n = len(y0)
    ts, ys = np.empty(8), np.empty((8, n))
    ts[0], ys[0] = 0.0, y0
    # no events (None), every step as output (0.0): the specialisation the sampled loop compiles
    out = kernel(np.asarray(y0, float), 0.0, t_end, 0.0, p, model, u, rtol, atol, max_steps,
                 0.0, 0.0, None, None, ts, ys, 1, stats, np.zeros(1), 0.0)
    status, t, y, h, nout, ts, ys, k = out
    return status, t, y, ts[:nout], ys[:nout], stats


@pytest.mark.parametrize("tol", [1e-6, 1e-8, 1e-10])
def test_radau5_runs_van_der_pol_of_the_ivp_test_set(tol):
    status, t, y, ts, ys, stats = run_kernel(radau5.integrate, [2.0, 0.0], 2.0, testset.van_der_pol_params(1e-6),
                                             kernels.VAN_DER_POL, rtol=tol, atol=tol)
    assert status == C.DONE and t == 2.0
    # "mixed error significant digits" of the test set: -log10(|err| / (atol/rtol + |ref|))
    err = np.max(np.abs(y - VDP_REFERENCE) / (1.0 + np.abs(VDP_REFERENCE)))
    # an L-stable order-5 method with step control at tolerance tol: error of the order of tol
    # (Hairer's RADAU5 reaches 10 digits at rtol = 1e-10); allow a factor 100 for error growth
    assert err < 100 * tol, err
    # stiff (Jacobian eigenvalues near -1e6 on the slow manifold): an explicit method's stability
    # bound alone needs about 1e6 steps; measured here 300 (tol 1e-6) to 9000 (tol 1e-10)
    assert stats[C.STEPS] < 20000


def test_radau5_van_der_pol_converges_at_the_method_order():
    errs = []
    for tol in (1e-6, 1e-9):
        y = run_kernel(radau5.integrate, [2.0, 0.0], 2.0, testset.van_der_pol_params(1e-6), kernels.VAN_DER_POL,
                       rtol=tol, atol=tol)[2]
        errs.append(np.max(np.abs(y - VDP_REFERENCE)))
    assert errs[1] < errs[0] / 100  # tighter tolerances, smaller error: the run is not frozen by chance


def test_van_der_pol_jacobian_matches_finite_differences():
    p = testset.van_der_pol_params(1e-3)
    y = np.array([1.3, -0.4])
    J = np.empty((2, 2))
    kernels.jacobian(0.0, y, p, kernels.VAN_DER_POL, 0.0, J)
    f0 = np.empty(2)
    for j in range(2):
        h = 1e-7
        yp, ym = y.copy(), y.copy()
        yp[j] += h
        ym[j] -= h
        fp, fm = np.empty(2), np.empty(2)
        kernels.rhs(0.0, yp, p, kernels.VAN_DER_POL, 0.0, fp)
        kernels.rhs(0.0, ym, p, kernels.VAN_DER_POL, 0.0, fm)
        np.testing.assert_allclose(J[:, j], (fp - fm) / (2 * h), rtol=1e-6)
    kernels.rhs(0.0, y, p, kernels.VAN_DER_POL, 0.0, f0)
    assert f0[0] == y[1]


# ------------------------------------------------------------ the plant alone, u held

def test_plant_alone_with_held_torque_matches_the_closed_form_in_slip():
    """Slip on the positive side with beta = 1: J x2' = u - b x2 - (Fc + dF exp(-x2/vs)).

    Take vs huge (the Stribeck term is then a constant Fs up to 1e-12): a linear ODE with
    x2(t) = x2_inf + (x2_0 - x2_inf) exp(-b t / J), x2_inf = (u - Fs) / b.
    """
    Fs, Fc, vs, b, beta = 0.5429, 0.3939, 1e12, 0.0809, 1.0
    p = P.frozen(make_params("smooth", eps=1.0, positive=(Fs, Fc, vs, b, beta)))
    u, x0 = 1.2, np.array([0.0, 0.5])
    T = 3.0
    status, t, y, *_ = run_kernel(dopri5.integrate, x0, T, p, kernels.PLANT_SLIP_POS, u=u, rtol=1e-12, atol=1e-12)
    assert status == C.DONE
    J = 0.026
    Fv = Fc + (Fs - Fc) * np.exp(-0.5 / vs)  # constant to 1e-13 over the run
    x2_inf = (u - Fv) / b
    a = b / J
    x2 = x2_inf + (x0[1] - x2_inf) * np.exp(-a * T)
    x1 = x2_inf * T + (x0[1] - x2_inf) * (1 - np.exp(-a * T)) / a
    np.testing.assert_allclose(y, [x1, x2], rtol=1e-9)


@pytest.mark.parametrize("kernel", [dopri5.integrate, radau5.integrate], ids=["dopri5", "radau5"])
def test_switch_plant_stays_stuck_under_a_held_torque_below_the_static_level(kernel):
    p = P.frozen(make_params("switch", eta=1e-6))
    u = 0.9 * 0.5429
    status, t, y, ts, ys, _ = run_kernel(kernel, [0.3, 0.0], 5.0, p, kernels.plant_model(P.SWITCH), u=u, rtol=1e-10,
                                         atol=1e-12)
    assert status == C.DONE
    assert np.all(ys[:, 0] == 0.3) and np.all(ys[:, 1] == 0.0)  # exactly at rest: friction balances u
    assert plant.stuck(u, p) and not plant.stuck(1.1 * 0.5429, p)


def test_switch_plant_breaks_away_above_the_static_level():
    p = P.frozen(make_params("switch", eta=1e-6))
    status, t, y, *_ = run_kernel(dopri5.integrate, [0.0, 0.0], 1.0, p, kernels.plant_model(P.SWITCH), u=0.6,
                                  rtol=1e-10, atol=1e-12)
    assert status == C.DONE and y[1] > 0.1


def test_plant_jacobian_matches_finite_differences():
    p = P.frozen(make_params("smooth", eps=1e3))
    for model in (kernels.plant_model(P.SMOOTH), kernels.PLANT_SLIP_POS, kernels.PLANT_SLIP_NEG):
        x = np.array([0.2, 0.013 if model != kernels.PLANT_SLIP_NEG else -0.013])
        Jm = np.empty((2, 2))
        kernels.jacobian(0.0, x, p, model, 0.3, Jm)
        h = 1e-9
        fp, fm = np.empty(2), np.empty(2)
        kernels.rhs(0.0, x + [0, h], p, model, 0.3, fp)
        kernels.rhs(0.0, x - [0, h], p, model, 0.3, fm)
        np.testing.assert_allclose(Jm[:, 1], (fp - fm) / (2 * h), rtol=1e-5)


# ----------------------------------------------- the loop is the composition of its blocks

@given(x1=st.floats(-1, 1), x2=st.floats(-0.5, 0.5), xh=st.floats(-0.5, 0.5), r=st.floats(0.0, 1.2),
       model=st.sampled_from(["smooth", "switch"]))
def test_loop_in_estimate_coordinates_is_plant_plus_controller_plus_observer(x1, x2, xh, r, model):
    p = P.frozen(make_params(model, r=r, eps=1e3, eta=1e-6))
    y = np.array([x1, x2, xh])
    f_loop = np.empty(3)
    loop.rhs(y, p, loop.ESTIMATE, 0, f_loop)
    uc, fc, u = controller.torque(x1, xh, p)
    f_plant = np.empty(2)
    plant.field(0.0, y[:2], p, u, p[P.MODEL], f_plant)
    assert f_loop[0] == f_plant[0]
    # the loop forms u - f as uc + (r fc - f): equal up to rounding of the torques
    scale = (abs(u) + abs(fc) + 0.6 + 0.1 * abs(x2)) / 0.026
    assert abs(f_loop[1] - f_plant[1]) <= 4e-16 * scale
    assert f_loop[2] == observer.rate(x1, x2, xh, p)


def test_models_are_distinct_and_decode():
    coordinates = (loop.ERROR, loop.ESTIMATE, loop.LOGERR)
    models = [kernels.loop_model(c, law) for c in coordinates for law in (P.SMOOTH, P.SWITCH)]
    models += [kernels.loop_model(c, P.EVENT, m) for c in coordinates for m in range(1, 5)]
    models += [kernels.plant_model(P.SMOOTH), kernels.plant_model(P.SWITCH), kernels.PLANT_SLIP_POS,
               kernels.PLANT_SLIP_NEG, kernels.VAN_DER_POL]
    assert len(set(models)) == len(models)
    for model in models:  # the family is the length (what the compiled dispatch reads) and entry 0
        assert kernels.family(model) == model[0] and model[0] in kernels.FAMILY_NAMES
        assert kernels.NSTATES[kernels.family(model)] == (3 if kernels.family(model) <= kernels.LOOP_SLIP else 2)
    for c in coordinates:
        assert kernels.coords_of(kernels.loop_model(c, P.EVENT, 3)) == c
        assert kernels.coords_of(kernels.loop_model(c, P.SWITCH)) == c
    assert kernels.coords_of(kernels.plant_model(P.SWITCH)) == -1
    # the tuples built in compiled code are the ones built here
    assert kernels.slip_loop_model(loop.ERROR, 3) == kernels.loop_model(loop.ERROR, P.EVENT, 3)
    assert kernels.plant_slip_model(-1) == kernels.PLANT_SLIP_NEG
    with pytest.raises(ValueError):
        kernels.loop_model(loop.ERROR, P.EVENT)  # the event treatment integrates slip phases only
    with pytest.raises(ValueError):
        kernels.plant_model(P.EVENT)


def test_kernels_need_no_blas_and_scipy_linalg_still_imports():
    """fricobs._jit runs numba's BLAS probe with SciPy's BLAS hidden (0.24 s of every warm command):
    a simulation and a monodromy matrix (the kernels' linear algebra) run without it, and
    scipy.linalg imports normally afterwards."""
    import subprocess
    import sys

    code = (
        "import sys\n"
        "from fricobs import config, engine\n"
        "engine.simulate(config.load(None, []))\n"
        "assert 'scipy.linalg.cython_blas' not in sys.modules, 'BLAS imported'\n"
        "import scipy.linalg\n"
        "assert abs(scipy.linalg.det([[2.0, 0.0], [0.0, 3.0]]) - 6.0) < 1e-12\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr[-2000:]
