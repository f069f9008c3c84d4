"""The reports: ``chapterN/REPORT.md`` per chapter, ``REPORT.md`` and a self-contained ``REPORT.html``.

Everything is rendered from ``chapterN/chapter.json`` (what :func:`fricobs.thesis.runner.run_chapter`
stores), by hand: no Markdown or HTML library. The HTML embeds the figures as base64 PNG, so the page
needs nothing beside it.
"""

from __future__ import annotations

import base64
import html
import json
from datetime import UTC, datetime
from pathlib import Path

from .._files import write_files
from .checks import FAILING, STATUSES, counts, failing, status_of

LABELS = {"agree": "agree", "disagree": "disagree (explained)", "new": "new (the thesis leaves it open)",
          "pending": "pending", "unexplained": "unexplained (disagree, no reason given)",
          "error": "error (the check itself failed)"}
HEADS = {"agree": "yes", "disagree": "**no**", "new": "new", "pending": "pending", "unexplained": "**no**",
         "error": "**error**"}
# the sections listing rows by status, failures first
SECTIONS = (("error", "Errors: checks that failed"), ("unexplained", "Unexplained disagreements"),
            ("disagree", "Disagreements and why"), ("pending", "Pending"))


def _cell(text) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def _agreement(row: dict) -> str:
    head = HEADS[row["status"]]
    return f"{head}: {row['note']}" if row["note"] else head


def failures(chapters: list[dict]) -> list[str]:
    """One entry per unexplained or error row of ``chapters`` (loaded or as_dict chapters): where it is."""
    return [f"chapter {c['number']}, {r['item']}, {r['quantity']} ({status_of(r)})"
            for c in chapters for r in failing(c["rows"])]


def failure_message(chapters: list[dict]) -> str | None:
    """The one message of a run with unexplained or error rows (``None``: there are none)."""
    found = failures(chapters)
    if not found:
        return None
    return (f"{len(found)} row{'s' if len(found) > 1 else ''} unexplained or failed (explain the disagreement in the "
            f"chapter's check with evidence, or fix it): " + "; ".join(found))


def summary_line(counts: dict) -> str:
    total = sum(counts.values())
    parts = [f"{counts.get(s, 0)} {LABELS[s]}" for s in STATUSES]
    return f"{total} rows: " + ", ".join(parts)


def chapter_markdown(ch: dict, image_prefix: str = "", level: int = 1) -> str:
    """One chapter's report: summary, the check tables by item, disagreements, runs, figures."""
    h = "#" * level
    cached = sum(1 for r in ch["runs"] if r["cached"])
    mode = "quick (reduced) run" if ch["quick"] else "full run"
    lines = [f"{h} Chapter {ch['number']}: {ch['title']}", ""]
    if ch.get("intro"):
        lines += [ch["intro"], ""]
    lines += [f"fricobs {ch['fricobs_version']}, {mode}, {ch['wall_s']:.1f} s ({cached} of {len(ch['runs'])} runs "
              "reused from the cache).", "", f"**{summary_line(ch['counts'])}.**", "",
              f"{h}# Checks", ""]
    items = list(dict.fromkeys(r["item"] for r in ch["rows"]))
    for item in items:
        lines += [f"{h}## {item}", "", "| quantity | thesis | fricobs | agreement |", "|---|---|---|---|"]
        for r in ch["rows"]:
            if r["item"] == item:
                lines.append(f"| {_cell(r['quantity'])} | {_cell(r['thesis'])} | {_cell(r['fricobs'])} | "
                             f"{_cell(_agreement(r))} |")
        lines.append("")
    for status, title in SECTIONS:
        rows = [r for r in ch["rows"] if r["status"] == status]
        if rows:
            lines += [f"{h}# {title}", ""]
            lines += [f"* **{r['item']}, {r['quantity']}**: {r['note']}" for r in rows]
            lines.append("")
    lines += [f"{h}# Runs", "", "| run | config | kind | time |", "|---|---|---|---:|"]
    for r in ch["runs"]:
        took = "cached" if r["cached"] else f"{r['wall_s']:.2f} s"
        lines.append(f"| {r['name']} | configs/thesis/{r['config']} | {r['kind']} | {took} |")
    lines += ["", f"{h}# Figures", ""]
    for fig in ch["figures"]:
        lines += [f"**{fig['label']}**: {fig['caption']}", "", f"![{fig['label']}]({image_prefix}{fig['file']})", ""]
    return "\n".join(lines) + "\n"


def write_chapter(result) -> Path:
    """``chapter.json`` and ``REPORT.md`` in the chapter's folder."""
    data = result.as_dict()
    path = result.folder / "REPORT.md"
    # both or neither (a full disk leaves the previous pair), each via a temporary file
    write_files({result.folder / "chapter.json": json.dumps(data, indent=1), path: chapter_markdown(data)})
    return path


