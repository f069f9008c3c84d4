"""Studies (``make experiments``): the jaggedness metric on signals with a known answer, the findings of
the reduced studies (read from their data, not their text), the findings of the oscillation study on
hand-made outcomes, the number formatter, and a smoke test of the reduced studies producing their report."""

from __future__ import annotations

import csv
import math

import h5py
import numpy as np
import pytest

from fricobs._format import fmt
from fricobs.studies import common as C
from fricobs.studies import jaggedness as J
from fricobs.studies import oscillation as O
from fricobs.studies import report as R
from fricobs.studies import sampled as S


def test_jaggedness_of_a_ramp_is_its_step():
    t = np.arange(0.0, 2.0, 1e-3)
    assert J.jaggedness(3.0 * t) == pytest.approx(3e-3, rel=1e-12)


def test_jaggedness_of_a_staircase_is_the_step_over_the_root_of_its_length():
    """Steps of c every m samples: one change c in m differences, rms = c / sqrt(m)."""
    c, m = 0.25, 8
    xh = c * (np.arange(8000) // m)
    assert J.jaggedness(xh) == pytest.approx(c / math.sqrt(m), rel=1e-3)


def test_jaggedness_uses_only_the_tail():
    t = np.arange(0, 10001) * 1e-3  # 10 s
    xh = np.where(t < 6.0, np.sin(400.0 * t), 0.5 * t)  # rough first, a slow ramp in the last 4 s
    assert J.jaggedness(xh, t, tail=3.0) == pytest.approx(0.5e-3, rel=1e-9)
    with pytest.raises(ValueError):
        J.jaggedness(xh, tail=3.0)


@pytest.mark.parametrize("d", [0.1, 0.37, 0.5, 2.25])
def test_quantized_estimate_jumps_by_the_count_size(d):
    """An encoder reading x1 moving d counts per sample: the estimate L y jumps by L q on the samples where
    the count changes; the rms of L (eps_k+1 - eps_k), eps = y - x1, is L q sqrt(f (1 - f)), f = frac(d)
    (for d < 1 a jump on a fraction p = d of the samples)."""
    q, L = C.Q, 100.0
    k = np.arange(200_000)
    x1 = 0.123456 * q + d * q * k
    y = q * np.rint(x1 / q)
    f = d - math.floor(d)
    expected = L * q * math.sqrt(f * (1 - f))
    assert J.count_prediction(L, q, x1) == pytest.approx(expected, rel=1e-6)
    assert J.jaggedness(L * (y - x1)) == pytest.approx(expected, rel=2e-3)
    if d < 1:
        assert J.count_fraction(x1, q) == pytest.approx(d, abs=1e-4)
        jumps = np.unique(np.round(np.abs(np.diff(L * y)) / (L * q), 9))
        assert set(jumps) == {0.0, 1.0}  # steps of exactly one count size, L q


def test_noise_prediction():
    rng = np.random.default_rng(1)
    L, sigma = 35.0, C.Q
    assert J.jaggedness(L * sigma * rng.standard_normal(400_000)) == pytest.approx(J.noise_prediction(L, sigma),
                                                                                 rel=5e-3)


def test_verdict_refines_the_engine_class():
    t = np.linspace(0.0, 100.0, 100_001)
    cycle = 0.1 * np.sin(2 * np.pi * t / 5.0)
    decay = 0.1 * np.exp(-t / 5.0) * np.sin(2 * np.pi * t)
    tiny = 2 * C.Q * np.sin(2 * np.pi * t)
    assert C.verdict("rest_set", t, cycle, 50.0) == "rest"
    assert C.verdict("unresolved", t, cycle, 50.0) == "oscillation"
    assert C.verdict("unresolved", t, decay, 50.0) == "settling"
    assert C.verdict("unresolved", t, tiny, 50.0) == "dither"


def test_fmt_keeps_its_defaults_and_formats_the_studies_numbers():
    assert (fmt(None), fmt(True), fmt(False), fmt(3), fmt("x")) == ("-", "yes", "no", "3", "x")
    assert fmt(1 / 3) == "0.333333" and fmt(1 / 3, 2) == "0.33" and fmt(math.nan) == "nan"
    assert fmt(math.nan, 3, missing="-") == "-" and fmt(math.inf, missing="-") == "-"
    assert fmt(0.1883, 3, unit="rad") == "0.188 rad" and fmt(None, unit="rad") == "-"
    assert fmt(4.96, decimals=0, unit="%") == "5 %" and fmt(1.0514, decimals=2) == "1.05"
    assert fmt([0.5, 0.0, 0.0]) == "[0.5, 0.0, 0.0]" and fmt(3.835e-5) == "3.835e-05"


@pytest.fixture(scope="module")
def quick_sections(tmp_path_factory):
    """The reduced jaggedness, equilibrium-sets and bifurcation-r studies (a few seconds), by name."""
    names = ("jaggedness", "equilibrium-sets", "bifurcation-r")
    sections = S.run_studies(tmp_path_factory.mktemp("studies"), quick=True, studies=names)
    return dict(zip(names, sections, strict=True))


def test_quick_jaggedness_grows_with_the_count_size(quick_sections):
    """The findings, not the text: with the encoder alone the jaggedness beyond the smooth change,
    sqrt(J^2 - J0^2), grows with the count size L q and is the closed-form quantization part Jq."""
    section = quick_sections["jaggedness"]
    f = section.findings
    quantized = sorted((r for r in f.rows if r.q > 0 and r.noise == 0.0 and r.rate == f.mid), key=lambda r: r.L)
    assert [r.L for r in quantized] == list(f.Ls) == [10.0, 100.0]
    excess = [math.sqrt(r.J**2 - r.J0**2) for r in quantized]
    assert all(b > a for a, b in zip(excess, excess[1:], strict=False))
    for r, e in zip(quantized, excess, strict=True):
        assert 0.8 < e / r.Jq < 1.2
        assert r.Jq <= 0.5 * J.count_size(r.L) + 1e-15  # sqrt(f (1 - f)) <= 1/2
    assert f.roughness[-1] > 5 * f.roughness[0] and f.relative[-1] > 5 * f.relative[0]
    assert f.grows and f.explained and f.agrees
    assert all(0.7 <= x <= 1.3 for x in f.ratios)
    (check, row), = section.checks
    assert row.status == "agree" and R.agreement(check, row) == "yes: quantization alone is enough"


def test_quick_equilibrium_sets_rest_on_the_line_inside_the_set(quick_sections):
    section = quick_sections["equilibrium-sets"]
    f = section.findings
    assert [p.r for p in f.per_r] == [0.8, 0.0]
    for p in f.per_r:
        assert p.at_rest == p.runs == p.inside == 3
        assert p.distance < 1e-9
        assert p.worst <= p.eq.x1_max_abs
    assert f.at(0.0).worst > f.at(0.8).worst
    assert f.slope == pytest.approx((0.0809 + 95 * 0.026 + 0.02) / 0.4)
    assert f.on_line and f.agrees
    assert [row.status for _, row in section.checks] == ["agree"]


def test_quick_bifurcation_rests_below_the_onset_and_oscillates_above(quick_sections):
    section = quick_sections["bifurcation-r"]
    f = section.findings
    below, above = f.per_r
    assert (below.r, above.r, f.onset) == (0.9, 1.05, 1.05)
    assert (below.at_rest, below.oscillating, above.at_rest, above.oscillating) == (2, 0, 0, 2)
    assert below.worst < below.bound and above.amplitude > C.OSC_COUNTS * C.Q
    assert math.isnan(above.worst) and math.isnan(below.amplitude)
    # one r on each side: neither the fall nor the growth can be seen, so the check says "partly"
    assert not (f.falls or f.monotone or f.grows)
    (check, row), = section.checks
    assert row.status == "disagree" and R.agreement(check, row) == "partly"


def _runs(osc: dict, combos, continuous: dict) -> O.Runs:
    """Hand-made outcomes: ``osc[r]`` the combos that oscillate (from every initial state)."""
    def outcome(moving):
        return O.Outcome("oscillation" if moving else "rest", 0.2 if moving else 1e-5)

    sampled = {(r, *c): [outcome(c in osc[r])] * 2 for r in osc for c in combos}
    return O.Runs(sampled, {r: [outcome(continuous[r])] * 2 for r in osc}, {}, [])


def test_oscillation_findings_from_outcomes():
    combos = [(1000.0, 0.0, 0), (1000.0, C.Q, 0), (1000.0, 0.0, 1), (250.0, 0.0, 0), (4000.0, 0.0, 0)]
    runs = _runs({1.0: [(250.0, 0.0, 0)], 1.05: combos}, combos, {1.0: False, 1.05: True})
    f = O.findings(runs)
    assert f.rs == (1.0, 1.05) and f.combos[0] == (4000.0, 0.0, 0)  # the fastest rate first
    nominal, over = f.per_r
    assert nominal.oscillating == ((250.0, 0.0, 0),) and not nominal.continuous
    assert nominal.enough == (("rate", ((250.0, 0.0, 0),)),)  # changed alone from the first combination
    assert not (nominal.none or nominal.every) and over.every
    assert f.nominal_oscillates is True and f.over == (1.05,) and f.over_all_oscillate
    rows = [R.agreement(c, row) for c, row in R.checked(O.checks(f), f)]
    assert rows == ["yes", "yes: over-compensation, not the digital loop, causes it"]
    quiet = O.findings(_runs({1.0: []}, combos, {1.0: False}))
    assert quiet.at(1.0).none and quiet.nominal_oscillates is False and quiet.over == ()
    (check, row), = R.checked(O.checks(quiet), quiet)
    assert row.status == "disagree" and R.agreement(check, row) == "no"
    assert "rest within a count" in row.fricobs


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
        assert f"{name}" in text, name  # the report names every file it wrote, the sweep's tables too
    # the sweep's tables are the sweep's: a CSV row per HDF5 point, with its classification
    with (tmp_path / "bifurcation-r.csv").open() as fh:
        table = list(csv.DictReader(fh))
    with h5py.File(tmp_path / "bifurcation-r.h5", "r") as f:
        assert f.attrs["kind"] == "sweep"
        assert list(f["sweep/classification"].asstr()[()]) == [row["classification"] for row in table]
    assert table and {"compensation.r", "classification"} <= set(table[0])
    summary = text.split("## Thesis against virtual experiment")[1].split("\n## ")[0]
    rows = [line for line in summary.splitlines() if line.startswith("| ") and "thesis observation" not in line]
    assert len(rows) == 5  # jaggedness, oscillation at r = 1 and r > 1, equilibrium sets, bifurcation
    assert all(row.rstrip(" |").rsplit("|", 1)[1].strip() for row in rows)  # every row has a verdict
