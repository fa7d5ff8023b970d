"""The reproduction report: one table of the paper's headline figures beside ours, and every figure.

:func:`write_report` writes ``report.md`` (figures linked by relative path) and ``report.html``
(self-contained: inline CSS, figures embedded as base64 data URIs) for a list of
:class:`ExperimentRun`; :func:`write_metrics` writes the combined ``metrics.json`` (one object per
experiment, keyed by its command-line name). Headline keys may be dotted paths into nested
metrics (``"1kg.target_error_max_rel"``); :func:`lookup` resolves them.
"""

from __future__ import annotations

import base64
import html
import json
import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from datetime import datetime
from pathlib import Path
from typing import Any

from ..experiments.base import ExperimentResult, Headline

MET = "met"
SHORT = "short"
INFO = "info"  # the headline has no goal check
MISSING = "missing"  # the experiment ran but did not produce this metric
NOT_RUN = "not run"  # the experiment failed or is unavailable

_MIME = {".png": "image/png", ".jpg": "image/jpeg", ".jpeg": "image/jpeg", ".svg": "image/svg+xml"}


@dataclass
class ExperimentRun:
    """One experiment as the report sees it.

    Attributes
    ----------
    name : str
        Command-line name (``"walker-dmp"``); also the key in the combined ``metrics.json``.
    headlines : sequence of Headline
        The rows it contributes to the table.
    result : ExperimentResult or None
        None when it did not run (see ``error``).
    out_dir : pathlib.Path
        Where its outputs are.
    seconds : float
        Wall time of the run (s).
    error : str or None
        One-line reason it did not run or failed.
    """

    name: str
    headlines: Sequence[Headline]
    result: ExperimentResult | None
    out_dir: Path
    seconds: float
    error: str | None = None


@dataclass(frozen=True)
class RunInfo:
    """How the report was produced: the command line, version, start date and total time (s)."""

    command: str
    version: str
    started: datetime
    total_seconds: float
    quick: bool = False


@dataclass(frozen=True)
class Row:
    """One row of the headline table."""

    experiment: str
    label: str
    key: str
    paper: float | None
    unit: str
    measured: float | None
    goal: str
    status: str


# -- metrics ---------------------------------------------------------------------------------
def lookup(metrics: Mapping[str, Any], key: str) -> Any:
    """Value of ``key`` in (nested) ``metrics``: an exact key first, then a dotted path.

    Raises
    ------
    KeyError
        Neither the key nor the dotted path exists.
    """
    if key in metrics:
        return metrics[key]
    parts = key.split(".")
    # try every split point, so keys that themselves hold dots ("1.5kg") still resolve
    for i in range(1, len(parts)):
        head = ".".join(parts[:i])
        sub = metrics.get(head)
        if isinstance(sub, Mapping):
            try:
                return lookup(sub, ".".join(parts[i:]))
            except KeyError:
                continue
    raise KeyError(key)


def as_number(value: Any) -> float | None:
    """``value`` as a float (bools count 0/1), or None when it is not a number."""
    if isinstance(value, bool):
        return float(value)
    try:
        return float(value)
    except (TypeError, ValueError):
        return None


def flatten(metrics: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """Nested metrics as one level of dotted keys, in order."""
    out: dict[str, Any] = {}
    for key, value in metrics.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping):
            out.update(flatten(value, name + "."))
        else:
            out[name] = value
    return out


def headline_rows(runs: Sequence[ExperimentRun]) -> list[Row]:
    """The table rows: every headline of every experiment, met / short / info / missing / not run."""
    rows = []
    for run in runs:
        if run.result is None and not run.headlines:  # e.g. its module is not installed
            rows.append(Row(run.name, "(did not run)", "", None, "", None, "", NOT_RUN))
        for h in run.headlines:
            measured = None
            if run.result is None:
                status = NOT_RUN
            else:
                try:
                    measured = as_number(lookup(run.result.metrics, h.key))
                except KeyError:
                    measured = None
                if measured is None:
                    status = MISSING
                else:
                    met = h.met(measured)
                    status = INFO if met is None else (MET if met else SHORT)
            rows.append(Row(run.name, h.label, h.key, h.paper, h.unit, measured, h.goal, status))
    return rows


