"""``make arm`` in its quick form (issue 29): REPORT.md answers each question with a number, and the answers are
read off the study's own tables (the naive per-joint gains miss the two-link arm's set point, the arm's bound
reaches it; the rest set's simulations end inside it; the flange sets the six-axis robot's bound)."""

from __future__ import annotations

import pytest


@pytest.mark.slow  # the arm's continuation compiles for about a minute on a fresh clone: make test-slow
def test_quick_study_answers_each_question(tmp_path):
    pytest.importorskip("pinocchio")
    from fricobs.studies import arm as study

    path = study.run_all(tmp_path, quick=True, progress=lambda msg: None)
    text = path.read_text()
    rows = [line for line in text.splitlines() if line.startswith("| ") and "](#" in line.split("|")[-2]]
    assert len(rows) == len(study.NAMES)
    for row in rows:
        assert any(ch.isdigit() for ch in row.split("|")[2])
    rule = text[text.index("## rule"):text.index("## rest")]
    cells = {tuple(c.strip() for c in line.split("|")[1:3]): line.split("|") for line in rule.splitlines()
             if line.startswith("| `")}
    assert cells[("`two-link`", "one-joint rule x 1.1")][6].strip() == "**no**"
    assert cells[("`two-link`", "arm bound x 1.1")][6].strip() == "yes"
    rest = text[text.index("## rest"):text.index("## hunt")]
    sims = [line.split("|") for line in rest.splitlines() if line.startswith("| ") and "| [" in line]
    assert len(sims) >= 4 and all(cells[5].strip() == "yes" for cells in sims)  # every rest inside the set
    assert "The flange" in text
    assert (tmp_path / "rule-coupling.png").exists() and (tmp_path / "hunt-elbow.png").exists()
