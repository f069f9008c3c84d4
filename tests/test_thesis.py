"""The thesis reproduction (issue 13): configs/thesis validates, reduced chapter runs, the reports."""

import json
import re
from pathlib import Path

import pytest
from typer.testing import CliRunner

from fricobs import config
from fricobs.cli import app
from fricobs.sweep import spec as sweep_spec
from fricobs.thesis import agreement, chapters, runner
from fricobs.thesis import report as thesis_report
from fricobs.thesis.checks import QUICK, STATUSES, Chapter, Check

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


def _invoke(cli, args) -> dict:
    """``fricobs ARGS --json``'s payload with its exit code (``exit_code``): 0, or 1 when rows are unexplained or
    failed (the reports are written; the per-row tests name those rows and test_reduced_runs_exit_0 fails)."""
    res = cli.invoke(app, [*args, "--json"])
    assert res.exit_code in (0, 1), res.output
    return {**json.loads(res.stdout), "exit_code": res.exit_code}


def _reduced(cli, number: int, out) -> dict:
    return _invoke(cli, ["reproduce", "--chapter", str(number), "--out", str(out), "--quick"])


@pytest.fixture(scope="module")
def reduced(tmp_path_factory):
    """Chapters 2 and 4, reduced (--quick), through the CLI; chapter 4 twice (the second from the cache)."""
    out = tmp_path_factory.mktemp("results")
    cli = CliRunner()
    results = {n: _reduced(cli, n, out) for n in (2, 4)}
    again = _reduced(cli, 4, out)
    return out, results, again, _invoke(cli, ["report", "--out", str(out)])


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


# The rows a reduced run (--quick) cannot reproduce, by chapter: each says why in its check (quick_why); every
# other row of a reduced run must agree, be new, or disagree for its thesis-is-wrong reason (why), as in the
# full run. Adding an excuse is a change here too.
QUICK_EXCUSED = {
    2: set(),
    3: {"L = 73.5 > L_c: the solution tends to the set-point"},  # t_end 10 s: still converging
    4: {"distinct oscillating attractors (24 random initial states, switch model)"},  # 3 states: one cycle found
    5: {"r = 1.01: the branch's stable cycle is the simulated one (top)"},  # the branch stops short of r = 1.01
    6: {"one viscous coefficient (b+- = 0.0809): distinct limit cycles",  # 3 states: all stick, no cycle
        "the cycles exist each on its own side of e = 0 (one b)",
        "the two cycles are no longer symmetrical (one b)",
        "its projection spans both r = 1 cycles (max|x1| at least theirs)"},
}


def test_a_reduced_run_excuses_only_the_rows_that_say_why():
    for n in chapters.NUMBERS:
        checks = chapters.get(n).checks
        assert len({c.quantity for c in checks}) == len(checks), f"chapter {n}: a row's name is not unique"
        excused = [c for c in checks if c.quick_why]
        assert {c.quantity for c in excused} == QUICK_EXCUSED[n]
        # an excuse of a row the thesis gets wrong (why) or leaves open (new) would excuse nothing
        assert all(not c.why and c.expect is not None for c in excused)


def _declared(numbers, marks=()):
    """One test per row of the chapters (the row's name in the test's id)."""
    return [pytest.param(n, c.quantity, id=f"ch{n}: {c.item}: {c.quantity}", marks=marks)
            for n in numbers for c in chapters.get(n).checks]


def _assert_row_as_declared(out, number: int, quantity: str, quick: bool = True) -> None:
    """The row's status is what its check declares (agreement.expected); a disagreement carries its reason."""
    check = next(c for c in chapters.get(number).checks if c.quantity == quantity)
    data = json.loads((out / f"chapter{number}" / "chapter.json").read_text())
    assert data["quick"] is quick
    row = next(r for r in data["rows"] if r["quantity"] == quantity)
    want = agreement.expected(check, quick)
    assert row["status"] == want, f"{row['status']}, declared {want}: fricobs {row['fricobs']}; note {row['note']}"
    assert agreement.row_problems(check, row, quick) == []
    if want == "disagree":
        assert row["note"].startswith(QUICK) == (quick and not check.why), row["note"]


@pytest.mark.parametrize(("number", "quantity"), _declared((2, 4)))
def test_reduced_row_is_as_declared(reduced, number, quantity):
    _assert_row_as_declared(reduced[0], number, quantity)


