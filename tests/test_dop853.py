"""DOP853 (:mod:`fricobs.integrate.dop853`) against exact solutions and an independent integrator.

Oracles: the plant alone in slip with a held torque and a flat Stribeck curve is linear with a
closed form (x2 relaxes exponentially, x1 its integral); the non-stiff van der Pol oscillator
(eps = 1) against scipy's DOP853 at a tolerance far below the one tested; the dense output on an
output grid against the closed form at the grid times.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from conftest import make_params
from fricobs import params as P
from fricobs.integrate import common as C
from fricobs.integrate import dop853, dopri5
from fricobs.model import kernels, testset

FS, FC, VS, B, BETA = 0.5429, 0.3939, 1e12, 0.0809, 1.0
J = 0.026
U, X0, T = 1.2, np.array([0.0, 0.5]), 3.0


def run(kernel, y0, t_end, p, model, u=0.0, tol=1e-10, dt_out=0.0):
    stats = np.zeros(C.NSTATS, np.int64)
    ts, ys = np.empty(8), np.empty((8, len(y0)))
    ts[0], ys[0] = 0.0, y0
    status, t, y, h, nout, ts, ys, k = kernel(
        np.asarray(y0, float), 0.0, t_end, 0.0, p, model, u, tol, tol, 10**7, dt_out, 0.0,
        None, None, ts, ys, 1, stats, np.zeros(1), 0.0)
    return status, t, y, ts[:nout], ys[:nout], stats


def exact_slip(t):
    """Closed form of J x2' = u - b x2 - Fv (Stribeck term constant to 1e-13 with vs = 1e12)."""
    fv = FC + (FS - FC) * np.exp(-0.5 / VS)
    x2_inf, a = (U - fv) / B, B / J
    x2 = x2_inf + (X0[1] - x2_inf) * np.exp(-a * t)
    x1 = x2_inf * t + (X0[1] - x2_inf) * (1 - np.exp(-a * t)) / a
    return np.column_stack([x1, x2])


def plant_params():
    return P.frozen(make_params("smooth", eps=1.0, positive=(FS, FC, VS, B, BETA)))


@pytest.mark.parametrize("tol", [1e-8, 1e-10, 1e-12])
def test_plant_in_slip_matches_the_closed_form(tol):
    status, t, y, ts, ys, stats = run(dop853.integrate, X0, T, plant_params(), kernels.PLANT_SLIP_POS, u=U, tol=tol)
    assert status == C.DONE and t == T
    # a global error within a small multiple of the tolerance times the state (|x1| ~ 28 here)
    np.testing.assert_allclose(ys, exact_slip(ts), rtol=20 * tol, atol=20 * tol)


@pytest.mark.slow  # long: make test-slow (CI runs it), so that make test stays within 5 minutes
def test_takes_far_fewer_steps_than_dopri5_at_tight_tolerance():
    """The reason it exists: at rtol 1e-12 an 8th-order pair needs several times fewer steps
    than the 5th-order one on a smooth, non-stiff solution (van der Pol, eps = 1)."""
    p = testset.van_der_pol_params(1.0)
    s8 = run(dop853.integrate, [2.0, 0.0], 10.0, p, kernels.VAN_DER_POL, tol=1e-12)[5]
    s5 = run(dopri5.integrate, [2.0, 0.0], 10.0, p, kernels.VAN_DER_POL, tol=1e-12)[5]
    assert s8[C.STEPS] * 3 < s5[C.STEPS]
    assert s8[C.RHS] * 1.5 < s5[C.RHS]


@pytest.mark.parametrize("tol", [1e-7, 1e-10])
def test_van_der_pol_matches_an_independent_integrator(tol):
    p = testset.van_der_pol_params(1.0)
    status, t, y, *_ = run(dop853.integrate, [2.0, 0.0], 10.0, p, kernels.VAN_DER_POL, tol=tol)
    ref = solve_ivp(lambda t, y: [y[1], (1 - y[0] ** 2) * y[1] - y[0]], (0, 10), [2.0, 0.0], method="DOP853",
                    rtol=1e-13, atol=1e-13).y[:, -1]
    assert status == C.DONE
    assert np.max(np.abs(y - ref)) < 100 * tol


def test_error_falls_at_the_order_of_the_method():
    """Halving the steps multiplies the error by about 2^8: measured through the tolerance, the
    error falls by at least (steps ratio)^6 between two tolerances."""
    p = plant_params()
    errs, steps = [], []
    for tol in (1e-6, 1e-10):
        status, t, y, ts, ys, stats = run(dop853.integrate, X0, T, p, kernels.PLANT_SLIP_POS, u=U, tol=tol)
        errs.append(np.max(np.abs(y - exact_slip(np.array([T]))[0])))
        steps.append(stats[C.STEPS])
    assert steps[1] > steps[0]
    assert errs[1] < errs[0] * (steps[0] / steps[1]) ** 6


def test_dense_output_on_a_grid_matches_the_closed_form():
    """Grid rows come from the 7th-order continuous extension (three extra stages on steps that
    hold a grid point); at tol 1e-12 they are as accurate as the step ends."""
    status, t, y, ts, ys, stats = run(dop853.integrate, X0, T, plant_params(), kernels.PLANT_SLIP_POS, u=U,
                                      tol=1e-12, dt_out=0.01)
    assert status == C.DONE
    assert len(ts) == 301 and np.allclose(ts[1:], 0.01 * np.arange(1, 301), rtol=0, atol=1e-12)
    np.testing.assert_allclose(ys, exact_slip(ts), rtol=5e-11, atol=5e-11)
    # the extra stages are counted: at most 12 per attempted step plus 3 per step with output, plus 2 to start
    assert stats[C.RHS] <= 12 * (stats[C.STEPS] + stats[C.REJECTED]) + 3 * stats[C.STEPS] + 2


def test_a_stage_that_overflows_is_rejected_not_taken_as_exact():
    """Figure 5.10's asymmetric friction, r = 1 + 2e-5 from the last cycle of its non-smooth
    branch (the thesis runner's probe): a trial step's stages overflowed, the blended error norm
    became NaN and was read as an exact step, and the run stopped at t = 198.8 s with a non-finite
    state. It now runs to the end, periodic like dopri5."""
    from fricobs import config, experiment

    yaml_text = """
plant: {J: 0.026}
friction:
  model: nonsmooth
  treatment: switch
  eta: 1.0e-9
  positive: {Fs: 0.5735, Fc: 0.3990, vs: 0.0688, b: 0.0828, beta: 1}
  negative: {Fs: 0.5123, Fc: 0.3887, vs: 0.0817, b: 0.0790, beta: 1}
controller: {n1: 0.4, n2: 0.02}
observer: {L: 73.5}
compensation: {r: 1.00002}
simulation: {t_end: 300, x0: [0.1640165828739714, 0.0, -0.0009801259263602317], rtol: 1.0e-10, atol: 1.0e-12}
"""
    runs = {m: experiment.run(config.loads(yaml_text, "f510.yaml", [f"simulation.method={m}"]), tail=100.0,
                              detail=False) for m in ("dop853", "dopri5")}
    assert runs["dop853"].trajectory.t[-1] == 300.0
    assert runs["dop853"].steady.classification == runs["dopri5"].steady.classification == "periodic"
    assert runs["dop853"].steady.period == pytest.approx(runs["dopri5"].steady.period, rel=1e-6)
