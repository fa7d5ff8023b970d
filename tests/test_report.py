"""Reproduction report: table rows met / short / info / missing / not run, dotted keys, files."""

import base64
import json
import struct
import zlib
from datetime import UTC, datetime
from pathlib import Path

import pytest

from wmm_assist.experiments.base import ExperimentResult, Headline
from wmm_assist.report.report import (
    INFO,
    MET,
    MISSING,
    NOT_RUN,
    SHORT,
    ExperimentRun,
    RunInfo,
    flatten,
    fmt,
    headline_rows,
    lookup,
    write_metrics,
    write_report,
)


def tiny_png(path: Path, rgb=(255, 0, 0)) -> Path:
    """A valid 1x1 PNG, written by hand (no imaging library needed)."""

    def chunk(kind: bytes, data: bytes) -> bytes:
        body = kind + data
        return struct.pack(">I", len(data)) + body + struct.pack(">I", zlib.crc32(body))

    raw = b"\x00" + bytes(rgb)
    png = (
        b"\x89PNG\r\n\x1a\n"
        + chunk(b"IHDR", struct.pack(">IIBBBBB", 1, 1, 8, 2, 0, 0, 0))
        + chunk(b"IDAT", zlib.compress(raw))
        + chunk(b"IEND", b"")
    )
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(png)
    return path


HEADLINES = (
    Headline("speed_rmse", "speed RMSE", 0.05, "m/s", "<= 0.06", lambda v: v <= 0.06),
    Headline("gain_ratio", "gain ratio", 0.575, "1", ">= 0.575", lambda v: v >= 0.575),
    Headline("1kg.err_rel", "error at 1 kg", 0.02, "1", "<= 0.05", lambda v: v <= 0.05),
    Headline("2kg.err_rel", "error at 2 kg", 0.03, "1", "<= 0.05", lambda v: v <= 0.05),
    Headline("duration", "duration", None, "s", "", None),
    Headline("absent", "absent metric", 1.0, "1", "> 0", lambda v: v > 0),
)


@pytest.fixture
def runs(tmp_path):
    out_a = tmp_path / "alpha"
    fig = tiny_png(out_a / "speed.png")
    metrics = {
        "speed_rmse": 0.04,  # met
        "gain_ratio": 0.5,  # short
        "1kg": {"err_rel": 0.01},  # met (nested)
        "2kg": {"err_rel": 0.2},  # short (nested)
        "duration": 12.5,  # info
    }
    res = ExperimentResult(
        "alpha", metrics, figures=[fig], notes=["friction is | not modelled <b>"]
    )
    ok = ExperimentRun("alpha", HEADLINES, res, out_a, 3.25)
    bad = ExperimentRun(
        "beta",
        (Headline("x", "x value", 1.0, "N", "> 0", lambda v: v > 0),),
        None,
        tmp_path / "beta",
        0.5,
        error="experiment 'beta' is not available",
    )
    gone = ExperimentRun("gamma", (), None, tmp_path / "gamma", 0.0, error="not installed")
    return [ok, bad, gone]


INFO_ = RunInfo(
    "wmm-assist reproduce --quick",
    "0.1.0",
    datetime(2025, 1, 2, 3, 4, 5, tzinfo=UTC),
    3.75,
    quick=True,
)


def test_rows_classify_met_short_info_missing_not_run(runs):
    rows = headline_rows(runs)
    status = {(r.experiment, r.key): r.status for r in rows}
    assert status == {
        ("alpha", "speed_rmse"): MET,
        ("alpha", "gain_ratio"): SHORT,
        ("alpha", "1kg.err_rel"): MET,
        ("alpha", "2kg.err_rel"): SHORT,
        ("alpha", "duration"): INFO,
        ("alpha", "absent"): MISSING,
        ("beta", "x"): NOT_RUN,
        ("gamma", ""): NOT_RUN,  # no headlines known: one placeholder row
    }
    measured = {r.key: r.measured for r in rows if r.experiment == "alpha"}
    assert measured["2kg.err_rel"] == 0.2 and measured["absent"] is None


def test_lookup_dotted_and_literal_keys():
    m = {"a.b": 1, "a": {"b": 2, "c": {"d": 3}}, "1.5kg": {"err": 4}}
    assert lookup(m, "a.b") == 1  # the literal key wins
    assert lookup(m, "a.c.d") == 3
    assert lookup(m, "1.5kg.err") == 4  # a key holding a dot still resolves
    with pytest.raises(KeyError):
        lookup(m, "a.c.e")
    assert flatten({"a": {"b": 1, "c": {"d": 2}}, "e": 3}) == {"a.b": 1, "a.c.d": 2, "e": 3}


def test_non_finite_measured_is_short_not_met():
    h = Headline("v", "v", 1.0, "1", "> 0", lambda v: v > 0)
    res = ExperimentResult("n", {"v": float("nan")})
    (row,) = headline_rows([ExperimentRun("n", (h,), res, Path("."), 0.0)])
    assert row.status == SHORT


