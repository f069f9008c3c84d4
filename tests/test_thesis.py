"""The thesis reproduction (issue 13): configs/thesis validates, reduced chapter runs, the reports."""

import json
import re
from pathlib import Path

import pytest
from typer.testing import CliRunner

from fricobs import config
from fricobs.cli import app
from fricobs.sweep import spec as sweep_spec
from fricobs.thesis import chapters, runner
from fricobs.thesis import report as thesis_report
from fricobs.thesis.checks import STATUSES

CONFIGS = sorted((Path(__file__).resolve().parents[1] / "configs" / "thesis").glob("*.yaml"))


def test_there_is_a_config_per_figure_and_table():
    names = {p.stem for p in CONFIGS}
    wanted = {"table2.1", "table3.1", "table4.1", "table5.1", "table5.2", "fig3.2", "fig3.3", "fig3.6", "fig3.8",
              "fig3.10", "fig4.5", "fig4.7", "fig4.11", "fig4.13", "fig5.2", "fig5.4", "fig5.5", "fig5.6", "fig5.7",
              "fig5.8", "fig5.9", "fig5.10", "fig6.1", "fig6.2", *(f"fig6.{k}" for k in range(3, 9))}
    assert wanted <= names


@pytest.mark.parametrize("path", CONFIGS, ids=[p.name for p in CONFIGS])
def test_every_thesis_config_validates(path):
    text = path.read_text()
    assert text.startswith("# "), "a thesis config starts with its header comment (caption, parameters, choices)"
    base, sections = config.load_with_sections(path, [], ("sweep",))
    if sections["sweep"].data is not None:
        spec = sweep_spec.parse(sections["sweep"], base)
        sweep_spec.validate(base, spec)
        assert spec.count(base) >= 1
    else:
        assert config.load(path).to_yaml() == base.to_yaml()


def test_every_run_of_every_chapter_loads():
    for n in chapters.NUMBERS:
        ch = chapters.get(n)
        names = [r.name for r in ch.runs]
        assert len(names) == len(set(names))
        for run in ch.runs:
            for quick in (False, True):
                assert runner.load(run, quick).points


def _rows(md: str, chapter) -> None:
    for check in chapter.checks:
        cell = check.quantity.replace("|", "\\|")
        assert f"| {cell} |" in md, f"row missing from the report: {check.quantity}"


@pytest.fixture(scope="module")
def reduced(tmp_path_factory):
    """Chapters 2 and 4, reduced (--quick), through the CLI; chapter 4 twice (the second from the cache)."""
    out = tmp_path_factory.mktemp("results")
    cli = CliRunner()
    results = {}
    for n in (2, 4):
        res = cli.invoke(app, ["reproduce", "--chapter", str(n), "--out", str(out), "--quick", "--json"])
        assert res.exit_code == 0, res.output
        results[n] = json.loads(res.stdout)
    again = cli.invoke(app, ["reproduce", "--chapter", "4", "--out", str(out), "--quick", "--json"])
    assert again.exit_code == 0, again.output
    res = cli.invoke(app, ["report", "--out", str(out), "--json"])
    assert res.exit_code == 0, res.output
    return out, results, json.loads(again.stdout), json.loads(res.stdout)


@pytest.mark.parametrize("number", [2, 4])
def test_reduced_chapter_report_has_every_row(reduced, number):
    out, results, _, _ = reduced
    ch = chapters.get(number)
    md = (out / f"chapter{number}" / "REPORT.md").read_text()
    _rows(md, ch)
    data = json.loads((out / f"chapter{number}" / "chapter.json").read_text())
    assert len(data["rows"]) == len(ch.checks) == results[number]["rows"]
    assert sum(results[number]["counts"].values()) == len(ch.checks)
    assert all(r["status"] in STATUSES for r in data["rows"])
    # a disagreement always says why
    assert all("UNEXPLAINED" not in r["note"] and r["note"] for r in data["rows"] if r["status"] == "disagree")
    for fig in data["figures"]:
        assert (out / f"chapter{number}" / fig["file"]).stat().st_size > 1000


def test_chapter_2_agrees_except_nothing_unexplained(reduced):
    _, results, _, _ = reduced
    assert results[2]["counts"]["agree"] == 10 and results[2]["counts"]["disagree"] == 0


def test_rerun_reuses_unchanged_results(reduced):
    out, results, again, _ = reduced
    assert again["cached"] == again["runs"]
    assert again["counts"] == results[4]["counts"]
    cache = json.loads((out / "chapter4" / "cache.json").read_text())
    assert {r.name for r in chapters.get(4).runs} == set(cache)


