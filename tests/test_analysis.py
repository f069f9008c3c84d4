"""Oracle tests of equilibrium sets, stability/Hopf, Lyapunov regions and gain maps."""

import json

import h5py
import numpy as np
import pytest
from typer.testing import CliRunner

import oracles
from conftest import ASYM_YAML, FIG413_YAML
from fricobs import config
from fricobs import params as P
from fricobs.analysis import equilibria, gain_map, lyapunov
from fricobs.analysis.stability import hopf_value, routh, stability
from fricobs.cli import app
from fricobs.model import friction as fr

# section 5.2's case: L = 73.5, r = 0.9 (figures 5.5-5.7)
CASE_52 = ["observer.L=73.5", "compensation.r=0.9"]
BASE = FIG413_YAML
ASYM = ASYM_YAML
SMOOTH = ["friction.model=smooth", "friction.treatment=null", "friction.eta=null"]


def cfg(*sets, text=BASE):
    return config.loads(text, "t.yaml", CASE_52 + list(sets))


def eq(*sets, text=BASE):
    return equilibria.equilibrium_set(cfg(*sets, text=text))


# ------------------------------------------------------------- Table 5.1/5.2

# (L, eps, b4/L, r_b, omega, lambda3) as printed in Table 5.1
TABLE_51 = [
    (7.35, 1e4, 1.52780, 1.52803, 4.8483, -1.3295e5),
    (7.35, 1e6, 1.52780, 1.52800, 4.8486, -1.3293e7),
    (73.5, 1e4, 1.05279, 1.05282, 4.0245, -1.3301e5),
    (73.5, 1e6, 1.05279, 1.05279, 4.0245, -1.3293e7),
    (735.0, 1e6, 1.00528, 1.00528, 3.9289, -1.3293e7),
    (7350.0, 1e6, 1.00053, 1.00053, 3.9233, -1.3301e7),
]
# entries where the thesis disagrees with itself or with its own formulas (see the note):
# b4/L at L = 7.35 is 1 + (b + n2)/(L J) = 1.527996, and its own r_b -> b4/L for eps -> inf
# gives 1.52800 at eps = 1e6; omega at L = 735 breaks the monotone approach to sqrt(n1/J);
# omega at (7.35, 1e6) is 1.3 units of the last digit off.
DISAGREE = {(7.35, "b4L"), (735.0, "omega"), ((7.35, 1e6), "omega")}


@pytest.mark.parametrize("row", TABLE_51, ids=[f"L{r[0]}-eps{r[1]:g}" for r in TABLE_51])
def test_table_5_1(row):
    """Every entry against an independent reference, then against the thesis's print: r_b, omega and lambda3 are
    the Routh-Hurwitz root of (5.2)'s polynomial written from the matrix (tests/oracles.py), b4/L its closed form;
    the DISAGREE entries are the reference's value and not the printed one."""
    L, eps, b4L, rb, omega, lam3 = row
    s = stability(cfg(*SMOOTH, f"friction.eps={eps}", f"observer.L={L}", "compensation.r=1"))
    ref = oracles.routh_hopf(L, eps, lo=1.0000001, hi=3.0)
    # r_b: brentq to 1e-15 on the Hurwitz determinant against (5.6) (measured 4e-16); omega = sqrt(c/a) and
    # lambda3 = -a, from the trace and determinant (no cancellation; measured 2e-14 and 4e-16 relative)
    assert s.r_hopf == pytest.approx(ref.r_b, abs=1e-13)
    assert s.omega_hopf == pytest.approx(ref.omega, rel=1e-12)
    assert s.lambda3_hopf == pytest.approx(ref.real, rel=1e-12)
    assert s.b4_over_L == pytest.approx(1 + (0.0809 + 0.02) / (L * 0.026), rel=1e-12)  # b4/L = (LJ + b + n2)/(LJ)
    # the print: 5 decimals, sometimes rounded, sometimes truncated: one unit of the last digit
    assert s.r_hopf == pytest.approx(rb, abs=1e-5)
    assert s.lambda3_hopf == pytest.approx(lam3, rel=1e-4)
    if (L, "b4L") in DISAGREE:
        assert abs(s.b4_over_L - b4L) > 1e-4
    else:
        assert s.b4_over_L == pytest.approx(b4L, abs=1e-5)
    if (L, "omega") in DISAGREE or ((L, eps), "omega") in DISAGREE:
        assert abs(s.omega_hopf - omega) > 1e-4
    else:
        assert s.omega_hopf == pytest.approx(omega, abs=1e-4)