def test_reduced_runs_exit_0(reduced, reduced56):
    """No row of a reduced run is unexplained or failed: reproduce and report exit 0."""
    _, results, again, report = reduced
    for payload in (*results.values(), again, report, *reduced56[1].values()):
        assert payload["exit_code"] == 0, payload.get("error")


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
    return out, {n: _reduced(cli, n, out) for n in (5, 6)}


@pytest.mark.slow  # long: make test-slow (CI runs it), so that make test stays within 5 minutes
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


@pytest.mark.parametrize(("number", "quantity"), _declared((5, 6)))
def test_reduced_row_of_chapters_5_and_6_is_as_declared(reduced56, number, quantity):
    _assert_row_as_declared(reduced56[0], number, quantity)


@pytest.fixture(scope="module")
def reduced3(tmp_path_factory):
    """Chapter 3, reduced (--quick): about 7 s (its Lyapunov regions, four simulations and their figures)."""
    out = tmp_path_factory.mktemp("results3")
    return out, _reduced(CliRunner(), 3, out)


# slow: make test-slow (CI runs it), so that make test does not grow by chapter 3's reduced run
@pytest.mark.parametrize(("number", "quantity"), _declared((3,), marks=pytest.mark.slow))
def test_reduced_row_of_chapter_3_is_as_declared(reduced3, number, quantity):
    _assert_row_as_declared(reduced3[0], number, quantity)


@pytest.mark.slow
def test_reduced_chapter_3_report_has_every_row(reduced3):
    out, payload = reduced3
    ch = chapters.get(3)
    _rows((out / "chapter3" / "REPORT.md").read_text(), ch)
    assert payload["exit_code"] == 0, payload.get("error")
    assert payload["rows"] == len(ch.checks) and payload["counts"]["pending"] == 0
    assert agreement.chapter_problems(out, 3, quick=True) == []
    for fig in json.loads((out / "chapter3" / "chapter.json").read_text())["figures"]:
        assert (out / "chapter3" / fig["file"]).stat().st_size > 1000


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


def _made_up_chapter(number: int) -> Chapter:
    """A chapter without runs whose checks cover every status: agree, an explained and an unexplained
    disagreement, an error, a new and a pending row (evaluated by the same code as the thesis's chapters)."""
    def broken(o):
        raise ZeroDivisionError("division by zero")

    checks = (Check("Table 9.1", "agrees", "1.0", lambda o: 1.0, expect=1.0, tol=1e-9),
              Check("Table 9.1", "differs, explained", "1.0", lambda o: 2.0, expect=1.0, tol=1e-9,
                    why="the thesis rounds"),
              Check("Table 9.1", "differs without a reason", "1.0", lambda o: 2.0, expect=1.0, tol=1e-9),
              Check("Table 9.1", "a check that fails", "1.0", broken, expect=1.0, tol=1e-9),
              Check("Figure 9.2", "left open", "not stated", lambda o: 3.0),
              Check("Figure 9.2", "not computable", "yes", pending="a model fricobs lacks"))
    return Chapter(number, "A made-up chapter", (), checks)


FAILING_COUNTS = {"agree": 1, "disagree": 1, "new": 1, "pending": 1, "unexplained": 1, "error": 1}


def test_an_unexplained_row_and_an_error_are_counted_apart_and_fail_reproduce(tmp_path, monkeypatch):
    made_up = _made_up_chapter(2)
    monkeypatch.setattr(chapters, "get", lambda n: made_up)
    cli = CliRunner()
    res = cli.invoke(app, ["reproduce", "--chapter", "2", "--out", str(tmp_path), "--json"])
    assert res.exit_code == 1, res.output
    payload = json.loads(res.stdout)
    assert payload["counts"] == FAILING_COUNTS
    message = payload["error"]["message"]
    assert "differs without a reason (unexplained)" in message and "a check that fails (error)" in message
    assert "differs, explained" not in message
    assert res.stderr.count("error: ") == 1 and "2 rows unexplained or failed" in res.stderr
    data = json.loads((tmp_path / "chapter2" / "chapter.json").read_text())
    assert data["counts"] == FAILING_COUNTS
    status = {r["quantity"]: r["status"] for r in data["rows"]}
    assert status["differs without a reason"] == "unexplained" and status["a check that fails"] == "error"
    md = (tmp_path / "chapter2" / "REPORT.md").read_text()
    assert thesis_report.summary_line(FAILING_COUNTS) in md
    assert "1 disagree (explained)" in md and "1 unexplained" in md and "1 error" in md
    assert "## Unexplained disagreements" in md and "## Errors" in md

    # the same without --json: the summary on stdout, one message on stderr, exit 1
    res = cli.invoke(app, ["reproduce", "--chapter", "2", "--out", str(tmp_path)])
    assert res.exit_code == 1, res.output
    assert "1 unexplained" in res.stdout and res.stderr.count("error: ") == 1

    # the whole report counts them apart too (Markdown, HTML, --json) and exits 1 after writing both
    res = cli.invoke(app, ["report", "--out", str(tmp_path), "--json"])
    assert res.exit_code == 1, res.output
    payload = json.loads(res.stdout)
    assert payload["counts"] == FAILING_COUNTS
    assert "chapter 2, Table 9.1, differs without a reason (unexplained)" in payload["error"]["message"]
    md = (tmp_path / "REPORT.md").read_text()
    assert f"**Summary: {thesis_report.summary_line(FAILING_COUNTS)}.**" in md
    assert "| 2: A made-up chapter | 6 | 1 | 1 | 1 | 1 | 1 | 1 |" in md
    page = (tmp_path / "REPORT.html").read_text()
    summary = page[: page.index("</table>")]
    for s in STATUSES:
        assert f"1 {thesis_report.LABELS[s]}" in summary.replace("&#x27;", "'")
    assert "differs without a reason</b> (unexplained)" in page