def test_html_report_is_self_contained_and_counts_match(reduced):
    out, results, _, payload = reduced
    page = (out / "REPORT.html").read_text()
    assert not re.search(r"""(src|href)=["'](?!data:|#)""", page), "external reference in the HTML report"
    assert "<link" not in page and "<script" not in page
    assert page.count('src="data:image/png;base64,') == sum(
        len(json.loads((out / f"chapter{n}" / "chapter.json").read_text())["figures"]) for n in (2, 4))
    rows = [r for n in (2, 4) for r in json.loads((out / f"chapter{n}" / "chapter.json").read_text())["rows"]]
    expected = {s: sum(1 for r in rows if r["status"] == s) for s in STATUSES}
    assert payload["counts"] == expected
    summary = page[: page.index("</div>")]  # the first screen
    for status in STATUSES:
        label = thesis_report.LABELS[status]
        assert f"{expected[status]} {label}" in summary.replace("&#x27;", "'")
    md = (out / "REPORT.md").read_text()
    assert thesis_report.summary_line(expected) in md


@pytest.fixture(scope="module")
def reduced56(tmp_path_factory):
    """Chapters 5 and 6, reduced (--quick): continuation, the non-smooth branch and the sampled-data runs."""
    out = tmp_path_factory.mktemp("results56")
    cli = CliRunner()
    results = {}
    for n in (5, 6):
        res = cli.invoke(app, ["reproduce", "--chapter", str(n), "--out", str(out), "--quick", "--json"])
        assert res.exit_code == 0, res.output
        results[n] = json.loads(res.stdout)
    return out, results


@pytest.mark.parametrize("number", [5, 6])
def test_no_row_of_chapters_5_and_6_is_pending(reduced56, number):
    out, results = reduced56
    ch = chapters.get(number)
    assert not any(c.pending for c in ch.checks)
    assert results[number]["counts"]["pending"] == 0
    data = json.loads((out / f"chapter{number}" / "chapter.json").read_text())
    _rows((out / f"chapter{number}" / "REPORT.md").read_text(), ch)
    assert len(data["rows"]) == len(ch.checks)
    assert all("UNEXPLAINED" not in r["note"] and r["note"] for r in data["rows"] if r["status"] == "disagree")
    assert not any(r["fricobs"].startswith("error:") for r in data["rows"]), [r for r in data["rows"]
                                                                               if r["fricobs"].startswith("error:")]
    for fig in data["figures"]:
        assert (out / f"chapter{number}" / fig["file"]).stat().st_size > 1000


def test_table_5_2_folds_agree_in_the_reduced_run(reduced56):
    out, _ = reduced56
    rows = json.loads((out / "chapter5" / "chapter.json").read_text())["rows"]
    folds = [r for r in rows if r["quantity"].startswith("r_Fold")]
    assert len(folds) == 4 and all(r["status"] == "agree" for r in folds)
    nonsmooth = [r for r in rows if "how close to r = 1" in r["quantity"]]
    assert nonsmooth and nonsmooth[0]["status"] == "agree"


def test_run_key_changes_with_the_code(monkeypatch):
    """Results computed by other fricobs code are not reused: the key holds a hash of the source."""
    run = chapters.get(2).runs[0]
    loaded = runner.load(run, False, None)
    key = runner.run_key(run, loaded)
    assert runner.run_key(run, loaded) == key
    monkeypatch.setattr(runner, "code_hash", lambda: "another source")
    assert runner.run_key(run, loaded) != key


def test_attractor_grouping_by_side_amplitude_and_period_where_both_have_one():
    """Figure 4.7's irregular orbits: one that passes the periodicity test over its tail belongs with the
    irregular orbits of its side and amplitude; periodic orbits of other periods, amplitudes or sides
    do not (fricobs.thesis.measures.same_oscillation)."""
    from fricobs.thesis import measures as M

    irregular = M.Attractor("oscillation", "e < 0", 0.2686, None)
    periodic = M.Attractor("oscillation", "e < 0", 0.2686, 6.598)
    assert M.same_oscillation(irregular, "e < 0", 0.2690, 6.598, 0.02)  # periodic joins irregular
    assert M.same_oscillation(periodic, "e < 0", 0.2686, None, 0.02)  # and the other way round
    assert M.same_oscillation(periodic, "e < 0", 0.2686, 6.60, 0.02)
    assert not M.same_oscillation(periodic, "e < 0", 0.2686, 13.2, 0.02)  # another period: another cycle
    assert not M.same_oscillation(irregular, "e > 0", 0.2686, None, 0.02)  # the mirror image
    assert not M.same_oscillation(irregular, "e < 0", 0.30, None, 0.02)  # another amplitude
    assert not M.same_oscillation(M.Attractor("origin"), "e < 0", 0.2686, None, 0.02)
