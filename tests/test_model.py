"""Oracle tests of the friction models and closed-loop vector fields."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from conftest import AVERAGE, NEGATIVE, POSITIVE, make_params
from fricobs import params as P
from fricobs.model import friction as fr
from fricobs.model import loop as system

velocities = st.floats(-2.0, 2.0, allow_nan=False).filter(lambda v: abs(v) > 1e-12)


# ----------------------------------------------------------------- Stribeck


@given(v=velocities, beta=st.floats(1.0, 4.0))
def test_stribeck_slope_matches_finite_difference(v, beta):
    p = make_params(positive=AVERAGE[:4] + (beta,))
    off = fr.side(v)
    h = 1e-6 * abs(v)
    fd = (fr.stribeck(v + h, p, off) - fr.stribeck(v - h, p, off)) / (2 * h)
    # truncation O((h/scale)^2) relative, scale >= vs/(beta s^(beta-1)); rounding ~ 1e-16 g / h
    assert fr.stribeck_slope(v, p, off) == pytest.approx(fd, rel=1e-6, abs=2e-15 / h)


def test_stribeck_endpoints():
    p = make_params()
    assert fr.stribeck(0.0, p, P.POS) == pytest.approx(0.5429, abs=1e-15)
    assert fr.stribeck(10.0, p, P.POS) == pytest.approx(0.3939, abs=1e-12)
    # (A.1) at v -> 0+ for beta = 1 is -(Fs - Fc)/vs
    assert fr.stribeck_slope(1e-14, p, P.POS) == pytest.approx(-(0.5429 - 0.3939) / 0.0753, rel=1e-9)


@given(v=velocities)
def test_asymmetric_sides_use_their_own_parameters(v):
    p = make_params(asymmetric=True)
    Fs, Fc, vs, _, _ = POSITIVE if v > 0 else NEGATIVE
    expected = Fc + (Fs - Fc) * math.exp(-abs(v) / vs)
    assert fr.slip(v, p) == pytest.approx(math.copysign(expected, v), rel=1e-14)


# --------------------------------------------------------------- passivity


@given(v=st.floats(-5, 5, allow_nan=False), u=st.floats(-2, 2, allow_nan=False),
       eps=st.floats(1.0, 1e7), asym=st.booleans())
def test_passivity(v, u, eps, asym):
    """v f(v) >= 0 for every friction model (section 4.5)."""
    p = make_params(eps=eps, eta=1e-9, asymmetric=asym)
    assert v * fr.smooth(v, p) >= 0.0
    assert v * fr.nonsmooth(u, v, p) >= 0.0
    if abs(v) > 1e-9:  # inside its band the switch model balances u, whatever the sign of v
        assert v * fr.switch(u, v, p) >= 0.0
    assert abs(fr.nonsmooth(u, 0.0, p)) <= max(POSITIVE[0], NEGATIVE[0])


def test_nonsmooth_stick_and_compensation_rule():
    p = make_params()
    assert fr.nonsmooth(0.3, 0.0, p) == 0.3  # stick: equal to the external torque
    assert fr.nonsmooth(0.9, 0.0, p) == 0.5429  # saturated at Fs
    assert fr.compensation(-0.01, 0.0, p) == -0.5429  # (4.2): Fs sgn(uc)
    assert fr.switch(0.2, 5e-10, p) == 0.2  # (4.50) inside the band, |u| <= Fs
    assert fr.switch(-0.9, 5e-10, p) == -0.5429  # transition
    assert fr.switch_compensation(0.1, -5e-10, p) == 0.5429  # (4.52)


def test_switch_stick_uses_absolute_value():
    """(4.50) prints u <= Fs; a large negative u must not count as stick."""
    p = make_params()
    assert fr.switch(-5.0, 0.0, p) == -0.5429


# ------------------------------------------------------------- mean slope


@settings(max_examples=300)
@given(c=velocities, rel=st.floats(-0.9, 0.9), eps=st.sampled_from([1e2, 1e3, 1e4, 1e6]),
       beta=st.sampled_from([1.0, 1.5, 2.0]))
def test_mean_slope_matches_direct_difference_for_moderate_e(c, rel, eps, beta):
    p = make_params(eps=eps, positive=AVERAGE[:4] + (beta,))
    e = rel * c
    if abs(e) < 1e-3 * abs(c) or abs(e) < 1e-9:
        return
    direct = (fr.smooth(c, p) - fr.smooth(c - e, p)) / e
    scale = max(abs(direct), abs(fr.smooth(c, p) / e))
    assert fr.smooth_mean_slope(c, e, p) == pytest.approx(direct, abs=1e-12 * scale)


@given(c=velocities, beta=st.sampled_from([1.0, 1.7]), exponent=st.integers(20, 300))
def test_mean_slope_tends_to_derivative(c, beta, exponent):
    p = make_params(eps=1e4, positive=AVERAGE[:4] + (beta,))
    e = 10.0**-exponent
    assert fr.smooth_mean_slope(c, e, p) == pytest.approx(fr.smooth_slope(c, p), rel=1e-10, abs=1e-12)
    assert fr.smooth_mean_slope(c, 0.0, p) == fr.smooth_slope(c, p)


def test_mean_slope_in_the_atan_layer():
    """Where the layer dominates, compare with the exact atan difference identity."""
    p = make_params(eps=1e6)
    c, e = 3e-7, 1e-9
    g = fr.stribeck(c, p, P.POS)
    # independent: f(c) - f(c-e) by series in e to third order
    h = 1e-12
    d1 = fr.smooth_slope(c, p)
    d2 = (fr.smooth_slope(c + h, p) - fr.smooth_slope(c - h, p)) / (2 * h)
    series = d1 - 0.5 * d2 * e
    assert fr.smooth_mean_slope(c, e, p) == pytest.approx(series, rel=1e-6)
    assert g > 0


# ------------------------------------------------------------ vector fields


def random_states(rng, n=200, scale=(0.5, 0.5, 0.5)):
    return rng.normal(size=(n, 3)) * np.asarray(scale)


@pytest.mark.parametrize("model", ["smooth", "switch"])
@pytest.mark.parametrize("asym", [False, True])
def test_coordinate_systems_agree(model, asym, rng):
    """f_c(T xb) = T f_b(xb) with T the change to [x1, x2, e]."""
    p = make_params(model, eps=1e3, r=0.9, asymmetric=asym)
    for xb in random_states(rng):
        fb = system.vector_field(xb, p, "estimate")
        fc = system.vector_field(system.to_error(xb), p, "error")
        expected = np.array([fb[0], fb[1], fb[1] - fb[2]])
        assert np.allclose(fc, expected, rtol=1e-11, atol=1e-11)


@pytest.mark.parametrize("coords", ["error", "estimate"])
@pytest.mark.parametrize("model", ["smooth", "switch"])
def test_jacobian_matches_finite_differences(coords, model, rng):
    p = make_params(model, eps=1e2, r=0.9, eta=1e-6, asymmetric=True)
    checked = 0
    for y in random_states(rng, 100, (0.3, 0.3, 0.3)):
        x1, x2, xh, _ = system.split(y, system.COORDINATES[coords], p)
        if min(abs(x2), abs(xh)) < 1e-3:
            continue  # keep clear of the switching surfaces
        jac = system.jacobian_matrix(y, p, coords)
        fd = np.empty((3, 3))
        for k in range(3):
            h = 1e-7 * max(1.0, abs(y[k]))
            dy = np.zeros(3)
            dy[k] = h
            fd[:, k] = (system.vector_field(y + dy, p, coords) - system.vector_field(y - dy, p, coords)) / (2 * h)
        assert np.allclose(jac, fd, rtol=1e-5, atol=1e-5), (y, jac, fd)
        checked += 1
    assert checked > 50


def test_switch_jacobian_in_stick_band():
    p = make_params("switch", eta=1e-3)
    y = np.array([0.5, 1e-4, 0.05])  # |x2| < eta, |u| <= Fs: stick
    jac = system.jacobian_matrix(y, p, "estimate")
    assert np.allclose(jac[1], [0.0, -0.0809 / 0.026, 0.0])


@given(n1=st.floats(0.01, 5), n2=st.floats(0.001, 1), L=st.floats(0.1, 500), b=st.floats(0.0, 0.5),
       coords=st.sampled_from(["error", "estimate"]))
def test_linear_part_poles(n1, n2, L, b, coords):
    """Friction off: poles = controller poles (2.18) and observer pole -(b + L J)/J (2.16)."""
    J = 0.026
    p = P.make(J=J, n1=n1, n2=n2, L=L, r=1.0, positive=(0.0, 0.0, 1.0, b, 1.0), eps=1.0, model="smooth")
    eig = np.sort_complex(np.linalg.eigvals(system.jacobian_matrix([0.1, -0.2, 0.05], p, coords)))
    ctrl = np.roots([1.0, (b + n2) / J, n1 / J])
    expected = np.sort_complex(np.concatenate([ctrl, [-(b + L * J) / J]]))
    assert np.allclose(eig, expected, rtol=1e-8, atol=1e-8 * max(1.0, L))


@pytest.mark.parametrize("model", ["smooth", "switch"])
def test_zero_error_is_exactly_invariant(model, rng):
    """r = 1, symmetric: e' = 0 exactly on e = 0 in error coordinates (section 3.1)."""
    p = make_params(model, eps=1e6, eta=1e-9)
    for y in random_states(rng, 300, (1.0, 1e-3, 0.0)):
        y[2] = 0.0
        assert system.vector_field(y, p, "error")[2] == 0.0


def test_tiny_error_keeps_its_sign_and_scale():
    """e = 1e-300 evolves with rate -(b + L J + f'(x2))/J, (3.10)."""
    p = make_params("smooth", eps=1e3, L=5.0)
    for x2 in (0.25, 1e-4, -0.03):
        y = np.array([0.1, x2, 1e-300])
        rate = system.vector_field(y, p, "error")[2] / 1e-300
        expected = -(0.0809 + 5.0 * 0.026 + fr.smooth_slope(x2, p)) / 0.026
        assert rate == pytest.approx(expected, rel=1e-9)
