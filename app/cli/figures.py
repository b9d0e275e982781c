"""``legpress figures``: the thesis' model figures as standalone HTML (issue 2, item 6)."""

from __future__ import annotations

import pathlib

import click


@click.command("figures")
@click.option(
    "--out",
    "out_dir",
    type=click.Path(file_okay=False, path_type=pathlib.Path),
    required=True,
    help="Directory for figure_5.html ... figure_15.html (created if missing).",
)
@click.option(
    "--points",
    type=click.IntRange(min=2, max=200),
    default=None,
    help="Curves/points per figure (fewer is quicker); default: each figure's own.",
)
def figures(out_dir: pathlib.Path, points: int | None) -> None:
    """Write the thesis' figures 5, 6, 9, 10, 11, 14 and 15, with plotly.js embedded."""
    from app.figures import write_figures

    if out_dir.exists() and not out_dir.is_dir():
        raise click.UsageError(f"--out {out_dir} exists and is not a directory")
    for path in write_figures(out_dir, points):
        click.echo(str(path))
