"""`index.html`: the report as one self-contained page (no network: figures are embedded as data
URIs, no scripts, no fonts fetched). It shows Table 1 and the statistics as written to Markdown,
every figure, and a row per run linking its config, learning curve, video (if any) and log."""
from __future__ import annotations

import base64
import html
import os
import re
import subprocess
from pathlib import Path

import pandas as pd

from benchmark.store import CONFIG, METRICS, run_dir

STYLE = """
body { font: 14px/1.45 system-ui, sans-serif; margin: 2em auto; max-width: 78em; padding: 0 1em; color: #222; }
table { border-collapse: collapse; margin: 0.6em 0 1.2em; font-size: 13px; }
th, td { border: 1px solid #ccc; padding: 0.2em 0.5em; text-align: right; }
th { background: #f0f0f0; } td:first-child, td:nth-child(2), th:first-child, th:nth-child(2) { text-align: left; }
td.standing { background: #fff3cd; } td.missing { color: #999; } td.refused { background: #f8d7da; }
figure { display: inline-block; margin: 0.5em; vertical-align: top; max-width: 48%; }
figure img { max-width: 100%; border: 1px solid #ddd; } figcaption { font-size: 12px; color: #555; }
code { background: #f4f4f4; padding: 0 0.2em; }
"""


def _inline(text: str) -> str:
    text = html.escape(text)
    text = re.sub(r"\*\*(.+?)\*\*", r"<b>\1</b>", text)
    text = re.sub(r"`(.+?)`", r"<code>\1</code>", text)
    return re.sub(r"\[(.+?)\]\((.+?)\)", r'<a href="\2">\1</a>', text)


def cell_anchor(column: str, env: str, noise_text: str) -> str:
    """The id of a Table 1 cell's first run row, so a cell links to the runs it pools."""
    return "runs-" + re.sub(r"[^A-Za-z0-9]+", "-", f"{column}-{env}-{noise_text}").strip("-").lower()


def _cell_class(text: str) -> str:
    if "†" in text:
        return ' class="standing"'
    if "configs differ" in text:
        return ' class="refused"'
    return ' class="missing"' if text.strip() == "—" else ""


def pipe_table_rows(lines: list[str]) -> list[list[str]]:
    """A Markdown pipe table's rows as stripped cells, header first, its `|---|` rule dropped (the
    one reader of the tables the report and README write, so a test of README reads what this page
    shows)."""
    return [[c.strip() for c in line.strip().strip("|").split("|")]
            for line in lines if not set(line.strip()) <= set("|-: ")]


def markdown_to_html(markdown: str, anchors: frozenset[str] = frozenset()) -> str:
    """The subset the report writes: headings, paragraphs, list items and pipe tables; a Table 1
    cell whose runs are on the page (`anchors`) links to them."""
    out, table = [], []

    def flush_table():
        if table:
            head, *body = pipe_table_rows(table)
            cell_table = head[:2] == ["env", "noise"]  # Table 1's grids: each cell links to its runs

            def cell(row, i, c):
                text = _inline(c)
                anchor = cell_anchor(_plain(head[i]), row[0], row[1]) if cell_table and i >= 2 else None
                if anchor in anchors and c.strip() not in ("—", ""):
                    text = f'<a href="#{anchor}">{text}</a>'
                return f"<td{_cell_class(c)}>{text}</td>"
            out.append("<table><tr>" + "".join(f"<th>{_inline(c)}</th>" for c in head) + "</tr>"
                       + "".join("<tr>" + "".join(cell(row, i, c) for i, c in enumerate(row)) + "</tr>"
                                 for row in body) + "</table>")
            table.clear()

    for line in markdown.splitlines():
        if line.startswith("|"):
            table.append(line)
            continue
        flush_table()
        if line.startswith("#"):
            level = min(len(line) - len(line.lstrip("#")) + 1, 4)
            out.append(f"<h{level}>{_inline(line.lstrip('#').strip())}</h{level}>")
        elif line.startswith("- "):
            out.append(f"<li>{_inline(line[2:])}</li>")
        elif line.strip():
            out.append(f"<p>{_inline(line)}</p>")
    flush_table()
    return "\n".join(out)


