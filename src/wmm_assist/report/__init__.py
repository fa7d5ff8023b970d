"""Figures and the reproduction report (``report.md`` + self-contained ``report.html``)."""

from .report import ExperimentRun, Row, RunInfo, headline_rows, lookup, write_metrics, write_report

__all__ = [
    "ExperimentRun",
    "Row",
    "RunInfo",
    "headline_rows",
    "lookup",
    "write_metrics",
    "write_report",
]