def write_metrics(out_dir: str | Path, runs: Sequence[ExperimentRun]) -> Path:
    """Write ``out_dir/metrics.json``: ``{name: metrics}`` for every experiment that ran."""
    path = Path(out_dir) / "metrics.json"
    data = {r.name: r.result.metrics for r in runs if r.result is not None}
    path.write_text(json.dumps(data, indent=2, default=_json_default) + "\n")
    return path


def _json_default(obj: Any) -> Any:
    try:
        return float(obj)  # NumPy scalars
    except (TypeError, ValueError):
        return str(obj)


# -- formatting ------------------------------------------------------------------------------
def fmt(value: float | None, unit: str = "") -> str:
    """A number for the table: 4 significant digits, with its unit; an em dash for None."""
    if value is None:
        return "\u2014"
    if math.isnan(value):
        text = "NaN"
    elif value != 0 and (abs(value) >= 1e5 or abs(value) < 1e-3) and math.isfinite(value):
        text = f"{value:.3e}"
    else:
        text = f"{value:.4g}"
    return f"{text} {unit}".rstrip() if unit and unit != "1" else text


def _summary(rows: Sequence[Row]) -> str:
    count = {s: sum(r.status == s for r in rows) for s in (MET, SHORT, INFO, MISSING, NOT_RUN)}
    checked = count[MET] + count[SHORT]
    text = f"{count[MET]} of {checked} checked headline figures meet their goal"
    extra = [f"{count[s]} {s}" for s in (SHORT, INFO, MISSING, NOT_RUN) if count[s]]
    return text + (" (" + ", ".join(extra) + ")" if extra else "") + "."


def _figures(run: ExperimentRun) -> list[Path]:
    if run.result is None:
        return []
    out = []
    for fig in run.result.figures:
        p = Path(fig)
        if not p.is_absolute() and not p.exists():
            p = run.out_dir / p
        out.append(p)
    return out


def _rel(path: Path, base: Path) -> str:
    try:
        return Path(os.path.relpath(path, base)).as_posix()
    except ValueError:  # another drive on Windows
        return path.as_posix()


def _header_facts(runs: Sequence[ExperimentRun], info: RunInfo) -> list[tuple[str, str]]:
    facts = [
        ("Command", info.command),
        ("wmm-assist version", info.version),
        ("Date", info.started.isoformat(timespec="seconds")),
        ("Total run time", f"{info.total_seconds:.1f} s"),
        (
            "Settings",
            "quick (shortened runs, not the paper's full set-up)"
            if info.quick
            else "full (the paper's set-up)",
        ),
    ]
    times = ", ".join(f"{r.name} {r.seconds:.1f} s" for r in runs)
    facts.append(("Time per experiment", times or "(none)"))
    return facts


# -- markdown --------------------------------------------------------------------------------
def _md_cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def render_markdown(runs: Sequence[ExperimentRun], info: RunInfo, out_dir: str | Path) -> str:
    """The report as Markdown; figure links are relative to ``out_dir``."""
    out_dir = Path(out_dir)
    rows = headline_rows(runs)
    lines = ["# wmm-assist reproduction report", ""]
    lines += [f"- **{k}:** {_md_cell(v) if k != 'Command' else f'`{v}`'}" for k, v in
              _header_facts(runs, info)]  # fmt: skip
    lines += ["", "## Headline figures", "", _summary(rows), ""]
    lines.append("| Experiment | Quantity | Paper | Measured | Goal | Status |")
    lines.append("|---|---|---|---|---|---|")
    for r in rows:
        cells = [
            r.experiment,
            f"{r.label} (`{r.key}`)" if r.key else r.label,
            fmt(r.paper, r.unit),
            fmt(r.measured, r.unit),
            r.goal or "\u2014",
            f"**{r.status}**" if r.status == SHORT else r.status,
        ]
        lines.append("| " + " | ".join(_md_cell(c) for c in cells) + " |")
    for run in runs:
        lines += ["", f"## {run.name}", ""]
        lines.append(
            f"Outputs: [`{_rel(run.out_dir, out_dir)}/`]({_rel(run.out_dir, out_dir)}/) "
            f"({run.seconds:.1f} s)."
        )
        if run.error:
            lines += ["", f"**Did not run:** {_md_cell(run.error)}"]
        if run.result is not None and run.result.notes:
            lines += ["", "Notes (where the simulation differs from the paper, and why):", ""]
            lines += [f"- {_md_cell(n)}" for n in run.result.notes]
        for fig in _figures(run):
            rel = _rel(fig, out_dir)
            if fig.suffix.lower() in _MIME:
                lines += ["", f"![{fig.stem}]({rel})"]
            else:
                lines += ["", f"Figure: [{fig.name}]({rel})"]
    return "\n".join(lines) + "\n"


