"""Studies (``make experiments``): the jaggedness metric on signals with a known answer, and a smoke
test of the reduced study producing its report."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fricobs.studies import sampled as S


def test_jaggedness_of_a_ramp_is_its_step():
    t = np.arange(0.0, 2.0, 1e-3)
    assert S.jaggedness(3.0 * t) == pytest.approx(3e-3, rel=1e-12)


def test_jaggedness_of_a_staircase_is_the_step_over_the_root_of_its_length():
    """Steps of c every m samples: one change c in m differences, rms = c / sqrt(m)."""
    c, m = 0.25, 8
    xh = c * (np.arange(8000) // m)
    assert S.jaggedness(xh) == pytest.approx(c / math.sqrt(m), rel=1e-3)


def test_jaggedness_uses_only_the_tail():
    t = np.arange(0, 10001) * 1e-3  # 10 s
    xh = np.where(t < 6.0, np.sin(400.0 * t), 0.5 * t)  # rough first, a slow ramp in the last 4 s
    assert S.jaggedness(xh, t, tail=3.0) == pytest.approx(0.5e-3, rel=1e-9)
    with pytest.raises(ValueError):
        S.jaggedness(xh, tail=3.0)


@pytest.mark.parametrize("d", [0.1, 0.37, 0.5, 2.25])
def test_quantized_estimate_jumps_by_the_count_size(d):
    """An encoder reading x1 moving d counts per sample: the estimate L y jumps by L q on the samples where
    the count changes; the rms of L (eps_k+1 - eps_k), eps = y - x1, is L q sqrt(f (1 - f)), f = frac(d)
    (for d < 1 a jump on a fraction p = d of the samples)."""
    q, L = S.Q, 100.0
    k = np.arange(200_000)
    x1 = 0.123456 * q + d * q * k
    y = q * np.rint(x1 / q)
    f = d - math.floor(d)
    expected = L * q * math.sqrt(f * (1 - f))
    assert S.count_prediction(L, q, x1) == pytest.approx(expected, rel=1e-6)
    assert S.jaggedness(L * (y - x1)) == pytest.approx(expected, rel=2e-3)
    if d < 1:
        assert S.count_fraction(x1, q) == pytest.approx(d, abs=1e-4)
        jumps = np.unique(np.round(np.abs(np.diff(L * y)) / (L * q), 9))
        assert set(jumps) == {0.0, 1.0}  # steps of exactly one count size, L q


def test_noise_prediction():
    rng = np.random.default_rng(1)
    L, sigma = 35.0, S.Q
    assert S.jaggedness(L * sigma * rng.standard_normal(400_000)) == pytest.approx(S.noise_prediction(L, sigma),
                                                                                 rel=5e-3)


def test_verdict_refines_the_engine_class():
    t = np.linspace(0.0, 100.0, 100_001)
    cycle = 0.1 * np.sin(2 * np.pi * t / 5.0)
    decay = 0.1 * np.exp(-t / 5.0) * np.sin(2 * np.pi * t)
    tiny = 2 * S.Q * np.sin(2 * np.pi * t)
    assert S.verdict("rest_set", t, cycle, 50.0) == "rest"
    assert S.verdict("unresolved", t, cycle, 50.0) == "oscillation"
    assert S.verdict("unresolved", t, decay, 50.0) == "settling"
    assert S.verdict("unresolved", t, tiny, 50.0) == "dither"


def test_quick_study_writes_the_report_with_its_sections(tmp_path):
    path = S.run_all(tmp_path, quick=True)
    text = path.read_text()
    for title in ("Thesis against virtual experiment", "Jaggedness of the estimate", "Oscillation at the "
                  "super-critical gain", "Equilibrium sets at L = 95", "Bifurcation diagram in r"):
        assert f"## {title}" in text
    assert text.count("**Answer.**") == 4
    for name in ("jaggedness.png", "xh-time.png", "fig-6.3-6.5-projection.png", "fig-6.6.png", "fig-6.7.png",
                 "fig-6.8.png", "bifurcation-r.png", "bifurcation-r.csv", "bifurcation-r.h5"):
        assert (tmp_path / name).is_file(), name
        assert f"{name}" in text or name.endswith((".h5", ".csv")), name
    summary = text.split("## Thesis against virtual experiment")[1].split("\n## ")[0]
    rows = [line for line in summary.splitlines() if line.startswith("| ") and "thesis observation" not in line]
    assert len(rows) == 5  # jaggedness, oscillation at r = 1 and r > 1, equilibrium sets, bifurcation
    assert all(row.rstrip(" |").rsplit("|", 1)[1].strip() for row in rows)  # every row has a verdict
