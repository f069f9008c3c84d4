"""Every shell example of README.md and docs/*.md runs as written.

The examples are the lines of the ```sh fenced blocks (a line ending in a backslash continues on
the next; blank and comment lines are skipped). Each page's examples run in order, as one session,
in a fresh folder (``tmp_path``) that holds a copy of the repository's ``configs/`` and a ``.venv``
link to the environment running the tests, so that ``.venv/bin/fricobs`` resolves; an example may
use the files an earlier example of the same page wrote. Each must exit 0, or the code its
trailing comment states as ``# -> exit N``. What a page shows of an example's output is checked
too: every piece in backticks after the ``->`` of its trailing comment (``# -> `true` ``,
``# -> exit 2: `needs eps` ``) must appear in what it prints (stdout and stderr, runs of blanks
counted as one), so that a value or message the page quotes cannot drift from the program's. A pipe
into ``jq`` runs with ``pipefail``; without jq installed, the part before the pipe runs, its output
must be one JSON object, and the pieces are looked for in it.

Not every example can run in a test's time: ``SKIP`` lists the ones that never run here (``make``
targets, servers), ``QUICK`` the ones that have a stated quick variant and ``SLOW`` the ones that need
minutes. A page with neither runs in ``test_examples_run``; a page with ``QUICK`` or ``SLOW`` examples
runs in the ``slow`` test ``test_page_as_written``, every example but the ``SKIP`` ones as written. Each
entry says why, and every entry must still be an example of some page
(``test_lists_name_existing_examples``), so the lists cannot go stale.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]

SKIP = {
    "make run": "sets up .venv and runs the default config: the environment running these tests is that "
                "set-up, and the two fricobs commands it runs are examples of their own",
    "make test": "the whole test suite, which includes this file",
    "make chapter2": "a make target (the README's two commands are the only targets run by CI); "
                     "its command, fricobs reproduce --chapter 2, runs below",
    "make chapter4": "a full chapter, about a minute; fricobs reproduce --chapter 4 --quick is a slow example",
    "make thesis": "every chapter and the report, minutes",
    "make report": "a make target; its command, fricobs report --out results, runs below",
    "QUICK=1 make chapter4": "a make target; the same run as fricobs reproduce --chapter 4 --quick (a slow example)",
    "make bench": "fricobs against scipy solve_ivp scripts, about 10 minutes",
    "make experiments": "the four virtual experiments, minutes; the quick study (--quick --only) runs below",
    "make adaptive": "the four questions of the adaptive study, minutes; tests/test_adaptive.py runs its quick form",
    "make arm": "the four questions of the arm study (installs the urdf extra); CI runs it (.ci/run) and "
                "tests/test_arm_study.py runs its quick form",
    ".venv/bin/dask scheduler --port 8786 &": "starts a Dask scheduler that runs until it is stopped",
    ".venv/bin/dask worker tcp://127.0.0.1:8786 --nworkers 2 --nthreads 1 &":
        "starts Dask workers that run until they are stopped",
    ".venv/bin/fricobs sweep configs/sweep-r.yaml -o results/sweep-r.h5 --scheduler tcp://127.0.0.1:8786":
        "needs the cluster of the two lines before; --scheduler local (run on the same page) takes the same "
        "Dask executor",
}

_T52 = ".venv/bin/fricobs continue configs/table-5.2.yaml -o results/t52.h5"
_LONG = (".venv/bin/fricobs simulate --set compensation.r=1.05 --set observer.L=73.5 --set simulation.t_end=1e5 "
         "--set simulation.output_dt=0.05 -o results/long.h5 --json | jq '{method, steps, classification, period}'")
_FOLDS = (".venv/bin/fricobs continue configs/table-5.2.yaml --set controller.n2=0.2 --set friction.eps=1e6 "
          "--json | jq .folds")
QUICK = {
    _T52: (_T52 + " --max-points 20",
           "the whole branch with its shooting check of the fold takes a few seconds warm; its first 20 points (from "
           "the Hopf point) take 2 s and give the next example, plot results/t52.h5, its file"),
    _LONG: (_LONG.replace(" --json", " --set simulation.t_end=50 --json"),
            "20 s and a 103 MB file; the same command to t_end = 50 s"),
}

SLOW = {
    _FOLDS: "seconds to the fold with its shooting check (more cold); the same command on the first points is "
            "the quick variant of the Table 5.2 example before it",
    ".venv/bin/fricobs continue configs/table-5.2.yaml --set compensation.r=1.01 --from simulation "
    "--range 1.0:1.02": "about 30 s (a 60 s Radau simulation, then 150 points)",
    ".venv/bin/fricobs reproduce --chapter 4 --out results --quick --workers 2":
        "about 20 s; chapter 2 (run on the same page) shows the command",
    ".venv/bin/fricobs sweep configs/sweep-r.yaml --axis compensation.r=0.9,1.0,1.05 -o results/dask.h5 "
    "--scheduler local --workers 2": "starting a Dask LocalCluster takes 4-9 s here; "
                                     "tests/test_sweep.py::test_dask_local_cluster_identical checks the same",
    "cmp results/one.csv results/dask.csv": "compares with the Dask run before it",
}

EXIT = re.compile(r"#\s*->\s*exit\s+(\d+)")
SHOWS = re.compile(r"`([^`]+)`")
JQ_PIPE = re.compile(r"\|\s*jq\b")


@dataclass(frozen=True)
class Example:
    page: Path
    line: int  # 1-based line of the command's first line
    text: str  # as written, continuation lines joined, comment included

    @property
    def command(self) -> str:
        """The command without its trailing comment, spaces collapsed: the key of the lists above."""
        return " ".join(strip_comment(self.text).split())

    @property
    def expected(self) -> int:
        m = EXIT.search(self.text[len(strip_comment(self.text)):])
        return int(m.group(1)) if m else 0

    @property
    def shows(self) -> list[str]:
        """The pieces of output the trailing comment quotes: backticked, after its ``->``."""
        comment = self.text[len(strip_comment(self.text)):]
        _, arrow, after = comment.partition("->")
        return SHOWS.findall(after) if arrow else []

    @property
    def where(self) -> str:
        return f"{self.page.relative_to(ROOT)}:{self.line}"


def strip_comment(text: str) -> str:
    """``text`` up to a ``#`` that starts a shell comment (after a blank, outside quotes)."""
    quote = None
    for i, ch in enumerate(text):
        if quote:
            if ch == quote:
                quote = None
        elif ch in "'\"":
            quote = ch
        elif ch == "#" and (i == 0 or text[i - 1].isspace()):
            return text[:i].rstrip()
    return text.rstrip()


