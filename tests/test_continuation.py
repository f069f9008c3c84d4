"""Limit-cycle continuation (issue 12): collocation, shooting, Floquet multipliers, folds, Table 5.2."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

import oracles
from fricobs import config
from fricobs.analysis.continuation import branch as B
from fricobs.analysis.continuation import collocation as col
from fricobs.analysis.continuation import driver, floquet
from fricobs.analysis.continuation import shooting as SH
from fricobs.analysis.continuation.system import System, loop_system
from fricobs.analysis.stability import stability
from fricobs.cli import app
from fricobs.integrate import radau5
from fricobs.model import kernels, testset

VDP_PERIOD = 6.663286859323130  # van der Pol, mu = 1 (Clenshaw; Grasman, "Asymptotic methods for relaxation
# oscillations", table 1.1)


def smooth_cfg(eps=1e4, n2=0.02, **extra):
    sets = ["friction.model=smooth", "friction.treatment=", "friction.eta=", f"friction.eps={eps}",
            "observer.L=73.5", f"controller.n2={n2}"] + [f"{k}={v}" for k, v in extra.items()]
    return config.load(None, sets)


# Tolerances of Table 5.2's rows (L = 73.5; measured against fricobs's values):
# * r_b against the Routh-Hurwitz root of (5.2)'s polynomial (tests/oracles.py, brentq to 1e-15): 1e-12
#   (measured 2e-16); against the thesis's 5 printed decimals, rounded or truncated: one unit, 1.01e-5.
# * r_Fold, collocation against shooting (the compiled Radau at rtol 1e-12, the fold's error quadratic in the
#   amplitude's 1e-7): 1e-10 (measured 0 to 3e-14).
# * r_Fold against the thesis at eps = 1e6 (1.000033, 1.000086): r_Fold - 1 is printed to two digits, one unit
#   of the last is 1e-6, and Table 2.1's rounded averages (Fc = 0.3939, vs = 0.0753 for 0.39385, 0.07525) move
#   it by 0.3e-6 and 0.8e-6: 1.5e-6, 5% of r_Fold - 1 (measured 0.8e-6, 0.9e-6 above the printed values).
# * r_Fold against the thesis at eps = 1e4 (1.000612, 1.001637): fricobs's folds are 6.1e-6 and 6.9e-6 above
#   them (1.4e-6 and 3.6e-6 of that is the rounding of Table 2.1; the rest the thesis's own accuracy): 1e-5,
#   1.6% and 0.6% of r_Fold - 1; fricobs's own value is held to 1e-10 by the two methods above.
FOLD_E6, FOLD_E4, RB_PRINTED = 1.5e-6, 1e-5, 1.01e-5


def fold_branch(eps, n2, points_after_fold=5):
    cfg = smooth_cfg(eps, n2)
    settings = B.Settings(stop_after_folds=1, points_after_fold=points_after_fold)
    return cfg, driver.run(cfg, settings=settings)


@pytest.fixture(scope="module")
def row1():
    return fold_branch(1e4, 0.02)


def test_radau_tableau_derived_from_collocation_conditions_matches_the_integrator():
    assert np.allclose(col.RADAU_A, radau5.BUTCHER, atol=1e-15)


def test_gauss_basis_reproduces_polynomials_of_degree_m():
    b = col.Basis(4)
    s = b.nodes
    for k in range(5):
        assert np.allclose(b.Lz @ s**k, b.gauss[0] ** k)
        assert np.allclose(b.Dz @ s**k, k * b.gauss[0] ** max(k - 1, 0) if k else 0.0)
    assert math.isclose(b.quadrature.sum(), 1.0)


def _vdp_orbit():
    sysm = System(kernels.VAN_DER_POL, testset.van_der_pol_params(1.0), 0, 2, "eps")
    T0 = 6.6
    y, _, ts, ys = SH.flow(sysm, [2.0, 0.0], 40.0, 1.0, samples=4000)
    k = ts >= 40.0 - T0 - 1.0
    orb = col.from_samples(ts[k] - ts[k][0], ys[k], T0, 1.0, 200, 4)
    orb = col.adapt(orb, 48)
    for _ in range(2):
        orb, _ = col.correct(sysm, orb)
        orb = col.adapt(orb, 48)
    orb, _ = col.correct(sysm, orb)
    return sysm, orb


def test_collocation_finds_the_van_der_pol_cycle_and_its_trivial_multiplier():
    """A model from outside the thesis with a known periodic orbit: the method is generic over the model."""
    sysm, orb = _vdp_orbit()
    assert abs(orb.T - VDP_PERIOD) < 1e-8
    mults = floquet.multipliers(col.Problem(sysm, orb.tau, orb.m).monodromy(orb, 4))
    assert mults.trivial_error < 1e-6
    assert mults.stable
    # Liouville: the product of the multipliers is exp(int trace A dt) = exp(int (1 - y1^2) dt)
    tr = np.mean(1.0 - orb(np.linspace(0, 1, 20001)[:-1])[:, 0] ** 2) * orb.T
    assert abs(np.prod(mults.values).real - math.exp(tr)) < 1e-6
    shot = SH.shoot(sysm, *SH.from_orbit(orb))
    assert abs(shot.period - VDP_PERIOD) < 1e-8
    assert abs(shot.x1_max - orb.extremes(0)[1]) < 1e-7  # between mesh points collocation is O(h^(m+1))


def test_table_5_2_first_row(row1):
    """eps = 1e4, n2 = 0.02: r_b = 1.05282, r_Fold = 1.000612 (Table 5.2), fold confirmed by shooting."""
    cfg, res = row1
    (hopf,) = res.hopf
    (fold,) = res.folds
    assert hopf["r"] == pytest.approx(oracles.routh_hopf(73.5, 1e4).r_b, abs=1e-12)
    assert abs(hopf["r"] - 1.05282) < RB_PRINTED
    assert abs(fold["r"] - 1.000612) < FOLD_E4
    assert fold["converged"] < 1e-8
    assert fold["methods_differ"] < 1e-10  # collocation and shooting
    assert hopf["subcritical"] is True
    assert abs(hopf["branch_limit"] - hopf["r"]) < 1e-8


def test_hopf_limit_amplitude_to_zero_period_to_two_pi_over_omega(row1):
    """Near r_b the cycles shrink to zero, r -> r_b and T -> 2 pi / omega_hopf (the origin's critical pair).

    With beta = 1 the Stribeck curve has a kink at v = 0 (|v| in (2.2)), so r_b - r grows
    like the size for the tiniest cycles and like its square once the atan term dominates.
    """
    cfg, res = row1
    st = stability(cfg)
    pts = res.branch.points[:4]  # sizes 1e-9 .. 1e-6
    sizes = np.array([p.norm for p in pts])
    assert np.all(np.diff(sizes) > 0) and sizes[0] < 1e-8
    dr = np.array([st.r_hopf - p.value for p in pts])
    assert np.all(dr[1:] > 0)  # the cycles exist below r_b, where the origin is stable: subcritical
    assert np.all(np.diff(dr) > 0) and abs(dr[0]) < 1e-9
    assert np.all(dr[1:] / sizes[1:] < 10) and np.all(dr[1:] / sizes[1:] ** 2 < 1e8)
    assert abs(pts[0].period - 2 * math.pi / st.omega_hopf) < 1e-9
    assert all(not p.stable for p in res.branch.points[1:30])  # unstable up to near the fold


def test_trivial_floquet_multiplier_near_one_and_large_unstable_multipliers(row1):
    cfg, res = row1
    pts = res.branch.points
    i_fold = res.branch.of_kind("fold")[0].index
    assert max(p.multipliers.trivial_error for p in pts[: i_fold + 1]) < 1e-5
    # the unstable cycles between Hopf point and fold have multipliers of order 10 or more
    assert max(abs(p.multipliers.leading) for p in pts[:i_fold]) > 20
    assert pts[-1].stable and abs(pts[-1].multipliers.leading) < 1


def test_collocation_and_shooting_agree_on_a_stable_cycle(row1):
    cfg, res = row1
    p = res.branch.points[-1]
    assert p.stable
    shot = SH.shoot(loop_system(cfg), *SH.from_orbit(p.orbit))
    assert abs(shot.period - p.period) < 1e-7 * p.period
    assert abs(shot.x1_max - p.maxima[0]) < 1e-7 * p.maxima[0]
    assert shot.multipliers.stable


@pytest.mark.slow
def test_table_5_2_third_row():
    cfg, res = fold_branch(1e4, 0.2, points_after_fold=1)
    assert res.hopf[0]["r"] == pytest.approx(oracles.routh_hopf(73.5, 1e4, n2=0.2).r_b, abs=1e-12)
    assert abs(res.hopf[0]["r"] - 1.14708) < RB_PRINTED
    assert abs(res.folds[0]["r"] - 1.001637) < FOLD_E4
    assert res.folds[0]["methods_differ"] < 1e-10


@pytest.mark.slow
@pytest.mark.parametrize("n2, r_b, r_fold", [(0.02, 1.05279, 1.000033), (0.2, 1.14699, 1.000086)])
def test_table_5_2_eps_1e6_rows_followed_from_the_hopf_point(n2, r_b, r_fold):
    cfg, res = fold_branch(1e6, n2, points_after_fold=1)
    assert res.hopf[0]["r"] == pytest.approx(oracles.routh_hopf(73.5, 1e6, n2=n2).r_b, abs=1e-12)
    assert abs(res.hopf[0]["r"] - r_b) < RB_PRINTED
    assert abs(res.folds[0]["r"] - r_fold) < FOLD_E6
    assert res.folds[0]["methods_differ"] < 1e-10
    assert res.branch.points[0].norm < 1e-10  # the branch reaches the Hopf point (the thesis's could not)


def test_cli_continue_json_keys_and_figure(tmp_path):
    out = tmp_path / "b.h5"
    result = CliRunner().invoke(app, ["continue", "--set", "friction.model=smooth", "--set", "friction.treatment=",
                                      "--set", "friction.eta=", "--set", "friction.eps=1e4", "--set",
                                      "observer.L=73.5", "--max-points", "8", "--no-shooting", "-o", str(out),
                                      "--json", "--plot"])
    assert result.exit_code == 0, result.output
    payload = json.loads(result.stdout)
    assert payload["figure"] == str(tmp_path / "b.png")
    for key in ("output", "points", "hopf", "folds"):
        assert key in payload
    assert payload["points"] == 8 and payload["output"] == str(out)
    assert set(payload["hopf"][0]) >= {"r"}
    assert abs(payload["hopf"][0]["r"] - 1.0528299) < 1e-6
    assert out.exists() and (tmp_path / "b.png").exists()
    from fricobs import results

    data = results.read(out)
    assert data["attrs"]["kind"] == "branch"
    assert data["groups"]["branch"]["data"]["value"].shape == (8,)
    assert data["groups"]["orbits"]["data"]["x"].shape[1:] == (200, 3)


@pytest.mark.parametrize("args", [["--param", "plant.J"], ["--from", "nowhere"], ["--range", "2:1"]])
def test_cli_continue_bad_usage_exits_2(args):
    result = CliRunner().invoke(app, ["continue", "--set", "friction.model=smooth", "--set", "friction.treatment=",
                                      "--set", "friction.eta=", "--set", "friction.eps=1e4", *args])
    assert result.exit_code == 2, result.output


def test_cli_continue_refuses_what_it_cannot_follow():
    # non-smooth: the switch model is followed by shooting (tests/test_nonsmooth_branch.py), not in another
    # parameter, and not with the exact event treatment (no continuous field to shoot on)
    assert CliRunner().invoke(app, ["continue", "--param", "observer.L"]).exit_code == 2
    assert CliRunner().invoke(app, ["continue", "--set", "friction.treatment=event", "--set", "friction.eta=~"]
                              ).exit_code == 2


@pytest.mark.parametrize("escaping, kind", [(-1.3, "period_doubling"), (1.3, "fold"),
                                            (1.1 * np.exp(0.7j), "torus")])
def test_the_kind_of_a_stability_change_is_read_from_the_escaping_multiplier(escaping, kind):
    """A monodromy matrix with the trivial multiplier 1 and a second one inside the unit circle, then
    outside it at -1.3 (period doubling), +1.3 (fold) or a complex pair (torus, Neimark-Sacker)."""
    def monodromy(mu):
        if np.iscomplexobj(mu) and mu.imag != 0.0:
            r, a = abs(mu), np.angle(mu)
            return np.block([[np.eye(1), np.zeros((1, 2))],
                             [np.zeros((2, 1)), r * np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])]])
        return np.diag([1.0, float(np.real(mu)), 0.2])

    before = floquet.multipliers(monodromy(0.8 * escaping / abs(escaping)))
    after = floquet.multipliers(monodromy(escaping))
    assert before.unstable == 0 and after.unstable >= 1
    assert floquet.crossing(before, after) == kind
    assert floquet.crossing(after, before) == kind  # re-entering the circle: the same kind of point


# ---------------------------------------------------------------- issue 22: condensation, stop rule, accuracy


@pytest.fixture(scope="module")
def default_branch():
    """The branch of `fricobs continue configs/table-5.2.yaml` (the default stop rule)."""
    cfg = config.load("configs/table-5.2.yaml", [])
    settings = driver.default_stop("compensation.r", "hopf", B.Settings(max_points=150, intervals=64))
    return cfg, driver.run(cfg, settings=settings)


def test_condensed_solve_matches_the_sparse_lu_of_the_same_matrix(row1):
    """The interval-by-interval condensation against SuperLU on the assembled sparse matrix (a second method),
    at a tiny cycle near the Hopf point, an unstable one, and a stable one past the fold."""
    cfg, res = row1
    rng = np.random.default_rng(22)
    import scipy.sparse.linalg as spla

    for i in (3, 20, len(res.branch.points) - 1):
        o = res.branch.points[i].orbit
        prob = col.Problem(res.branch.system, o.tau, o.m)
        lin = prob.linearise(prob.unknowns(o))
        assert lin.ok
        rows = np.array([prob.phase_row(o), rng.standard_normal(prob.size)])
        b, bd = rng.standard_normal(prob.P * prob.n), rng.standard_normal(2)
        x = lin.solve(b, rows, bd)
        ref = spla.splu(prob.matrix(lin.vals, list(rows))).solve(np.concatenate([b, bd]))
        # near the Hopf point the bordered matrix is ill-conditioned (a multiplier at 1 + 3e-4): 1e-6 there
        assert np.max(np.abs(x - ref)) < 1e-6 * np.max(np.abs(ref)), i


def test_condensed_multipliers_agree_with_the_variational_integration(row1):
    """Floquet multipliers from the condensed Jacobian (the product of the intervals' step maps) against Radau IIA
    integration of the variational equation along the same orbit: the trivial and the slow multiplier agree.
    (The fast mode, lambda_3 ~ -1e5, is damped by Gauss collocation's stability function only to 0.3-0.5 on
    coarse intervals, where L-stable Radau gives ~0; both are inside the unit circle.)"""
    cfg, res = row1
    for i in (5, 20, 36, len(res.branch.points) - 1):
        p = res.branch.points[i]
        prob = col.Problem(res.branch.system, p.orbit.tau, p.orbit.m)
        cond = floquet.multipliers(prob.linearise(prob.unknowns(p.orbit)).monodromy)
        radau = floquet.multipliers(prob.monodromy(p.orbit, 4))
        assert cond.trivial_error < 1e-6 and radau.trivial_error < 1e-5
        assert abs(cond.values[1] - radau.values[1]) < 1e-5 * abs(radau.values[1]), i
        assert cond.stable == radau.stable


def test_default_run_stops_just_past_r_1_01_on_the_stable_side(default_branch):
    """Figure 5.4's stable cycles (r = 1.01): the default range ends at the first point past 1.01 after the fold,
    not at --max-points; every point's trivial multiplier within 1e-6 of 1 (the mesh is refined until it is)."""
    cfg, res = default_branch
    br = res.branch
    (fold,) = br.of_kind("fold")
    after = br.points[fold.index + 1:]
    assert br.stop == "passed 1.01 after fold 1"
    assert after[-1].value >= 1.01 > after[-2].value
    assert len(br.points) < 150
    assert all(p.stable for p in after)
    assert max(p.multipliers.trivial_error for p in br.points) < 1e-6
    assert res.folds[0]["methods_differ"] < 1e-10  # shooting (secant on d r / d amplitude) against collocation


def test_default_stop_leaves_explicit_ranges_and_fold_rules_alone():
    s = driver.default_stop("compensation.r", "hopf", B.Settings(bounds=(0.99, 1.06)))
    assert s.stop_after_folds is None and s.until_after_fold is None
    s = driver.default_stop("compensation.r", "hopf", B.Settings(stop_after_folds=1, points_after_fold=5))
    assert s.until_after_fold is None and s.points_after_fold == 5
    s = driver.default_stop("observer.L", "hopf", B.Settings())
    assert s.stop_after_folds is None
    s = driver.default_stop("compensation.r", "hopf", B.Settings())
    assert (s.stop_after_folds, s.until_after_fold) == (1, driver.STABLE_SIDE_R)


def test_mesh_growth_is_sized_by_the_miss_not_doubled():
    s = B.Settings(mesh_target=1e-6, max_intervals=1024)
    assert B.refined_intervals(64, 1.2e-6, s) == 80  # barely missed: (1.2e-6 / 5e-7)^(1/4) = 1.24 times, not 2
    assert B.refined_intervals(512, 5.1e-7, s) == 576  # at least an eighth more
    assert B.refined_intervals(128, 1.6e-4, s) == 544  # (1.6e-4 / 5e-7)^(1/4) = 4.2 times
    assert B.refined_intervals(800, 1e-2, s) == 1024
    assert all(B.refined_intervals(n, e, s) % 8 == 0 for n in (64, 176, 520) for e in (2e-6, 3e-5))


def test_a_fold_beyond_the_until_value_ends_the_run_after_its_points():
    """r = 1.0001 lies below the fold (1.000618): the stable side moves away from it, so the run stops the given
    number of points after the fold instead of running on to --max-points."""
    cfg = smooth_cfg()
    settings = B.Settings(stop_after_folds=1, points_after_fold=2, until_after_fold=1.0001, max_points=150)
    res = driver.run(cfg, settings=settings, confirm=False)
    (fold,) = res.branch.of_kind("fold")
    assert res.branch.stop.startswith("fold 1 at 1.00061813") and "lies beyond 1.0001" in res.branch.stop
    assert len(res.branch.points) == fold.index + 1 + 2 + 1


def test_cli_continue_draws_no_figure_unless_asked(tmp_path):
    """The figure is opt-in (--plot): without it the command writes the branch file only, `figure` is null, and
    `fricobs plot` draws the same figure from the file later."""
    out = tmp_path / "b.h5"
    cli = CliRunner()
    table52 = str(Path(__file__).resolve().parents[1] / "configs" / "table-5.2.yaml")
    result = cli.invoke(app, ["continue", table52, "--max-points", "4", "--no-shooting", "-o", str(out), "--json"])
    assert result.exit_code == 0, result.output
    assert json.loads(result.stdout)["figure"] is None
    assert sorted(p.name for p in tmp_path.iterdir()) == ["b.h5"]
    drawn = cli.invoke(app, ["plot", str(out)])
    assert drawn.exit_code == 0, drawn.output
    assert (tmp_path / "b.png").stat().st_size > 1000