def test_table_5_1_omega_disagreement_is_the_thesis():
    """omega at the Hopf point is sqrt(b) = sqrt(c/a) there; it falls monotonically to sqrt(n1/J)."""
    om = []
    for L in (7.35, 73.5, 735.0, 7350.0):
        c = cfg(*SMOOTH, "friction.eps=1e6", f"observer.L={L}")
        s = stability(c)
        co = routh(c, s.r_hopf)
        assert s.omega_hopf == pytest.approx(np.sqrt(co["c"] / co["a"]), rel=1e-9)
        om.append(s.omega_hopf)
    assert np.all(np.diff(om) < 0) and om[-1] > np.sqrt(0.4 / 0.026)
    assert not (om[2] < 3.9289 + 1e-4)  # the printed 3.9289 would lie below the L = 7350 value's trend


@pytest.mark.parametrize("n2,eps,rb", [(0.02, 1e4, 1.05282), (0.02, 1e6, 1.05279), (0.2, 1e4, 1.14708),
                                       (0.2, 1e6, 1.14699)])
def test_table_5_2_hopf_values(n2, eps, rb):
    s = stability(cfg(*SMOOTH, f"friction.eps={eps}", f"controller.n2={n2}"))
    assert s.r_hopf == pytest.approx(rb, abs=1e-5)


@pytest.mark.parametrize("L", [5.0, 35.0, 73.5, 300.0])
def test_hopf_closed_form_equals_numerical_root(L):
    s = stability(cfg(*SMOOTH, "friction.eps=1e5", f"observer.L={L}"))
    assert s.r_hopf == pytest.approx(s.r_hopf_numeric, rel=1e-10)
    below = stability(cfg(*SMOOTH, "friction.eps=1e5", f"observer.L={L}", f"compensation.r={0.999 * s.r_hopf}"))
    above = stability(cfg(*SMOOTH, "friction.eps=1e5", f"observer.L={L}", f"compensation.r={1.001 * s.r_hopf}"))
    assert below.stable and not above.stable
    assert max(re for re, _ in below.eigenvalues) < 0 < max(re for re, _ in above.eigenvalues)


def test_hopf_tends_to_b4_over_L_for_steep_friction():
    c = cfg(*SMOOTH, "friction.eps=1e9")
    s = stability(c)
    assert hopf_value(c) == pytest.approx(s.b4_over_L, rel=1e-6)


# ---------------------------------------------------------- equilibrium sets


def brute_force_extremes(c, n=400001, width=0.5):
    """Dense scan of (5.8) with the compiled friction kernels: |uc* + r fc(uc*, xh)| <= Fs(u)."""
    p = P.from_config(c)
    xh = np.linspace(-width, width, n)
    k = c.observer_b() + c.observer.L * c.plant.J
    ok = np.zeros(n, bool)
    for i, v in enumerate(xh):
        uc = k * v
        u = uc + c.compensation.r * fr.compensation(uc, v, p)
        ok[i] = abs(u) <= fr.static_level(u, p)
    inside = xh[ok]
    return inside.min(), inside.max(), xh[1] - xh[0]


@pytest.mark.parametrize("sets,text", [([], BASE), (["compensation.r=0"], BASE), (["observer.L=35",
                                        "compensation.r=1"], BASE), ([], ASYM), (["observer.L=20"], ASYM)])
def test_set_against_brute_force_scan(sets, text):
    c = cfg(*sets, text=text)
    res = equilibria.equilibrium_set(c)
    lo, hi, dx = brute_force_extremes(c)
    assert res.xh_min == pytest.approx(lo, abs=dx)
    assert res.xh_max == pytest.approx(hi, abs=dx)
    slope = (c.observer_b() + c.observer.L * 0.026 + c.controller.n2) / c.controller.n1
    assert res.x1_max == pytest.approx(-slope * res.xh_min, rel=1e-12)