# -- html ------------------------------------------------------------------------------------
_CSS = """
body { font-family: system-ui, sans-serif; max-width: 72em; margin: 2em auto; padding: 0 1em;
       color: #222; }
table { border-collapse: collapse; margin: 1em 0; }
th, td { border: 1px solid #bbb; padding: 0.3em 0.6em; text-align: left; vertical-align: top; }
th { background: #eee; }
td.num { text-align: right; font-variant-numeric: tabular-nums; }
td.met { background: #dff0d8; } td.short { background: #f8d7da; font-weight: bold; }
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
    return (
        f'<figure><img alt="{_e(fig.stem)}" src="data:{mime};base64,{data}">'
        f"<figcaption>{_e(fig.name)}</figcaption></figure>"
    )


def render_html(runs: Sequence[ExperimentRun], info: RunInfo, out_dir: str | Path) -> str:
    """The report as one self-contained HTML page (figures embedded as base64)."""
    out_dir = Path(out_dir)
    rows = headline_rows(runs)
    parts = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        "<title>wmm-assist reproduction report</title>",
        f"<style>{_CSS}</style></head><body>",
        "<h1>wmm-assist reproduction report</h1>",
        '<dl class="facts">',
    ]
    for k, v in _header_facts(runs, info):
        value = f"<code>{_e(v)}</code>" if k == "Command" else _e(v)
        parts.append(f"<dt>{_e(k)}</dt><dd>{value}</dd>")
    parts += ["</dl>", "<h2>Headline figures</h2>", f"<p>{_e(_summary(rows))}</p>"]
    parts.append(
        "<table><thead><tr><th>Experiment</th><th>Quantity</th><th>Paper</th>"
        "<th>Measured</th><th>Goal</th><th>Status</th></tr></thead><tbody>"
    )
    for r in rows:
        parts.append(
            f"<tr><td>{_e(r.experiment)}</td>"
            f"<td>{_e(r.label)}{f' <code>{_e(r.key)}</code>' if r.key else ''}</td>"
            f'<td class="num">{_e(fmt(r.paper, r.unit))}</td>'
            f'<td class="num">{_e(fmt(r.measured, r.unit))}</td>'
            f"<td>{_e(r.goal or chr(0x2014))}</td>"
            f'<td class="{r.status.replace(" ", "-")}">{_e(r.status)}</td></tr>'
        )
    parts.append("</tbody></table>")
    for run in runs:
        rel = _rel(run.out_dir, out_dir)
        parts.append(f'<h2 id="{_e(run.name)}">{_e(run.name)}</h2>')
        parts.append(f"<p>Outputs: <code>{_e(rel)}/</code> ({run.seconds:.1f} s).</p>")
        if run.error:
            parts.append(f"<p><strong>Did not run:</strong> {_e(run.error)}</p>")
        if run.result is not None and run.result.notes:
            parts.append("<p>Notes (where the simulation differs from the paper, and why):</p>")
            parts.append("<ul>" + "".join(f"<li>{_e(n)}</li>" for n in run.result.notes) + "</ul>")
        parts += [_embed(fig) for fig in _figures(run)]
    parts.append("</body></html>")
    return "\n".join(parts) + "\n"


def write_report(
    out_dir: str | Path, runs: Sequence[ExperimentRun], info: RunInfo
) -> tuple[Path, Path]:
    """Write ``report.md`` and ``report.html`` into ``out_dir``; return their paths."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    md = out_dir / "report.md"
    page = out_dir / "report.html"
    md.write_text(render_markdown(runs, info, out_dir), encoding="utf-8")
    page.write_text(render_html(runs, info, out_dir), encoding="utf-8")
    return md, page
