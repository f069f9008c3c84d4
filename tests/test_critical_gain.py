"""L_c (3.13) against the thesis's values and against numerical maxima."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from conftest import ASYM_YAML, FIG413_YAML, make_params
from fricobs import config
from fricobs.analysis import critical_gain as cg

SYM = FIG413_YAML
ASYM = ASYM_YAML

def test_thesis_average_parameters():
    res = cg.critical_gain(config.loads(SYM))
    assert round(res.L_c, 2) == 72.99  # thesis prints L_c = 73
    assert res.L_c_positive == res.L_c_negative == res.L_c
    assert res.eta_beta == 1.0
    assert res.margin == pytest.approx(74 - 72.99429, abs=1e-4)
    assert res.observer_error_stable


def test_thesis_asymmetric_parameters_with_mean_observer_b():
    res = cg.critical_gain(config.loads(ASYM))
    assert res.b_obs == pytest.approx(0.0809, abs=1e-15)
    assert round(res.L_c_positive, 2) == 94.44  # thesis: 94.4
    assert round(res.L_c_negative, 2) == 55.08  # thesis: 55.07 (truncated)
    assert res.L_c == res.L_c_positive
    assert res.margin == pytest.approx(95 - res.L_c)
    assert res.observer_error_stable
    res = cg.critical_gain(config.loads(ASYM, overrides=["observer.L=90"]))
    assert not res.observer_error_stable


@settings(max_examples=60)
@given(beta=st.floats(1.0, 8.0))
def test_eta_beta_closed_form_equals_numerical_maximum(beta):
    assert cg.eta_beta(beta) == pytest.approx(cg.eta_beta_numeric(beta), rel=1e-9)


@pytest.mark.parametrize("beta", [1.0, 1.25, 1.5, 2.0, 3.0])
def test_eta_beta_bounds_the_stribeck_slope_on_a_dense_grid(beta):
    """-min g'(v) sgn(v) vs/dF over a dense grid equals eta_beta (A.4, corrected)."""
    v = np.geomspace(1e-9, 1.0, 200001)
    vs, dF = 0.0753, 0.149
    s = v / vs
    slope = -beta / vs * s ** (beta - 1) * dF * np.exp(-(s**beta))
    assert -slope.min() * vs / dF == pytest.approx(cg.eta_beta(beta), rel=1e-6)


def test_printed_formula_is_garbled_for_beta_above_one():
    """The printed (3.13) gives a different value than the true maximum (documented)."""
    beta = 2.0
    printed = (beta - 1) * math.exp(-(beta - 1) / beta) / beta ** ((beta - 1) / beta)
    assert abs(printed - cg.eta_beta(beta)) > 0.1


@pytest.mark.parametrize("eps", [1e3, 1e4, 1e6])
def test_smooth_exact_bound_against_dense_grid(eps):
    """Exact bound from inf f'(v): independent vectorised formula on a dense grid."""
    text = SYM.replace("nonsmooth, treatment: switch, eta: 1.0e-9", f"smooth, eps: {eps}")
    res = cg.critical_gain(config.loads(text))
    v = np.geomspace(1e-4 / eps, 1.0, 400001)
    Fs, Fc, vs, b, J = 0.5429, 0.3939, 0.0753, 0.0809, 0.026
    g = Fc + (Fs - Fc) * np.exp(-v / vs)
    dg = -(Fs - Fc) / vs * np.exp(-v / vs)
    fprime = 2 / np.pi * (dg * np.arctan(eps * v) + eps * g / (1 + (eps * v) ** 2))
    grid_bound = (-fprime.min() - b) / J
    assert res.L_c_exact == pytest.approx(grid_bound, abs=1e-3)
    assert res.L_c_exact < res.L_c  # the closed form is only sufficient


def test_smooth_exact_bound_near_thesis_graphical_value():
    """Thesis fig. 3.2 (eps = 1e6): 'asymptotically stable for approximately L > 68.9'."""
    text = SYM.replace("nonsmooth, treatment: switch, eta: 1.0e-9", "smooth, eps: 1.0e6")
    res = cg.critical_gain(config.loads(text))
    assert 68.0 < res.L_c_exact < 69.0


def test_smooth_slope_infimum_is_above_stribeck_bound():
    p = make_params("smooth", eps=1e4)
    inf, v = cg.smooth_slope_infimum(p, True)
    assert inf > -(0.5429 - 0.3939) / 0.0753
    assert v > 0