def examples(page: Path) -> list[Example]:
    """The commands of the page's ```sh blocks, in order."""
    found, block, pending, start = [], False, "", 0
    for number, line in enumerate(page.read_text().splitlines(), 1):
        stripped = line.strip()
        if not block:
            block = stripped == "```sh"
            continue
        if stripped.startswith("```"):
            assert not pending, f"{page.name}:{start}: a continued line ends the block"
            block = False
            continue
        if not pending and (not stripped or stripped.startswith("#")):
            continue
        if not pending:
            start = number
        if stripped.endswith("\\"):
            pending += stripped[:-1].rstrip() + " "
            continue
        found.append(Example(page, start, pending + stripped))
        pending = ""
    assert not block, f"{page.name}: unclosed ```sh block"
    return found


ALL = [ex for page in PAGES for ex in examples(page)]


def _venv() -> Path:
    """The environment running the tests (its fricobs script), else the repository's .venv."""
    here = Path(sys.prefix)
    return here if (here / "bin" / "fricobs").exists() else ROOT / ".venv"


def _session(folder: Path) -> Path:
    shutil.copytree(ROOT / "configs", folder / "configs")
    (folder / ".venv").symlink_to(_venv(), target_is_directory=True)
    return folder


def _run(ex: Example, command: str, folder: Path, timeout: float) -> str | None:
    """Run ``command`` (``ex`` or its quick variant) in ``folder``; a message if it fails, else None."""
    check_json = False
    if JQ_PIPE.search(command) and shutil.which("jq") is None:
        command, check_json = JQ_PIPE.split(command, maxsplit=1)[0].rstrip(), True
    env = {**os.environ, "MPLBACKEND": "Agg", "COLUMNS": "120"}
    try:
        proc = subprocess.run(["bash", "-c", "set -o pipefail\n" + command], cwd=folder, env=env,
                              capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return f"{ex.where}: {command}\n  did not finish in {timeout:g} s"
    problem = None
    code = 128 - proc.returncode if proc.returncode < 0 else proc.returncode  # killed by a signal: as a shell says
    printed = " ".join((proc.stdout + "\n" + proc.stderr).split())
    if code != ex.expected:
        problem = f"exit {code}, expected {ex.expected}"
    elif check_json and ex.expected == 0:
        try:
            json.loads(proc.stdout)
        except ValueError as exc:
            problem = f"stdout is not one JSON object ({exc})"
    if problem is None:
        absent = [piece for piece in ex.shows if " ".join(piece.split()) not in printed]
        if absent:
            problem = f"the page shows {absent} of its output, which does not print them"
    if problem is None:
        return None
    return (f"{ex.where}: {command}\n  {problem}\n  stdout: {proc.stdout[-1500:]}\n"
            f"  stderr: {proc.stderr[-1500:]}")


def _run_page(page: Path, folder: Path, as_written: bool) -> None:
    """Run the page's examples in order in ``folder``; fail with every failing one."""
    failures = []
    for ex in examples(page):
        if ex.command in SKIP or (ex.command in SLOW and not as_written):
            continue
        assert not re.match(r"^(\w+=\S*\s+)*make\b", ex.command), \
            f"{ex.where}: `{ex.command}`: a make target; list it in SKIP with the reason"
        command = QUICK[ex.command][0] if ex.command in QUICK and not as_written else ex.text
        failure = _run(ex, command, folder, timeout=900 if as_written else 180)
        if failure:
            failures.append(failure)
    assert not failures, "\n\n".join(failures)


LONG_PAGES = [p for p in PAGES if any(ex.command in QUICK or ex.command in SLOW for ex in examples(p))]


# a page with QUICK or SLOW examples runs whole in test_page_as_written (slow), which runs every example this
# test would (the QUICK ones as written): it is left out here, so that `make test` stays within its time
SHORT_PAGES = [p for p in PAGES if p not in LONG_PAGES]


# pages whose examples take a minute or more on a fresh clone (each example a process that loads its kernels):
# make test-slow runs them (CI runs both), so that make test stays within 5 minutes
HEAVY_PAGES = {"commands.md", "further.md", "identify-and-design.md", "arms.md", "troubleshooting.md"}


@pytest.mark.parametrize("page", [pytest.param(p, marks=pytest.mark.slow) if p.name in HEAVY_PAGES else p
                                  for p in SHORT_PAGES], ids=[p.name for p in SHORT_PAGES])
def test_examples_run(page, tmp_path):
    _run_page(page, _session(tmp_path), as_written=False)


@pytest.mark.slow
@pytest.mark.parametrize("page", LONG_PAGES, ids=[p.name for p in LONG_PAGES])
def test_page_as_written(page, tmp_path):
    _run_page(page, _session(tmp_path), as_written=True)


def test_heavy_pages_are_pages_that_run_whole():
    assert HEAVY_PAGES <= {p.name for p in SHORT_PAGES}


def test_lists_name_existing_examples():
    commands = {ex.command for ex in ALL}
    for name, listed in (("SKIP", SKIP), ("QUICK", QUICK), ("SLOW", SLOW)):
        stale = [c for c in listed if c not in commands]
        assert not stale, f"{name} names commands no page shows any more: {stale}"
    assert not set(SKIP) & (set(QUICK) | set(SLOW)) and not set(QUICK) & set(SLOW)
    for command, (quick, _) in QUICK.items():
        assert quick != command


def test_parsing():
    text = 'a "b # c" # d -> exit 3'
    assert strip_comment(text) == 'a "b # c"'
    ex = Example(ROOT / "README.md", 1, ".venv/bin/fricobs simulate -o x.txt   # -> exit 2: not an .h5 name")
    assert ex.command == ".venv/bin/fricobs simulate -o x.txt" and ex.expected == 2
    assert Example(ROOT / "README.md", 1, "ls results  # shows exit 2 files").expected == 0
    shown = Example(ROOT / "README.md", 1, "fricobs x | jq .a   # -> exit 2: `needs  eps`, then `b` (note)")
    assert shown.expected == 2 and shown.shows == ["needs  eps", "b"]
    assert Example(ROOT / "README.md", 1, "echo '`a`'  # prints `a`").shows == []


def test_shown_output_is_checked(tmp_path):
    ex = Example(ROOT / "README.md", 1, "echo 'L_c = 72.99'; echo 'note' >&2   # -> `L_c =   72.99`, `note`")
    assert _run(ex, ex.text, tmp_path, timeout=10) is None
    wrong = Example(ROOT / "README.md", 1, "echo 'L_c = 73.00'   # -> `L_c = 72.99`")
    assert "does not print them" in _run(wrong, wrong.text, tmp_path, timeout=10)


def test_without_jq_the_json_is_checked(tmp_path, monkeypatch):
    ex = next(ex for ex in ALL if ex.command.endswith("--json | jq .valid"))
    monkeypatch.setattr(shutil, "which", lambda name: None)
    assert _run(ex, ex.text, _session(tmp_path), timeout=120) is None
    bad = Example(ex.page, ex.line, ".venv/bin/fricobs validate configs/default.yaml | jq .valid")  # YAML, not JSON
    assert "not one JSON object" in _run(bad, bad.text, tmp_path, timeout=120)


def test_readme_shows_the_two_commands():
    commands = [ex.command for ex in examples(ROOT / "README.md")]
    assert commands[:2] == ["make run", "make test"]


def _slug(heading: str) -> str:
    """GitHub's anchor of a Markdown heading."""
    text = re.sub(r"[^\w\- ]", "", heading.strip().lower().replace("`", ""))
    return text.replace(" ", "-")


@pytest.mark.parametrize("page", PAGES, ids=[p.name for p in PAGES])
def test_links_resolve(page):
    text = page.read_text()
    for target, anchor in re.findall(r"\]\(([^)#\s]*)(?:#([^)\s]*))?\)", text):
        if target.startswith(("http://", "https://")):
            continue
        path = (page.parent / target) if target else page
        assert path.exists(), f"{page.name}: link to {target} (missing)"
        if anchor:
            headings = re.findall(r"^#+ (.+)$", path.read_text(), flags=re.M)
            assert anchor in {_slug(h) for h in headings}, f"{page.name}: link to {target}#{anchor} (no heading)"
