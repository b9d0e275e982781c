"""Thesis figures: builders carry labelled axes with units; the CLI writes offline HTML."""

from __future__ import annotations

import pathlib
import re
import subprocess
import sys

import numpy as np
import pytest

from app.figures import FIGURES, figure_9, figure_11

LEGPRESS = pathlib.Path(sys.executable).with_name("legpress")
REMOTE_SCRIPT = re.compile(r"<script[^>]*\bsrc\s*=\s*[\"']?(https?:)?//", re.IGNORECASE)
UNIT = re.compile(r"\[(–|-|m/s|%)\]")


@pytest.mark.parametrize("number", sorted(FIGURES))
def test_every_figure_has_labelled_axes_with_units_and_data(number: int) -> None:
    fig = FIGURES[number](2)
    assert f"Figure {number}" in fig.layout.title.text
    for axis in (fig.layout.xaxis, fig.layout.yaxis):
        assert axis.title.text and UNIT.search(axis.title.text), axis.title.text
    assert len(fig.data) >= 2
    for trace in fig.data:
        assert len(trace.x) == len(trace.y) >= 2
        assert np.all(np.isfinite(np.asarray(trace.y, dtype=float)))


def test_figure_9_curves_meet_at_the_pure_compositions() -> None:
    horizontal, vertical, _ = figure_9(11).data
    assert horizontal.y[0] == pytest.approx(vertical.y[0])
    assert horizontal.y[-1] == pytest.approx(vertical.y[-1])


def test_figure_11_time_to_peak_grows_with_load_and_falls_with_R() -> None:
    traces = figure_11(3).data
    slowest, fastest = np.asarray(traces[0].y), np.asarray(traces[-1].y)
    assert np.all(np.diff(slowest) > 0) and np.all(fastest < slowest)


def test_cli_writes_standalone_html_without_remote_scripts(tmp_path: pathlib.Path) -> None:
    out = tmp_path / "figs"
    result = subprocess.run(
        [str(LEGPRESS), "figures", "--out", str(out), "--points", "2"],
        capture_output=True,
        text=True,
        check=False,
        timeout=300,
    )
    assert result.returncode == 0, result.stderr
    written = sorted(out.glob("figure_*.html"))
    assert [p.name for p in written] == sorted(f"figure_{n}.html" for n in FIGURES)
    assert result.stdout.split() == [str(out / f"figure_{n}.html") for n in FIGURES]
    for path in written:
        html = path.read_text(encoding="utf-8")
        assert REMOTE_SCRIPT.search(html) is None, path.name
        assert "Plotly.newPlot" in html and len(html) > 1_000_000  # plotly.js inlined


def test_cli_rejects_a_file_as_output_directory(tmp_path: pathlib.Path) -> None:
    target = tmp_path / "file.html"
    target.write_text("x")
    result = subprocess.run(
        [str(LEGPRESS), "figures", "--out", str(target)],
        capture_output=True,
        text=True,
        check=False,
        timeout=60,
    )
    assert result.returncode == 2
    assert len(result.stderr.strip().splitlines()) == 1