def test_markdown_has_one_table_with_rows_and_facts(runs, tmp_path):
    md_path, html_path = write_report(tmp_path, runs, INFO_)
    md = md_path.read_text()
    table = [ln for ln in md.splitlines() if ln.startswith("|")]
    assert len(table) == 2 + 8  # header, rule, seven headline rows, one placeholder
    assert sum(ln.startswith("|---") for ln in md.splitlines()) == 1  # ONE table
    row = next(ln for ln in table if "gain_ratio" in ln)
    assert "**short**" in row and "0.575" in row and "0.5" in row
    assert "| met |" in next(ln for ln in table if "1kg.err_rel" in ln)
    assert "not run" in next(ln for ln in table if "x value" in ln)
    assert "`wmm-assist reproduce --quick`" in md
    assert "0.1.0" in md and "2025-01-02T03:04:05+00:00" in md and "3.8 s" in md
    assert "alpha 3.2 s" in md or "alpha 3.3 s" in md
    assert "friction is \\| not modelled" in md  # notes kept, pipes escaped
    assert "![speed](alpha/speed.png)" in md
    assert "Did not run:** experiment 'beta' is not available" in md
    assert "2 of 4 checked headline figures meet their goal" in md


def test_html_is_self_contained_with_embedded_png(runs, tmp_path):
    _, html_path = write_report(tmp_path, runs, INFO_)
    page = html_path.read_text()
    assert page.count("<table>") == 1
    png = (tmp_path / "alpha" / "speed.png").read_bytes()
    assert f"data:image/png;base64,{base64.b64encode(png).decode()}" in page
    assert 'speed.png"' not in page.replace('alt="speed"', "")  # no src link to the file
    assert "&lt;b&gt;" in page and "<b>" not in page  # notes are escaped
    assert page.count('class="short"') == 2 and page.count('class="met"') == 2
    assert page.count('class="not-run"') == 2 and 'class="missing"' in page


def test_combined_metrics_keyed_by_experiment(runs, tmp_path):
    path = write_metrics(tmp_path, runs)
    data = json.loads(path.read_text())
    assert list(data) == ["alpha"]  # beta did not run
    assert data["alpha"]["2kg"]["err_rel"] == 0.2


@pytest.mark.parametrize(
    ("value", "unit", "text"),
    [
        (None, "m", "\u2014"),
        (0.5, "m/s", "0.5 m/s"),
        (1.23456e-5, "", "1.235e-05"),
        (2.0, "1", "2"),
    ],
)
def test_fmt(value, unit, text):
    assert fmt(value, unit) == text


# -- issue 18: variants, captions, departures, readable values --------------------------------
def test_paper_literal_variant_has_its_own_verdict_and_is_not_a_goal(tmp_path):
    from wmm_assist.report.report import VARIANT_MET, VARIANT_SHORT, render_markdown

    heads = (
        Headline("a", "default design", 0.15, "s", "<= 0.15", lambda v: v <= 0.15),
        Headline("b", "paper-literal: barrier alone", 0.15, "s", "<= 0.15 (paper)",
                 lambda v: v <= 0.15, variant=True),
        Headline("c", "paper-literal: other", 0.15, "s", "<= 0.15 (paper)",
                 lambda v: v <= 0.15, variant=True),
    )  # fmt: skip
    res = ExperimentResult("e", {"a": 0.04, "b": 1.46, "c": 0.1})
    run = ExperimentRun("e", heads, res, tmp_path, 1.0)
    rows = headline_rows([run])
    assert [r.status for r in rows] == ["met", VARIANT_SHORT, VARIANT_MET]
    info = RunInfo("wmm-assist reproduce", "0", datetime(2026, 1, 1, tzinfo=UTC), 1.0)
    md = render_markdown([run], info, tmp_path)
    assert "1 of 1 checked headline figures meet their goal." in md
    assert "variants (rows marked 'variant'; not goals): 1 of 2 reach" in md
    assert "## Where this departs from the paper" in md and "docs/equations.md" in md
    assert "barrier alone = 1.46 s misses the paper's 0.15 s" in md


def test_captions_name_the_paper_figure_and_what_to_look_for():
    from wmm_assist.report.captions import CAPTIONS, caption

    for stem in ("fig8_attractors", "fig13_joint_torques", "fig16_lift_lower", "fig19_forces"):
        c = caption(Path(f"x/{stem}.png"))
        assert c.paper.startswith("Fig ") and c.look_for and c.paper in c.text()
    assert "ill-conditioned" in CAPTIONS["fig16_lift_lower"].look_for
    assert "|dz|" in CAPTIONS["fig19_forces"].shows
    assert caption("new_plot.png").title == "new plot"


def test_fmt_value_is_readable():
    from wmm_assist.report.report import fmt_value

    assert fmt_value([0.12345678901234567, 2.0]) == "[0.1235, 2]"
    assert fmt_value(list(range(12))) == "[0, 1, 2, 3, 4, 5, 6, 7, ... (12 values)]"
    assert fmt_value({"a": 0.30000000000000004, "b": True}) == "a: 0.3, b: true"
    assert fmt_value("text") == "text" and fmt_value(1e-9, "m") == "1.000e-09 m"