def test_an_unexplained_row_stored_as_disagree_is_still_counted_apart(tmp_path, monkeypatch):
    """chapter.json written before unexplained rows and errors had statuses of their own (both "disagree")."""
    monkeypatch.setattr(chapters, "get", lambda n: _made_up_chapter(2))
    CliRunner().invoke(app, ["reproduce", "--chapter", "2", "--out", str(tmp_path), "--json"])
    path = tmp_path / "chapter2" / "chapter.json"
    data = json.loads(path.read_text())
    for row in data["rows"]:
        row["status"] = "disagree" if row["status"] in ("unexplained", "error") else row["status"]
    data["counts"] = {"agree": 1, "disagree": 3, "new": 1, "pending": 1}
    path.write_text(json.dumps(data))
    res = CliRunner().invoke(app, ["report", "--out", str(tmp_path), "--json"])
    assert res.exit_code == 1, res.output
    assert json.loads(res.stdout)["counts"] == FAILING_COUNTS


def _with_a_quick_row(chapter: Chapter) -> Chapter:
    """The made-up chapter and a row that disagrees in a reduced run only, saying why (quick_why)."""
    row = Check("Table 9.1", "differs in a reduced run", "1.0", lambda o: 2.0 if o.quick else 1.0, expect=1.0,
                tol=1e-9, quick_why="the reduced run is shorter")
    return Chapter(chapter.number, chapter.title, (), chapter.checks + (row,))


def test_a_quick_run_excuses_only_the_rows_that_say_why(tmp_path, monkeypatch):
    made_up = _with_a_quick_row(_made_up_chapter(2))
    monkeypatch.setattr(chapters, "get", lambda n: made_up)
    res = CliRunner().invoke(app, ["reproduce", "--chapter", "2", "--out", str(tmp_path), "--quick", "--json"])
    assert res.exit_code == 1, res.output
    payload = json.loads(res.stdout)
    assert payload["counts"] == {**FAILING_COUNTS, "disagree": 2}
    message = payload["error"]["message"]
    assert "a check that fails (error)" in message and "differs without a reason (unexplained)" in message
    rows = {r["quantity"]: r for r in json.loads((tmp_path / "chapter2" / "chapter.json").read_text())["rows"]}
    assert rows["differs in a reduced run"]["status"] == "disagree"
    assert rows["differs in a reduced run"]["note"].startswith(f"{QUICK}: the reduced run is shorter")
    assert rows["differs, explained"]["note"] == "the thesis rounds"  # its own reason, not the reduced run's
    # the full run does not excuse it: there it agrees
    res = CliRunner().invoke(app, ["reproduce", "--chapter", "2", "--out", str(tmp_path), "--json"])
    rows = {r["quantity"]: r for r in json.loads((tmp_path / "chapter2" / "chapter.json").read_text())["rows"]}
    assert rows["differs in a reduced run"]["status"] == "agree"


