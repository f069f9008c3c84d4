"""Two-parameter fold curves (issue 22): r_Fold and r_b against a gain, checked against one-parameter branches."""

from __future__ import annotations

import json

import numpy as np
import pytest
from typer.testing import CliRunner

import oracles
from fricobs import config, results
from fricobs.analysis.continuation import branch as B
from fricobs.analysis.continuation import driver
from fricobs.analysis.continuation import fold_curve as FC
from fricobs.analysis.continuation.system import loop_system
from fricobs.cli import app

CONFIG = "configs/table-5.2.yaml"


@pytest.fixture(scope="module")
def curve_L():
    cfg = config.load(CONFIG, [])
    return cfg, FC.follow(cfg, "observer.L", (63.5, 83.5), steps=2)


def one_parameter_fold(cfg) -> float:
    """r_Fold of the one-parameter branch from the Hopf point (the continuation of fricobs continue)."""
    res = driver.run(cfg, settings=B.Settings(stop_after_folds=1, points_after_fold=1), confirm=False)
    (fold,) = res.folds
    return fold["r"]


def test_the_fold_curve_over_L_passes_through_the_one_parameter_folds(curve_L):
    """At three values of L (both ends and the config's 73.5) a full continuation from that L's own Hopf point
    finds the curve's fold: the two share only the model; the branch, its meshes and the fold refinement (Brent
    on the tangent along the arclength, against the secant on dr/da at fixed size) are separate. 1e-9 is the
    issue's tolerance; both are converged to about 1e-13 (shooting agrees with collocation that closely)."""
    cfg, curve = curve_L
    values = [f.second for f in curve.folds]
    assert values == sorted(values) and values[0] == 63.5 and values[-1] == 83.5 and 73.5 in values
    for f in (curve.folds[0], curve.folds[len(curve.folds) // 2], curve.folds[-1]):
        r1 = one_parameter_fold(config.override(cfg, {"observer.L": f.second}))
        assert abs(r1 - f.r) < 1e-9, (f.second, r1, f.r)


def test_the_fold_curve_starts_at_the_table_5_2_fold_and_is_monotone_in_L(curve_L):
    cfg, curve = curve_L
    start = next(f for f in curve.folds if f.second == 73.5)
    assert curve.start == 73.5
    # Table 5.2, first row: fricobs's fold is 6.1e-6 above the printed 1.000612 (test_continuation's FOLD_E4,
    # 1.6% of r_Fold - 1); that it is the one-parameter fold to 1e-9 is the test above
    assert abs(start.r - 1.000612) < 1e-5
    r = np.array([f.r for f in curve.folds])
    # a larger observer gain moves the fold up (more over-compensation without a cycle) and shrinks its cycle
    assert np.all(np.diff(r) > 0)
    assert np.all(np.diff([f.x1_max for f in curve.folds]) < 0)
    assert not curve.messages


def test_the_hopf_curve_is_where_the_origins_eigenvalues_cross_the_axis(curve_L):
    """r_b by the closed form (5.6) against a root search on the largest real part of the Jacobian's eigenvalues
    (a second method), and the fold always below the Hopf value (the cycles of section 5.1 exist between)."""
    cfg, curve = curve_L
    for f, h in zip(curve.folds, curve.hopf, strict=True):
        assert h["second"] == f.second
        c = config.override(cfg, {"observer.L": f.second})
        r_eig = B.hopf_value(loop_system(c), h["r"] * 1.001)
        assert abs(r_eig - h["r"]) < 1e-10
        assert 1.0 < f.r < h["r"]


def test_locate_finds_the_fold_of_a_branch_from_an_orbit_beside_it():
    """From a point of the branch a few steps before the fold (not the fold's own orbit), the secant on dr/da
    lands on the branch's fold."""
    cfg = config.load(CONFIG, [])
    res = driver.run(cfg, settings=B.Settings(stop_after_folds=1, points_after_fold=1), confirm=False)
    i = res.branch.of_kind("fold")[0].index
    near = res.branch.points[i - 1].orbit
    f = FC.locate(res.branch.system, near)
    assert abs(f.r - res.folds[0]["r"]) < 1e-11


def test_cli_fold_curve_json_hdf5_and_figure(tmp_path):
    out = tmp_path / "fc.h5"
    result = CliRunner().invoke(app, ["continue", CONFIG, "--fold-curve", "controller.n2", "--range", "0.018:0.022",
                                      "--fold-steps", "1", "-o", str(out), "--json"])
    assert result.exit_code == 0, result.output
    payload = json.loads(result.stdout)
    rows = payload["fold_curve"]
    assert [row["controller.n2"] for row in rows] == pytest.approx([0.018, 0.02, 0.022])
    assert set(rows[0]) == {"controller.n2", "r", "x1_max", "period"}
    assert set(payload["hopf_curve"][0]) == {"controller.n2", "r", "x1_max", "period"}
    assert abs(rows[1]["r"] - 1.000612) < 1e-5  # the thesis's accuracy at eps = 1e4 (test_continuation's FOLD_E4)
    # the Hopf curve's point: the Routh-Hurwitz root of (5.2) (tests/oracles.py; measured 2e-16)
    assert payload["hopf_curve"][1]["r"] == pytest.approx(oracles.routh_hopf(73.5, 1e4).r_b, abs=1e-12)
    data = results.read(out)
    assert data["attrs"]["kind"] == "fold_curve"
    assert data["groups"]["fold"]["data"]["r"] == pytest.approx([row["r"] for row in rows], abs=0)
    assert (tmp_path / "fc.png").exists()


@pytest.mark.parametrize("args", [["--fold-curve", "plant.J"], ["--fold-curve", "observer.L", "--range", "80:90"],
                                  ["--fold-curve", "observer.L", "--param", "observer.L"],
                                  ["--fold-curve", "observer.L", "--set", "friction.model=nonsmooth"]])
def test_cli_fold_curve_bad_usage_exits_2(args, tmp_path):
    result = CliRunner().invoke(app, ["continue", CONFIG, *args, "-o", str(tmp_path / "x.h5")])
    assert result.exit_code == 2, result.output


def test_the_fold_curve_in_eps_reaches_the_second_row_of_table_5_2():
    """From eps = 1e4 to 1e6 in equal ratios: the curve's last fold is the one-parameter fold of eps = 1e6
    (Table 5.2, second row: 1.000033), whose cycles are 5 times smaller and 10 times thinner-layered."""
    cfg = config.load(CONFIG, [])
    curve = FC.follow(cfg, "friction.eps", (1e4, 1e6), steps=4)
    eps = [f.second for f in curve.folds]
    assert eps[0] == 1e4 and eps[-1] == 1e6
    steps = np.diff(np.log(eps))  # equal ratios of 10^(1/2), halved where a fold was not found from the last
    assert np.all(steps > 0) and np.all(steps < np.log(10) / 2 + 1e-12) and np.isclose(steps[0], np.log(10) / 2)
    r1 = one_parameter_fold(config.override(cfg, {"friction.eps": 1e6}))
    assert abs(curve.folds[-1].r - r1) < 1e-9
    # Table 5.2 prints r_Fold - 1 = 3.3e-5 to two digits: one unit of the last (1e-6) and the 0.3e-6 by which
    # Table 2.1's rounded averages move it (test_continuation's FOLD_E6); measured 0.8e-6
    assert abs(r1 - 1.000033) < 1.5e-6


def test_pair_error_measures_a_fold_by_its_multiplier_pair_not_the_nearest_multiplier():
    """A Jordan block at 1 (the fold) perturbed by e in a corner splits its multipliers by sqrt(e); a perturbation
    e of the diagonal moves their mean by e. pair_error sees e; the nearest multiplier's distance sees sqrt(e)."""
    e = 1e-10
    split = np.block([[np.array([[1.0, 1.0], [e, 1.0]]), np.zeros((2, 1))], [np.zeros((1, 2)), np.array([[0.3]])]])
    shifted = split.copy()
    shifted[0, 0] += 2 * e
    assert FC.pair_error(split) < 1e-15
    assert abs(FC.pair_error(shifted) - e) < 1e-14
    assert np.min(np.abs(np.linalg.eigvals(split) - 1.0)) > 0.5 * np.sqrt(e)


def test_every_fold_of_the_curve_is_resolved_to_the_continuations_mesh_target(curve_L):
    cfg, curve = curve_L
    assert all(f.trivial_error < 1e-6 for f in curve.folds)