def test_set_finds_intervals_away_from_the_origin():
    """Over-compensation with a low L: the condition fails near 0 but holds further out."""
    c = cfg("compensation.r=1.05", "observer.L=10")
    res = equilibria.equilibrium_set(c)
    pos = [iv for iv in res.intervals if iv[0] > 0]
    assert pos and pos[0][0] > 1e-3  # an interval not touching the origin
    lo, hi, dx = brute_force_extremes(c)
    assert res.xh_max == pytest.approx(hi, abs=dx)


def test_set_only_origin_for_supercritical_gain_and_full_compensation():
    for r in (1.0, 1.1):
        for text in (BASE, ASYM):
            res = eq(f"compensation.r={r}", "observer.L=100", text=text)
            assert res.empty
            assert res.x1_min == res.x1_max == res.xh_min == res.xh_max == 0.0


def test_set_monotone_in_gains():
    """Section 5.2: smaller for larger L and n1, larger for larger n2; r = 0 larger than r = 0.9."""
    sizes_L = [eq(f"observer.L={L}").x1_max for L in (20, 50, 73.5, 120, 200)]
    assert np.all(np.diff(sizes_L) < 0)
    sizes_xh = [eq(f"observer.L={L}").xh_max for L in (20, 50, 73.5, 120, 200)]
    assert np.all(np.diff(sizes_xh) < 0)
    assert np.all(np.diff([eq(f"controller.n1={n1}").x1_max for n1 in (0.1, 0.2, 0.4, 0.8)]) < 0)
    assert np.all(np.diff([eq(f"controller.n2={n2}").x1_max for n2 in (0.01, 0.02, 0.1, 0.2)]) > 0)
    assert eq("compensation.r=0").x1_max > eq("compensation.r=0.9").x1_max > 0


def test_asymmetric_set_is_asymmetric_as_table_2_1_implies():
    """Larger static level and steeper Stribeck dip for positive velocity: the positive side reaches further."""
    res = eq(text=ASYM)
    assert res.xh_max > -res.xh_min > 0
    sym = eq()
    assert sym.xh_max == pytest.approx(-sym.xh_min, rel=1e-12)


def test_smooth_model_has_only_the_origin():
    res = eq(*SMOOTH, "friction.eps=1e4")
    assert res.empty and "unique" in res.note


# ----------------------------------------------------------------- gain maps


def test_gain_map_vectorised_equals_point_by_point():
    c = cfg()
    axes = [("observer.L", (10.0, 200.0, 7)), ("controller.n1", (0.05, 1.0, 5))]
    grid = gain_map.compute(c, axes)
    for i, L in enumerate(grid.axes[0][1]):
        for j, n1 in enumerate(grid.axes[1][1]):
            ref = eq(f"observer.L={L}", f"controller.n1={n1}").x1_max_abs
            assert grid.x1_max[i, j] == pytest.approx(ref, rel=1e-9, abs=1e-12)


def test_gain_map_slow_path_for_friction_keys():
    c = cfg()
    grid = gain_map.compute(c, [("friction.Fs", (0.5, 0.6, 3)), ("observer.L", (50.0, 80.0, 2))])
    assert np.all(np.diff(grid.x1_max[:, 0]) > 0)  # larger static level, larger set


def test_gain_map_cli_writes_dimension_scales(tmp_path):
    out = tmp_path / "map.h5"
    res = CliRunner().invoke(app, ["equilibrium-set", "--map", "observer.L=10:200:12", "--map",
                                   "controller.n2=0.01:0.2:9", "--set", "compensation.r=0.9", "-o", str(out),
                                   "--json"])
    assert res.exit_code == 0, res.output
    with h5py.File(out) as f:
        data = f["map/x1_max"]
        assert data.shape == (12, 9)
        assert data.dims[0][0].attrs["key"] == "observer.L"
        assert data.dims[1][0].attrs["key"] == "controller.n2"
        assert f.attrs["kind"] == "gain_map"


