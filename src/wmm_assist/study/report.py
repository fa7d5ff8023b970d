"""The study report: ``report.md`` and a self-contained ``report.html`` (figures embedded as
base64 PNG), the distributions as PNG in ``figures/`` (for the Markdown), and the worst people's recordings
and figures in ``worst/``.

Contents: what was run (kind, seed and whether it is an evaluation or a tuning population,
N, backend, time), the goals with their status, the summary table, one distribution per metric
(histogram of the people, with the goal thresholds and the population statistics they name),
the failed people grouped by error, and the worst people: ranked by how many goal thresholds
their own values miss, plus the first failed person, each re-run with its recordings saved, a
figure and links to the time series.
"""

from __future__ import annotations

import base64
import html
import io
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import pyarrow.parquet as pq

from . import seeds, store
from .spec import Goal, Study
from .summary import metric_names
from .worker import run_person

_STAT_ROWS = ("n", "n_inf", "median", "p10", "p90", "p99", "min", "max")


def write_report(
    out_dir: Path,
    study: Study,
    config: dict[str, Any],
    seed: int,
    summary: dict[str, Any],
    *,
    n_worst: int = 5,
) -> tuple[Path, Path]:
    """Write ``report.md`` and ``report.html`` in ``out_dir``; returns their paths."""
    out_dir = Path(out_dir)
    results = pq.read_table(out_dir / store.RESULTS).to_pylist()
    people = {r["person"]: r for r in pq.read_table(out_dir / store.PEOPLE).to_pylist()}
    metrics = metric_names(pq.read_table(out_dir / store.RESULTS))
    worst = rank_worst(results, study.goals, n_worst)
    worst_info = [_record_worst(out_dir, study, config, seed, p, people.get(p, {})) for p in worst]
    figs = {}
    (out_dir / "figures").mkdir(exist_ok=True)
    for m in metrics:
        fig = _distribution(m, results, study, summary)
        fig.savefig(out_dir / "figures" / f"{m}.png", dpi=90)
        figs[m] = _png(fig)
    md = _markdown(study, seed, summary, metrics, figs, worst_info, results)
    page = _html(study, seed, summary, metrics, figs, worst_info, results)
    md_path, html_path = out_dir / "report.md", out_dir / "report.html"
    store.atomic_write(md_path, lambda p: p.write_text(md))
    store.atomic_write(html_path, lambda p: p.write_text(page))
    return md_path, html_path


# -- ranking ---------------------------------------------------------------------------------
def person_badness(rows: Sequence[dict[str, Any]], goals: Sequence[Goal]) -> tuple[int, int, float]:
    """(failed scenarios, goal thresholds missed, summed relative shortfall) for one person's
    rows; larger is worse. Each goal's threshold is applied to the person's own value (an
    infinite one, e.g. the target error of a step that never ended, misses by an infinite
    shortfall; NaN, undefined, is skipped)."""
    failed = sum(r["status"] != "ok" for r in rows)
    missed, shortfall = 0, 0.0
    for g in goals:
        for r in rows:
            v = r.get(g.metric)
            if r["status"] != "ok" or v is None or math.isnan(v):
                continue
            if not g.met(v):
                missed += 1
                shortfall += abs(v - g.value) / max(abs(g.value), 1e-9)
    return failed, missed, shortfall


def rank_worst(results: Sequence[dict[str, Any]], goals: Sequence[Goal], n: int) -> list[int]:
    """The ``n`` people whose own values miss the most goal thresholds (ties: the larger summed
    shortfall, then the lower index), then the first failed person (lowest index) if any: the
    failures themselves are listed by error in the report. People missing nothing are left out."""
    by_person: dict[int, list[dict[str, Any]]] = {}
    for r in results:
        by_person.setdefault(int(r["person"]), []).append(r)
    scored = [(person_badness(rows, goals), p) for p, rows in by_person.items()]
    missing = [(b, p) for b, p in scored if b[1]]
    missing.sort(key=lambda bp: (-bp[0][1], -bp[0][2], bp[1]))
    out = [p for _, p in missing[:n]]
    failed = sorted(p for b, p in scored if b[0] and p not in out)
    return out + failed[:1] if n > 0 else out