def load_chapters(out_root: Path) -> list[dict]:
    """Every ``OUT/chapterN/chapter.json``; rows and counts read as :func:`fricobs.thesis.checks.status_of` reads
    them (a chapter stored before unexplained rows and errors had statuses of their own is counted right)."""
    chapters = []
    for path in sorted(Path(out_root).glob("chapter*/chapter.json"), key=lambda p: int(p.parent.name[7:] or 0)):
        data = json.loads(path.read_text())
        data["folder"] = path.parent.name
        for row in data["rows"]:
            row["status"] = status_of(row)
        data["counts"] = counts(data["rows"])
        chapters.append(data)
    return chapters


def totals(chapters: list[dict]) -> dict:
    return {s: sum(c["counts"].get(s, 0) for c in chapters) for s in STATUSES}


def _failure_lines(chapters: list[dict]) -> list[str]:
    """The whole report's list of unexplained and error rows (Markdown), empty when there are none."""
    rows = [(c, r) for c in chapters for r in failing(c["rows"])]
    if not rows:
        return []
    return ["## Unexplained disagreements and errors (fricobs report exits 1 while there are any)", "",
            *(f"* chapter {c['number']}, **{r['item']}, {r['quantity']}** ({r['status']}): fricobs {r['fricobs']}; "
              f"{r['note']}" for c, r in rows), ""]


def assemble(out_root: Path) -> tuple[Path, Path, dict]:
    """``OUT/REPORT.md`` and ``OUT/REPORT.html`` from every ``OUT/chapterN/chapter.json``."""
    out_root = Path(out_root)
    chapters = load_chapters(out_root)
    if not chapters:
        raise FileNotFoundError(f"{out_root}: no chapter results (run fricobs reproduce --chapter N first)")
    tot = totals(chapters)
    md = ["# The thesis, reproduced by fricobs", "", f"**Summary: {summary_line(tot)}.**", "",
          "| chapter | rows | " + " | ".join(STATUSES) + " | run time |", "|---|" + "---:|" * (len(STATUSES) + 2)]
    for c in chapters:
        k = c["counts"]
        md.append(f"| {c['number']}: {c['title']}{' (quick)' if c['quick'] else ''} | {sum(k.values())} | "
                  + " | ".join(str(k.get(s, 0)) for s in STATUSES) + f" | {c['wall_s']:.1f} s |")
    md += ["", *_failure_lines(chapters), "## Where fricobs disagrees, and why", ""]
    for c in chapters:
        md += [f"* chapter {c['number']}, **{r['item']}, {r['quantity']}**: {r['note']}"
               for r in c["rows"] if r["status"] == "disagree"]
    md.append("")
    for c in chapters:
        md.append(chapter_markdown(c, image_prefix=f"{c['folder']}/", level=2))
    md_path = out_root / "REPORT.md"
    html_path = out_root / "REPORT.html"
    # both or neither (a full disk leaves the previous pair), each via a temporary file
    write_files({md_path: "\n".join(md) + "\n", html_path: render_html(chapters, out_root)})
    return md_path, html_path, tot


# ------------------------------------------------------------------ HTML

CSS = """
body{font-family:system-ui,sans-serif;max-width:1200px;margin:2em auto;padding:0 1em;color:#222;line-height:1.4}
table{border-collapse:collapse;margin:0.5em 0 1.5em;width:100%;font-size:0.9em}
th,td{border:1px solid #ccc;padding:4px 6px;vertical-align:top;text-align:left}
th{background:#f0f0f0}
td.num{text-align:right}
tr.agree td:last-child{background:#e8f6e8}
tr.disagree td:last-child{background:#fbe9e7}
tr.new td:last-child{background:#e8f0fb}
tr.pending td:last-child{background:#f4f4f4;color:#666}
tr.unexplained td,tr.error td{background:#ffcdd2;font-weight:600}
.summary{font-size:1.15em;padding:0.8em 1em;border:2px solid #888;border-radius:6px;background:#fafafa}
.badge{display:inline-block;padding:2px 8px;border-radius:10px;margin-right:6px;font-weight:600}
.b-agree{background:#c8e6c9}.b-disagree{background:#ffccbc}.b-new{background:#bbdefb}.b-pending{background:#e0e0e0}
.b-unexplained,.b-error{background:#e53935;color:#fff}.b-unexplained.zero,.b-error.zero{background:#e0e0e0;color:#222}
.failing{border:2px solid #e53935;background:#ffebee;padding:0.3em 1em;border-radius:6px}
figure{margin:1em 0 2em}figure img{max-width:100%;border:1px solid #ddd}figcaption{font-size:0.9em;color:#444}
"""


