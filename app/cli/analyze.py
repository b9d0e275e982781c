"""``legpress analyze FILE``: the reps of one phone recording."""

from __future__ import annotations

import json
import pathlib

import click

#: Rep fields printed, in order (JSON keys and table columns).
REP_FIELDS = (
    ("start_s", "start [s]"),
    ("end_s", "end [s]"),
    ("peak_velocity_m_s", "peak v [m/s]"),
    ("time_to_peak_s", "to peak [s]"),
    ("mean_velocity_m_s", "mean v [m/s]"),
    ("mean_propulsive_velocity_m_s", "MPV [m/s]"),
    ("duration_s", "duration [s]"),
    ("displacement_m", "travel [m]"),
)


@click.command()
@click.argument("file", type=click.Path(dir_okay=False, path_type=pathlib.Path))
@click.option(
    "--format",
    "format_name",
    default=None,
    help="Force an export format instead of detecting it (e.g. phyphox-csv).",
)
@click.option(
    "--units",
    default=None,
    help="Acceleration unit of a generic CSV whose header does not say (m/s^2 or g).",
)
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object.")
def analyze(file: pathlib.Path, format_name: str | None, units: str | None, as_json: bool) -> None:
    """Read a phone recording of a set and print each rep's concentric velocity figures."""
    from engine.recordings import FORMATS
    from engine.signal import analyze_bytes

    if format_name is not None and format_name not in FORMATS:
        raise click.UsageError(
            f"unknown format '{format_name}': choose one of {', '.join(FORMATS)}"
        )
    try:
        data = file.read_bytes()
    except OSError as exc:
        raise click.UsageError(f"cannot read {file}: {exc.strerror or exc}") from None
    result = analyze_bytes(data, filename=file.name, format=format_name, units=units)
    reps = [
        {key: round(float(getattr(rep, key)), 4) for key, _ in REP_FIELDS}
        | {
            "start_kind": rep.start_kind,
            "flags": list(rep.flags),
            "confidence": round(float(rep.confidence), 3),
            "fitted_by_default": rep.fitted_by_default,
        }
        for rep in result.reps
    ]
    if as_json:
        payload = {
            "format": result.format,
            "sample_rate_hz": round(result.sample_rate_hz, 3),
            "reps": reps,
            "message": result.message,
        }
        click.echo(json.dumps(payload))
        return
    click.echo(f"{file.name}: {result.format}, {result.sample_rate_hz:.1f} Hz, {len(reps)} rep(s)")
    if result.message:
        click.echo(result.message)
    if reps:
        _print_table(reps)


def _print_table(reps: list[dict]) -> None:
    """One row per rep: the figures, how it started, its confidence and flags; then what
    each flag shown means and which reps a fit leaves out."""
    from engine.signal import REP_FLAGS, START_KINDS

    widths = [max(len(label), 7) for _, label in REP_FIELDS]
    click.echo(
        "  ".join(
            ["rep"]
            + [f"{label:>{w}}" for (_, label), w in zip(REP_FIELDS, widths, strict=True)]
            + [f"{'start':<12}", "conf", "flags"]
        )
    )
    for i, rep in enumerate(reps, start=1):
        cells = [f"{rep[key]:>{w}.3f}" for (key, _), w in zip(REP_FIELDS, widths, strict=True)]
        start = START_KINDS.get(rep["start_kind"], rep["start_kind"])
        flags = ",".join(rep["flags"]) or "-"
        click.echo(
            "  ".join([f"{i:>3}", *cells, f"{start:<12}", f"{rep['confidence']:.2f}", flags])
        )
    for flag in sorted({flag for rep in reps for flag in rep["flags"]}):
        click.echo(f"{flag}: {REP_FLAGS.get(flag, flag)}")
    left_out = [i for i, rep in enumerate(reps, start=1) if not rep["fitted_by_default"]]
    if left_out:
        click.echo(
            f"not fitted by default: rep {', '.join(map(str, left_out))} (touch-and-go and "
            "partial reps never are: the model starts from rest; flagged reps only if included)"
        )