def _record_worst(out_dir, study, config, seed, person, params) -> dict[str, Any]:
    rec_dir = out_dir / "worst" / f"person_{person:07d}"
    result = run_person(study.kind, config, seed, person, record_dir=str(rec_dir))
    info: dict[str, Any] = {"person": person, "params": params, "rows": result.rows, "png": None}
    info["files"] = sorted(p.relative_to(out_dir).as_posix() for p in rec_dir.glob("*.parquet"))
    if study.figure is not None and rec_dir.is_dir():
        try:
            fig = study.figure(rec_dir, dict(result.params))
            fig.savefig(rec_dir / "figure.png", dpi=90)
            info["png"] = _png(fig)
            info["figure"] = (rec_dir / "figure.png").relative_to(out_dir).as_posix()
        except Exception as exc:  # a figure that cannot be drawn is reported, not fatal
            info["figure_error"] = f"{type(exc).__name__}: {exc}"
    return info


# -- figures ---------------------------------------------------------------------------------
def _distribution(metric: str, results, study: Study, summary: dict[str, Any]):
    from matplotlib.figure import Figure

    x = np.array([r[metric] for r in results if r["status"] == "ok"], dtype=float)
    n_inf = int(np.count_nonzero(np.isinf(x)))
    x = x[np.isfinite(x)]
    fig = Figure(figsize=(5.6, 2.8))
    ax = fig.add_subplot()
    unit = study.units.get(metric, "")
    stats = summary.get(metric, {})
    if x.size:
        # bins over the range drawn (the data and the goal lines), so that data far narrower
        # than the goals' span still shows as a bar instead of a hairline
        ends = [float(x.min()), float(x.max())]
        ends += [g.value for g in study.goals if g.metric == metric and math.isfinite(g.value)]
        lo, hi = min(ends), max(ends)
        n_bins = min(40, max(5, int(np.sqrt(x.size)) + 1))
        bins = np.linspace(lo, hi, n_bins + 1) if hi > lo else n_bins
        ax.hist(x, bins=bins, color="#7a9cc6", edgecolor="white")
    for key, style in (("median", "-"), ("p10", ":"), ("p90", ":")):
        v = stats.get(key)
        if v is not None and math.isfinite(v):
            ax.axvline(v, color="#333333", ls=style, lw=1.0, label=f"{key} {v:.3g}")
    for g in (g for g in study.goals if g.metric == metric):
        color = "#2a8a3e" if g.met(stats.get(g.stat, math.nan)) else "#c0392b"
        ax.axvline(g.value, color=color, lw=2.0, ls="--", label=f"goal {g.label()}")
    ax.set_xlabel(f"{metric} ({unit})" if unit else metric)
    ax.set_ylabel("people")
    drawn = f" ({n_inf} infinite, not drawn)" if n_inf else ""
    ax.set_title(f"{metric}: {stats.get('n', 0)} people{drawn}", fontsize=10)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=7, loc="best")
    fig.tight_layout()
    return fig


def _png(fig) -> str:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90)
    return base64.b64encode(buf.getvalue()).decode("ascii")


# -- text ------------------------------------------------------------------------------------
def _fmt(v: Any) -> str:
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:.4g}"  # nan, inf and -inf as such
    return str(v)


def _header(study: Study, seed: int, s: dict[str, Any]) -> list[str]:
    pop = seeds.population(seed)
    lines = [
        f"kind **{study.kind}**, seed **{seed}** ({pop} population"
        + (", a seed reserved for tuning" if pop == "tuning" else ", never tuned on")
        + f"), **{s['n_people']}** people, {s['n_failed_people']} failed, "
        f"backend {s.get('backend')}, {s.get('seconds', 0):.1f} s",
    ]
    if study.notes:
        lines.append(study.notes)
    return lines


def _goal_rows(s: dict[str, Any]) -> list[list[str]]:
    out = []
    for g in s.get("goals", []):
        met = {True: "met", False: "NOT met", None: "not computed"}[g["met"]]
        out.append([g["metric"], f"{g['stat']} {g['op']} {g['value']:g}", _fmt(g["actual"]), met])
    return out


def _summary_rows(s: dict[str, Any], metrics: list[str]) -> list[list[str]]:
    return [[m, *(_fmt(s[m].get(k)) for k in _STAT_ROWS)] for m in metrics]


def _failures(results) -> list[list[str]]:
    errors: dict[str, list[int]] = {}
    for r in results:
        if r["status"] == "error":
            errors.setdefault(r["error"], []).append(int(r["person"]))
    return [
        [str(len(p)), ", ".join(map(str, p[:10])) + (" ..." if len(p) > 10 else ""), e]
        for e, p in sorted(errors.items(), key=lambda kv: -len(kv[1]))
    ]


def _md_table(head: list[str], rows: list[list[str]]) -> str:
    cells = [head, ["---"] * len(head), *rows]
    return "\n".join("| " + " | ".join(c.replace("|", "/") for c in r) + " |" for r in cells)