def _plain(text: str) -> str:
    return text.replace("**", "").strip()


def _figure(path: Path) -> str:
    data = base64.b64encode(path.read_bytes()).decode()
    return (f'<figure><img alt="{path.stem}" src="data:image/png;base64,{data}">'
            f"<figcaption>{html.escape(path.stem.replace('_', ' '))}</figcaption></figure>")


def _link(target: Path, out: Path, text: str) -> str:
    return f'<a href="{html.escape(os.path.relpath(target, out))}">{text}</a>' if target.exists() else ""


def committed(out: Path) -> bool:
    """Whether the report folder is tracked by git: then it links no git-ignored file (run logs),
    which a fresh clone would not have."""
    try:
        proc = subprocess.run(["git", "check-ignore", "-q", str(out)], cwd=out.parent, capture_output=True, timeout=10)
        inside = subprocess.run(["git", "rev-parse", "--is-inside-work-tree"], cwd=out.parent, capture_output=True,
                                timeout=10)
    except (OSError, subprocess.SubprocessError):
        return False
    return inside.returncode == 0 and proc.returncode == 1


def runs_table(runs: pd.DataFrame, out: Path, link_logs: bool = True) -> str:
    """A row per run: its column, cell, seed, scores, standing flag, and links to its files."""
    head = ["column", "env", "noise", "seed", "return", "normalised", "stands still", "config id", "files"]
    from benchmark.report.tables import noise_label, standing_flags

    runs = runs.assign(stands_still=standing_flags(runs))
    rows, anchored = [], set()
    for r in runs.sort_values(["algo", "env", "noise", "seed"]).itertuples():
        anchor = cell_anchor(r.algo, r.env, noise_label(r.noise))
        row_id = "" if anchor in anchored else f' id="{anchor}"'
        anchored.add(anchor)
        folder = run_dir(r.folder, r.run_id)
        videos = sorted(folder.glob("*.gif"))
        files = " ".join(filter(None, [_link(folder / CONFIG, out, "config"),
                                       _link(folder / METRICS, out, "curve"),
                                       _link(folder / "log.txt", out, "log") if link_logs else "",
                                       *(_link(v, out, "video") for v in videos)]))
        standing = bool(r.stands_still)
        cells = [r.algo, r.env, r.noise, str(r.seed), f"{r.return_mean:.1f}", f"{r.normalized_return:.3f}",
                 "yes †" if standing else "no", r.config_id, files]
        marks = ['' if not (standing and i == 6) else ' class="standing"' for i in range(len(cells))]
        rows.append(f"<tr{row_id}>" + "".join(f"<td{mark}>{c if i == 8 else html.escape(str(c))}</td>"
                                     for i, (mark, c) in enumerate(zip(marks, cells))) + "</tr>")
    return ("<table><tr>" + "".join(f"<th>{h}</th>" for h in head) + "</tr>" + "".join(rows) + "</table>")


def index_html(out: Path, runs: pd.DataFrame, sources: str, machine: str) -> str:
    sections = [f"<h1>dida-bench report</h1><p>Built by <code>bench report</code> from {html.escape(sources)}. "
                f"{html.escape(machine)}. Cells: <span style='background:#fff3cd'>† stands still</span>, "
                "<span style='background:#f8d7da'>configs differ (refused)</span>, — not run.</p>"]
    from benchmark.report.tables import noise_label
    anchors = frozenset(cell_anchor(a, e, noise_label(n)) for a, e, n in zip(runs.algo, runs.env, runs.noise))
    for name in ("table1.md", "stats.md", "costs.md"):
        if (out / name).exists():
            sections.append(markdown_to_html((out / name).read_text(), anchors))
    figures = sorted((out / "figures").glob("*.png"))
    if figures:
        sections.append("<h2>Figures</h2>" + "".join(_figure(f) for f in figures))
    sections.append(f"<h2>Runs ({len(runs)})</h2>" + runs_table(runs, out, link_logs=not committed(out)))
    return ("<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'><title>dida-bench report</title>"
            f"<style>{STYLE}</style></head><body>" + "\n".join(sections) + "</body></html>\n")