def test_the_agreement_check_names_every_row_not_as_declared(tmp_path, monkeypatch, capsys):
    """make thesis-check (python -m fricobs.thesis.agreement): the unexplained, failed and pending rows of a
    full run, a reason that explains an agreeing row (stale), a reduced run taken for a full one."""
    made_up = _made_up_chapter(2)
    stale = Check("Table 9.1", "agrees although explained", "1.0", lambda o: 1.0, expect=1.0, tol=1e-9,
                  why="the thesis misprints it")
    made_up = Chapter(2, made_up.title, (), made_up.checks + (stale,))
    monkeypatch.setattr(chapters, "get", lambda n: made_up)
    CliRunner().invoke(app, ["reproduce", "--chapter", "2", "--out", str(tmp_path), "--json"])
    problems = agreement.chapter_problems(tmp_path, 2)
    assert len(problems) == 4, problems
    for where, got, want in (("Table 9.1, differs without a reason", "unexplained", "agree"),
                             ("Table 9.1, a check that fails", "error", "agree"),
                             ("Figure 9.2, not computable", "pending", "agree"),
                             ("Table 9.1, agrees although explained", "agree", "disagree")):
        assert sum(p.startswith(f"chapter 2, {where}: {got}, declared {want}") for p in problems) == 1, problems
    assert agreement.main([str(tmp_path)]) == 1
    err = capsys.readouterr().err
    assert "error: chapter 2, Table 9.1, differs without a reason: unexplained, declared agree" in err
    assert agreement.main([str(tmp_path / "nowhere")]) == 1
    assert "no readable" in capsys.readouterr().err
    assert agreement.chapter_problems(tmp_path, 2, quick=True)[0].startswith("chapter 2: ")  # a full run

    # the rows as declared pass; a row left out of chapter.json does not
    fine = Chapter(2, made_up.title, (), tuple(c for c in made_up.checks if c.quantity in
                                               ("agrees", "differs, explained", "left open")))
    monkeypatch.setattr(chapters, "get", lambda n: fine)
    CliRunner().invoke(app, ["reproduce", "--chapter", "2", "--out", str(tmp_path), "--json"])
    assert agreement.chapter_problems(tmp_path, 2) == []
    assert agreement.check(tmp_path, numbers=(2,), say=lambda line: None) == []
    path = tmp_path / "chapter2" / "chapter.json"
    data = json.loads(path.read_text())
    path.write_text(json.dumps({**data, "rows": data["rows"][:2]}))
    assert agreement.chapter_problems(tmp_path, 2) == [
        "chapter 2: the rows are not the chapter's checks in order (missing: ['left open']; not declared: [])"]
    # a disagreement noted with the reduced run's reason in a full run is not explained by the thesis's error
    path.write_text(json.dumps({**data, "rows": [data["rows"][0], {**data["rows"][1], "note": f"{QUICK}: x"},
                                                 data["rows"][2]]}))
    assert "not noted with the thesis-is-wrong reason" in agreement.chapter_problems(tmp_path, 2)[0]


def test_the_figure_5_4_branch_is_followed_past_r_1_01():
    """Branch I of figure 5.2 is followed after its fold until it passes r = 1.01 (the cycles of figure 5.4),
    not for a fixed count of points that may fall short; branch II (steps of 5e-6) keeps its count."""
    run = next(r for r in chapters.get(5).runs if r.name == "fig5.2")
    full, quick = runner.options(run, False), runner.options(run, True)
    assert 1.01 in full["at"] and runner._point_options(full, 0)["until"] >= 1.01
    assert runner._point_options(full, 1)["until"] is None
    assert runner._point_options(quick, 0)["until"] is None


def test_a_branch_short_of_until_is_followed_further(tmp_path):
    """Ten points after the fold end short of r = 1.01 (at about 1.0058): the run is redone with more points,
    repeating the first run's points, until the stable side passes 1.01 and the cycles there are found."""
    import numpy as np

    from fricobs import results

    run = next(r for r in chapters.get(5).runs if r.name == "fig5.2")
    opts = {**runner._point_options(runner.options(run, False), 0), "after_fold": 10}
    path = tmp_path / "branch.h5"
    runner._branch(path, runner.load(run, False).config(0), opts, "test")
    got = results.read(path)["groups"]
    v = np.asarray(got["branch"]["data"]["value"])
    kinds = [k.decode() if isinstance(k, bytes) else str(k) for k in got["special"]["data"]["kind"]]
    fold = int(got["special"]["data"]["index"][kinds.index("fold")])
    assert got["branch"]["attrs"]["points_after_fold"] > 10
    assert v[fold + 10] < 1.01 <= v[-1]  # ten points were not enough, the last one is past 1.01
    at = got["at"]["data"]
    assert sorted(bool(s) for s in at["stable"]) == [False, True] and np.allclose(at["value"], 1.01)
