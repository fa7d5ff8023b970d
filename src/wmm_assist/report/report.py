"""The reproduction report: one table of the paper's headline figures beside ours, and every figure.

:func:`write_report` writes ``report.md`` (figures linked by relative path) and ``report.html``
(self-contained: inline CSS, figures embedded as base64 data URIs) for a list of
:class:`ExperimentRun`; :func:`write_metrics` writes the combined ``metrics.json`` (one object per
experiment, keyed by its command-line name). Headline keys may be dotted paths into nested
metrics (``"1kg.target_error_max_rel"``); :func:`lookup` resolves them.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from datetime import datetime
from pathlib import Path
from typing import Any

from ..experiments.base import ExperimentResult, Headline
from . import departures
from .captions import caption

MET = "met"
SHORT = "short"
INFO = "info"  # the headline has no goal check
MISSING = "missing"  # the experiment ran but did not produce this metric
NOT_RUN = "not run"  # the experiment failed or is unavailable
VARIANT_MET = "variant: as paper"  # a paper-literal variant that reaches the paper's figure
VARIANT_SHORT = "variant: differs"  # ... that does not (not a goal: the default design is)

_MIME = {".png": "image/png", ".jpg": "image/jpeg", ".jpeg": "image/jpeg", ".svg": "image/svg+xml",
         ".gif": "image/gif"}  # fmt: skip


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
    variant: bool = False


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
                    if getattr(h, "variant", False) and met is not None:
                        status = VARIANT_MET if met else VARIANT_SHORT
                    else:
                        status = INFO if met is None else (MET if met else SHORT)
            rows.append(Row(run.name, h.label, h.key, h.paper, h.unit, measured, h.goal, status,
                            getattr(h, "variant", False)))  # fmt: skip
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


def fmt_value(value: Any, unit: str = "", limit: int = 8) -> str:
    """Any metric value for a table: numbers as :func:`fmt`, lists as ``[a, b, ...]`` of
    formatted numbers (at most ``limit`` shown, then ``... (N values)``), mappings as
    ``key: value, ...``, bools as true/false, anything else as its text."""
    if isinstance(value, bool):
        return "true" if value else "false"
    number = as_number(value) if not isinstance(value, str) else None
    if number is not None:
        return fmt(number, unit)
    if isinstance(value, Mapping):
        return ", ".join(f"{k}: {fmt_value(v, '', limit)}" for k, v in value.items())
    if isinstance(value, (list, tuple)) or hasattr(value, "tolist"):
        items = list(value.tolist() if hasattr(value, "tolist") else value)
        shown = ", ".join(fmt_value(v, "", limit) for v in items[:limit])
        more = f", ... ({len(items)} values)" if len(items) > limit else ""
        return f"[{shown}{more}]" + (f" {unit}" if unit and unit != "1" else "")
    return str(value)


def _summary(rows: Sequence[Row]) -> str:
    count = {s: sum(r.status == s for r in rows) for s in (MET, SHORT, INFO, MISSING, NOT_RUN)}
    checked = count[MET] + count[SHORT]
    text = f"{count[MET]} of {checked} checked headline figures meet their goal"
    extra = [f"{count[s]} {s}" for s in (SHORT, INFO, MISSING, NOT_RUN) if count[s]]
    text += (" (" + ", ".join(extra) + ")" if extra else "") + "."
    variants = [r for r in rows if r.status in (VARIANT_MET, VARIANT_SHORT)]
    if variants:
        n = sum(r.status == VARIANT_MET for r in variants)
        text += (f" Paper-literal variants (rows marked 'variant'; not goals): {n} of "
                 f"{len(variants)} reach the paper's figure.")  # fmt: skip
    return text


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


Animations = Mapping[str, tuple[Path, str]]  # experiment -> (file, how it was drawn)


def _animation_fact(animations: Animations | None) -> list[tuple[str, str]]:
    if not animations:
        return []
    methods = sorted({m for _, m in animations.values()})
    return [("Animations", f"{len(animations)}, drawn with {' and '.join(methods)}; one "
             "animation.gif in each experiment's folder")]  # fmt: skip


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


def render_markdown(runs: Sequence[ExperimentRun], info: RunInfo, out_dir: str | Path,
                    animations: Animations | None = None) -> str:  # fmt: skip
    """The report as Markdown; figure links are relative to ``out_dir``."""
    out_dir = Path(out_dir)
    animations = animations or {}
    rows = headline_rows(runs)
    lines = ["# wmm-assist reproduction report", ""]
    lines += [f"- **{k}:** {_md_cell(v) if k != 'Command' else f'`{v}`'}" for k, v in
              _header_facts(runs, info) + _animation_fact(animations)]  # fmt: skip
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
            f"**{r.status}**" if r.status in (SHORT, VARIANT_SHORT) else r.status,
        ]
        lines.append("| " + " | ".join(_md_cell(c) for c in cells) + " |")
    lines += ["", "## Where this departs from the paper", ""]
    doc = departures.equations_doc()
    where = f"[docs/equations.md]({_rel(doc, out_dir)})" if doc else "docs/equations.md"
    lines.append(f"Each reading of the paper and each choice is explained in {where}.")
    lines.append("")
    lines += [f"- {_md_cell(item)}" for item in departures.items(rows)]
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
        figs = _figures(run)
        if run.name in animations:
            figs.append(animations[run.name][0])
        for fig in figs:
            rel = _rel(fig, out_dir)
            cap = caption(fig)
            if fig.suffix.lower() in _MIME:
                lines += ["", f"![{_md_cell(cap.title)}]({rel})"]
            else:
                lines += ["", f"Figure: [{fig.name}]({rel})"]
            lines += ["", f"*{_md_cell(cap.text())}* (`{fig.name}`)"]
    return "\n".join(lines) + "\n"


# -- html (in .html) ---------------------------------------------------------------------
def render_html(runs: Sequence[ExperimentRun], info: RunInfo, out_dir: str | Path,
                animations: Animations | None = None) -> str:  # fmt: skip
    """The report as one self-contained HTML page (see :func:`.html.render_html`)."""
    from .html import render_html as _render

    return _render(runs, info, out_dir, animations)


def write_report(
    out_dir: str | Path, runs: Sequence[ExperimentRun], info: RunInfo, *, animate: bool = True
) -> tuple[Path, Path]:
    """Write ``report.md`` and ``report.html`` into ``out_dir``; return their paths.

    With ``animate`` (default), each experiment whose recording :mod:`.animation` knows also
    gets an ``animation.gif`` in its folder, shown after its figures; a failure to animate is
    reported on the page and never stops the report.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    animations: dict[str, tuple[Path, str]] = {}
    if animate:
        animations = _animate(runs)
    md = out_dir / "report.md"
    page = out_dir / "report.html"
    md.write_text(render_markdown(runs, info, out_dir, animations), encoding="utf-8")
    page.write_text(render_html(runs, info, out_dir, animations), encoding="utf-8")
    return md, page


def _animate(runs: Sequence[ExperimentRun]) -> dict[str, tuple[Path, str]]:
    from . import animation

    series = {r.name: r.result.series for r in runs if r.result is not None}
    dirs = {r.name: r.out_dir for r in runs}
    try:
        return animation.make_animations(series, dirs)
    except Exception as exc:  # noqa: BLE001  an animation is never worth losing the report
        for r in runs:
            if r.result is not None and r.name in animation.SPECS:
                r.result.notes.append(f"animation not made ({type(exc).__name__}: {exc})")
        return {}
