"""The reproduction report as one self-contained HTML page (inline CSS, figures and animations
embedded as base64 data URIs); the table, facts and sections come from :mod:`.report`."""

from __future__ import annotations

import base64
import html
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from . import departures
from .captions import caption
from .report import (
    _MIME,
    Animations,
    ExperimentRun,
    RunInfo,
    _animation_fact,
    _figures,
    _header_facts,
    _rel,
    _summary,
    fmt,
    headline_rows,
)

# -- page ------------------------------------------------------------------------------------
_CSS = """
body { font-family: system-ui, sans-serif; max-width: 72em; margin: 2em auto; padding: 0 1em;
       color: #222; }
table { border-collapse: collapse; margin: 1em 0; }
th, td { border: 1px solid #bbb; padding: 0.3em 0.6em; text-align: left; vertical-align: top; }
th { background: #eee; }
td.num { text-align: right; font-variant-numeric: tabular-nums; }
td.met { background: #dff0d8; } td.short { background: #f8d7da; font-weight: bold; }
td.variant-as-paper { background: #e8f4ea; font-style: italic; }
td.variant-differs { background: #fbe9eb; font-style: italic; }
tr.variant td { color: #444; }
figcaption { font-size: 0.92em; color: #333; max-width: 60em; }
figcaption .file { color: #777; font-family: monospace; }
td.missing, td.not-run { background: #fff3cd; }
dl.facts dt { font-weight: bold; float: left; clear: left; width: 12em; }
dl.facts dd { margin-left: 13em; }
figure { margin: 1em 0; } figure img { max-width: 100%; border: 1px solid #ddd; }
code { background: #f4f4f4; padding: 0 0.2em; }
"""


def _e(text: Any) -> str:
    return html.escape(str(text), quote=True)


def _embed(fig: Path) -> str:
    mime = _MIME.get(fig.suffix.lower())
    if not fig.is_file():
        return f"<p>Figure {_e(fig.name)}: file missing.</p>"
    if mime is None:
        return f"<p>Figure {_e(fig.name)} ({_e(fig.suffix)}; not embedded).</p>"
    data = base64.b64encode(fig.read_bytes()).decode("ascii")
    cap = caption(fig)
    head = f"<strong>{_e(cap.paper)}:</strong> " if cap.paper else ""
    body = f"{head}<strong>{_e(cap.title)}.</strong> {_e(cap.shows)}"
    if cap.look_for:
        body += f" <em>Look for:</em> {_e(cap.look_for)}"
    return (
        f'<figure><img alt="{_e(cap.title)}" src="data:{mime};base64,{data}">'
        f'<figcaption>{body} <span class="file">({_e(fig.name)})</span></figcaption></figure>'
    )


def _status_class(status: str) -> str:
    return status.replace(":", "").replace(" ", "-")


def render_html(runs: Sequence[ExperimentRun], info: RunInfo, out_dir: str | Path,
                animations: Animations | None = None) -> str:  # fmt: skip
    """The report as one self-contained HTML page (figures embedded as base64)."""
    out_dir = Path(out_dir)
    animations = animations or {}
    rows = headline_rows(runs)
    parts = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        "<title>wmm-assist reproduction report</title>",
        f"<style>{_CSS}</style></head><body>",
        "<h1>wmm-assist reproduction report</h1>",
        '<dl class="facts">',
    ]
    for k, v in _header_facts(runs, info) + _animation_fact(animations):
        value = f"<code>{_e(v)}</code>" if k == "Command" else _e(v)
        parts.append(f"<dt>{_e(k)}</dt><dd>{value}</dd>")
    parts += ["</dl>", "<h2>Headline figures</h2>", f"<p>{_e(_summary(rows))}</p>"]
    parts.append(
        "<table><thead><tr><th>Experiment</th><th>Quantity</th><th>Paper</th>"
        "<th>Measured</th><th>Goal</th><th>Status</th></tr></thead><tbody>"
    )
    for r in rows:
        tr = '<tr class="variant">' if r.variant else "<tr>"
        parts.append(
            f"{tr}<td>{_e(r.experiment)}</td>"
            f"<td>{_e(r.label)}{f' <code>{_e(r.key)}</code>' if r.key else ''}</td>"
            f'<td class="num">{_e(fmt(r.paper, r.unit))}</td>'
            f'<td class="num">{_e(fmt(r.measured, r.unit))}</td>'
            f"<td>{_e(r.goal or chr(0x2014))}</td>"
            f'<td class="{_status_class(r.status)}">{_e(r.status)}</td></tr>'
        )
    parts.append("</tbody></table>")
    parts.append('<h2 id="departures">Where this departs from the paper</h2>')
    doc = departures.equations_doc()
    where = (f'<a href="{_e(doc.as_uri())}">docs/equations.md</a>' if doc
             else "<code>docs/equations.md</code>")  # fmt: skip
    parts.append(f"<p>Each reading of the paper and each choice is explained in {where}.</p>")
    parts.append("<ul>" + "".join(f"<li>{_e(i)}</li>" for i in departures.items(rows)) + "</ul>")
    for run in runs:
        rel = _rel(run.out_dir, out_dir)
        parts.append(f'<h2 id="{_e(run.name)}">{_e(run.name)}</h2>')
        parts.append(f"<p>Outputs: <code>{_e(rel)}/</code> ({run.seconds:.1f} s).</p>")
        if run.error:
            parts.append(f"<p><strong>Did not run:</strong> {_e(run.error)}</p>")
        if run.result is not None and run.result.notes:
            parts.append("<p>Notes (where the simulation differs from the paper, and why):</p>")
            parts.append("<ul>" + "".join(f"<li>{_e(n)}</li>" for n in run.result.notes) + "</ul>")
        figs = _figures(run)
        if run.name in animations:
            figs.append(animations[run.name][0])
        parts += [_embed(fig) for fig in figs]
    parts.append("</body></html>")
    return "\n".join(parts) + "\n"