def _e(text) -> str:
    return html.escape(str(text))


def _badges(counts: dict) -> str:
    def cls(s):
        return f"badge b-{s}" + (" zero" if s in FAILING and not counts.get(s, 0) else "")

    return " ".join(f'<span class="{cls(s)}">{counts.get(s, 0)} {_e(LABELS[s])}</span>' for s in STATUSES)


def _image(path: Path) -> str:
    try:
        data = base64.b64encode(path.read_bytes()).decode()
    except OSError:
        return f"<p>(missing figure {_e(path.name)})</p>"
    return f'<img alt="{_e(path.name)}" src="data:image/png;base64,{data}">'


def render_html(chapters: list[dict], out_root: Path) -> str:
    """The whole report as one HTML page; the first screen is the summary."""
    tot = totals(chapters)
    stamp = datetime.now(UTC).isoformat(timespec="seconds")
    parts = ["<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8">',
             "<title>The thesis, reproduced by fricobs</title>", f"<style>{CSS}</style></head><body>",
             "<h1>The thesis, reproduced by fricobs</h1>",
             f'<div class="summary"><p><b>{sum(tot.values())} checks</b>: {_badges(tot)}</p>',
             "<table><tr><th>chapter</th><th>rows</th>" + "".join(f"<th>{s}</th>" for s in STATUSES)
             + "<th>run time</th></tr>"]
    for c in chapters:
        k = c["counts"]
        parts.append(f'<tr><td><a href="#ch{c["number"]}">{c["number"]}: {_e(c["title"])}</a>'
                     f'{" (quick)" if c["quick"] else ""}</td><td class="num">{sum(k.values())}</td>'
                     + "".join(f'<td class="num">{k.get(s, 0)}</td>' for s in STATUSES)
                     + f'<td class="num">{c["wall_s"]:.1f} s</td></tr>')
    parts.append("</table>")
    bad = [(c, r) for c in chapters for r in failing(c["rows"])]
    if bad:
        parts.append('<div class="failing"><p><b>Unexplained disagreements and errors</b> (fricobs report exits 1 '
                     "while there are any):</p><ul>")
        parts += [f"<li>chapter {c['number']}, <b>{_e(r['item'])}, {_e(r['quantity'])}</b> ({_e(r['status'])}): "
                  f"fricobs {_e(r['fricobs'])}; {_e(r['note'])}</li>" for c, r in bad]
        parts.append("</ul></div>")
    parts.append("<p><b>Where fricobs disagrees, and why:</b></p><ul>")
    for c in chapters:
        for r in c["rows"]:
            if r["status"] == "disagree":
                parts.append(f"<li>chapter {c['number']}, <b>{_e(r['item'])}, {_e(r['quantity'])}</b>: "
                             f"{_e(r['note'])}</li>")
    parts.append(f"</ul><p>Generated {stamp} by <code>fricobs report</code>.</p></div>")
    for c in chapters:
        parts += _chapter_html(c, out_root / c["folder"])
    parts.append("</body></html>")
    return "\n".join(parts) + "\n"


def _chapter_html(c: dict, folder: Path) -> list[str]:
    cached = sum(1 for r in c["runs"] if r["cached"])
    out = [f'<h2 id="ch{c["number"]}">Chapter {c["number"]}: {_e(c["title"])}</h2>']
    if c.get("intro"):
        out.append(f"<p>{_e(c['intro'])}</p>")
    out.append(f"<p>fricobs {_e(c['fricobs_version'])}, {'quick' if c['quick'] else 'full'} run, "
               f"{c['wall_s']:.1f} s ({cached} of {len(c['runs'])} runs reused from the cache). "
               f"{_badges(c['counts'])}</p>")
    for item in dict.fromkeys(r["item"] for r in c["rows"]):
        out.append(f"<h3>{_e(item)}</h3><table><tr><th>quantity</th><th>thesis</th><th>fricobs</th>"
                   "<th>agreement</th></tr>")
        for r in c["rows"]:
            if r["item"] == item:
                out.append(f'<tr class="{r["status"]}"><td>{_e(r["quantity"])}</td><td>{_e(r["thesis"])}</td>'
                           f'<td>{_e(r["fricobs"])}</td><td>{_e(_agreement(r).replace("**", ""))}</td></tr>')
        out.append("</table>")
    out.append("<h3>Figures</h3>")
    for fig in c["figures"]:
        out.append(f"<figure>{_image(folder / fig['file'])}<figcaption><b>{_e(fig['label'])}</b>: "
                   f"{_e(fig['caption'])}</figcaption></figure>")
    return out