def test_gain_map_cli_rejects_bad_axes():
    for args in (["--map", "observer.L=10:200"], ["--map", "observer.L=a:b:3", "--map", "controller.n1=0.1:1:3"],
                 ["--map", "observer.L=-5:200:4", "--map", "controller.n1=0.1:1:3"]):
        res = CliRunner().invoke(app, ["equilibrium-set", *args])
        assert res.exit_code == 2, res.output
        assert "Traceback" not in res.output


def test_equilibrium_and_stability_json_contract():
    r = CliRunner().invoke(app, ["equilibrium-set", "--set", "compensation.r=0.9", "--json"])
    data = json.loads(r.stdout)
    for key in ("empty", "intervals", "xh_min", "xh_max", "x1_min", "x1_max"):
        assert key in data
    r = CliRunner().invoke(app, ["stability", "--json", "--set", "friction.model=smooth", "--set",
                                 "friction.treatment=null", "--set", "friction.eta=null", "--set", "friction.eps=1e4"])
    data = json.loads(r.stdout)
    assert isinstance(data["stable"], bool)
    for key in ("eigenvalues", "routh", "r_hopf", "omega_hopf", "lambda3_hopf"):
        assert key in data
    assert set(data["routh"]) == {"a", "b", "c"}


# ---------------------------------------------------------- Lyapunov regions


@pytest.mark.parametrize("sets", [[], SMOOTH + ["friction.eps=1e6"]], ids=["nonsmooth", "smooth"])
def test_lyapunov_regions_shrink_and_vanish_above_the_bound(sets):
    c = cfg(*sets, "compensation.r=1")
    Ls = [5, 20, 35, 50, 65, 68, 69, 72, 73, 80]
    R = lyapunov.regions(c, Ls, n=201)
    assert np.all(np.diff(R.positive_area) <= 0)
    assert np.all(R.positive_area[R.L > R.bound] == 0)
    assert R.L_empty_grid <= R.L_empty_analytic


def test_lyapunov_worst_case_on_the_axes():
    """On x2 = 0 the worst case is (4.31): dV/dt = -xh[(b + L J) xh + (g(xh) - Fs) sgn(xh)]/J."""
    c = cfg("compensation.r=1", "observer.L=35")
    xh = np.array([-0.05, -0.01, 0.004, 0.02])
    v = lyapunov.vdot_grid(c, 35.0, np.array([0.0]), xh)[:, 0]
    g = 0.3939 + 0.149 * np.exp(-np.abs(xh) / 0.0753)
    expected = -xh * ((0.0809 + 35 * 0.026) * xh + (g - 0.5429) * np.sign(xh)) / 0.026
    assert np.allclose(v, expected, rtol=1e-12)


def test_asymmetric_regions_vanish_with_the_stick_level_of_the_right_side():
    """On x2 = 0 the friction is sat(u) at the static level in the direction of u; its worst case
    for V = e^2/2 is -sgn(e) Fs of the side opposite to e. With the other side's (larger) level the
    regions on the x2 axis never vanished (found by the chapter 4 reproduction). With it they vanish
    just above L_c+ = 94.44 (at 96 on this grid: the plant's two viscous coefficients against the
    observer's mean b keep thin regions slightly longer)."""
    cfg = config.loads(ASYM_YAML, "c.yaml", ["friction.treatment=switch", "friction.eta=1e-9", "compensation.r=1"])
    res = lyapunov.regions(cfg, [94.0, 96.0, 100.0], 0.3, 301)
    assert res.positive_area[0] > 0 and res.positive_area[1] == 0 and res.positive_area[2] == 0
    # the worst case itself: at x2 = 0, e > 0 the friction -Fs- (negative side) enters dV/dt
    vd = lyapunov.vdot_grid(cfg, 100.0, np.array([0.0]), np.array([-1e-3]))
    e, J, bo = 1e-3, 0.026, 0.0809
    fc = -(0.3887 + (0.5123 - 0.3887) * np.exp(-1e-3 / 0.0817))  # compensation at xh = -1e-3 (negative side)
    expected = e * (-(bo + 100.0 * J) * e + fc + 0.5123) / J
    assert vd[0, 0] == pytest.approx(expected, rel=1e-12)