def _worst_summary(info: dict[str, Any], goals: Sequence[Goal]) -> str:
    failed, missed, _ = person_badness(info["rows"], goals)
    missed_names = sorted(
        {
            g.metric
            for g in goals
            for r in info["rows"]
            if r["status"] == "ok"
            and isinstance(r.get(g.metric), float)
            and math.isfinite(r[g.metric])
            and not g.met(r[g.metric])
        }
    )
    text = f"{failed} failed scenario(s), {missed} goal threshold(s) missed"
    return text + (f": {', '.join(missed_names)}" if missed_names else "")


def _params_text(params: dict[str, Any]) -> str:
    return ", ".join(f"{k} = {_fmt(v)}" for k, v in params.items() if k != "person")


def _markdown(study, seed, s, metrics, figs, worst, results) -> str:
    out = [f"# Population study: {study.kind}", "", *_header(study, seed, s), ""]
    out += ["## Goals", "", _md_table(["metric", "goal", "actual", "status"], _goal_rows(s)), ""]
    out += ["## Summary", "", _md_table(["metric", *_STAT_ROWS], _summary_rows(s, metrics)), ""]
    fails = _failures(results)
    if fails:
        out += ["## Failures", "", _md_table(["people", "persons", "error"], fails), ""]
    out += ["## Worst people", ""]
    if not worst:
        out.append("No person misses a goal threshold.")
    for w in worst:
        out += [
            f"### Person {w['person']}",
            "",
            _worst_summary(w, study.goals),
            "",
            _params_text(w["params"]),
            "",
        ]
        out += [f"- [{f}]({f})" for f in w["files"]]
        if w.get("figure"):
            out += ["", f"![person {w['person']}]({w['figure']})"]
        out.append("")
    out += ["## Distributions", ""]
    out += [f"![{m}](figures/{m}.png)" for m in metrics]
    out.append("")
    return "\n".join(out)


def _html_table(head: list[str], rows: list[list[str]]) -> str:
    th = "".join(f"<th>{html.escape(h)}</th>" for h in head)
    body = "".join(
        "<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in r) + "</tr>" for r in rows
    )
    return f"<table><thead><tr>{th}</tr></thead><tbody>{body}</tbody></table>"


def _html(study, seed, s, metrics, figs, worst, results) -> str:
    def md_bold(text: str) -> str:
        parts = html.escape(text).split("**")
        return "".join(f"<b>{p}</b>" if i % 2 else p for i, p in enumerate(parts))

    body = [f"<h1>Population study: {html.escape(study.kind)}</h1>"]
    body += [f"<p>{md_bold(line)}</p>" for line in _header(study, seed, s)]
    body += ["<h2>Goals</h2>", _html_table(["metric", "goal", "actual", "status"], _goal_rows(s))]
    body += ["<h2>Summary</h2>", _html_table(["metric", *_STAT_ROWS], _summary_rows(s, metrics))]
    fails = _failures(results)
    if fails:
        body += ["<h2>Failures</h2>", _html_table(["people", "persons", "error"], fails)]
    body.append("<h2>Distributions</h2><div class='grid'>")
    body += [f"<img alt='{html.escape(m)}' src='data:image/png;base64,{figs[m]}'>" for m in metrics]
    body.append("</div><h2>Worst people</h2>")
    if not worst:
        body.append("<p>No person misses a goal threshold.</p>")
    for w in worst:
        body.append(
            f"<h3>Person {w['person']}</h3><p>{html.escape(_worst_summary(w, study.goals))}</p>"
        )
        body.append(f"<p class='small'>{html.escape(_params_text(w['params']))}</p><ul>")
        body += [f"<li><a href='{html.escape(f)}'>{html.escape(f)}</a></li>" for f in w["files"]]
        body.append("</ul>")
        if w.get("png"):
            body.append(f"<img alt='person {w['person']}' src='data:image/png;base64,{w['png']}'>")
        if w.get("figure_error"):
            body.append(f"<p>figure failed: {html.escape(w['figure_error'])}</p>")
    style = (
        "body{font-family:sans-serif;max-width:1200px;margin:auto;padding:1em}"
        "table{border-collapse:collapse;font-size:0.85em}td,th{border:1px solid #ccc;padding:2px 6px}"
        ".grid{display:flex;flex-wrap:wrap;gap:6px}.small{font-size:0.8em;color:#444}"
    )
    return (
        "<!DOCTYPE html><html><head><meta charset='utf-8'>"
        f"<title>{html.escape(study.kind)} study</title><style>{style}</style></head><body>"
        + "\n".join(body)
        + "</body></html>\n"
    )
