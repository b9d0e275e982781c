"""``legpress fit FILE:LOAD_KG ...``: R and M* from one test day's recordings."""

from __future__ import annotations

import json
import math
import pathlib
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import click

from engine import domain

if TYPE_CHECKING:
    from engine.day import DayResult


@dataclass(frozen=True)
class SetFile:
    """One recording of one set, and its load."""

    path: pathlib.Path
    load_kg: float


def parse_set(text: str) -> SetFile:
    """``FILE:LOAD_KG`` → :class:`SetFile` (the last colon separates the load)."""
    path, sep, load = text.rpartition(":")
    if not sep or not path:
        raise click.UsageError(f"'{text}' is not FILE:LOAD_KG (e.g. set1.csv:120)")
    try:
        load_kg = float(load)
    except ValueError:
        raise click.UsageError(f"the load in '{text}' is not a number of kg") from None
    if not (math.isfinite(load_kg) and load_kg > 0):
        raise click.UsageError(f"the load in '{text}' must be a positive number of kg")
    return SetFile(pathlib.Path(path), load_kg)


@click.command()
@click.argument("sets", nargs=-1, required=True, metavar="FILE:LOAD_KG...")
@click.option("--body-mass-kg", type=float, required=True, help="Athlete's body mass [kg].")
@click.option(
    "--limb-length-m",
    type=float,
    default=domain.LIMB_LENGTH_M,
    show_default=True,
    help="Thigh (= shank) length [m].",
)
@click.option(
    "--moment-arm-ratio",
    type=float,
    default=domain.MOMENT_ARM_RATIO,
    show_default=True,
    help="Knee moment arm over thigh length r/L [-].",
)
@click.option(
    "--ramp-deg",
    type=float,
    default=domain.RAMP_ANGLE_DEG,
    show_default=True,
    help="Ramp angle of the machine from the horizontal [deg].",
)
@click.option(
    "--chair-mass-kg",
    type=float,
    default=0.0,
    show_default=True,
    help="Moving mass of the machine's chair/sled [kg].",
)
@click.option(
    "--knee-deg",
    type=float,
    default=domain.KNEE_ANGLE_DEG,
    show_default=True,
    help="Inner knee angle at the start of every rep [deg].",
)
@click.option(
    "--units",
    default=None,
    help="Acceleration unit of generic CSVs whose header does not say (m/s^2 or g).",
)
@click.option(
    "--include-flagged",
    is_flag=True,
    help="Also fit reps flagged for their quality (touch-and-go and partial reps never are).",
)
@click.option("--curves", is_flag=True, help="With --json: add measured and model curves.")
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object.")
def fit(
    sets: tuple[str, ...],
    body_mass_kg: float,
    limb_length_m: float,
    moment_arm_ratio: float,
    ramp_deg: float,
    chair_mass_kg: float,
    knee_deg: float,
    units: str | None,
    include_flagged: bool,
    curves: bool,
    as_json: bool,
) -> None:
    """Fit the fast-twitch fraction R and the model 1RM M* to the reps of the sets given.

    Each FILE is a phone recording of one set at LOAD_KG. Its reps from rest are used;
    touch-and-go and partial reps never are (the model starts from rest), and reps flagged
    for their quality only with --include-flagged.
    """
    from engine.day import Body, DayLift, assess
    from engine.errors import RecordingError
    from engine.fit import MeasuredLift
    from engine.params import Machine
    from engine.signal import analyze_bytes

    set_files = [parse_set(text) for text in sets]
    machine = Machine(ramp_angle_rad=math.radians(ramp_deg), chair_mass_kg=chair_mass_kg)
    lifts: list[DayLift] = []
    per_file = []
    for set_file in set_files:
        try:
            data = set_file.path.read_bytes()
        except OSError as exc:
            raise click.UsageError(f"cannot read {set_file.path}: {exc.strerror or exc}") from None
        analysis = analyze_bytes(data, filename=set_file.path.name, units=units)
        if not analysis.reps:
            raise RecordingError(
                f"no reps found in {set_file.path.name}: {analysis.message or 'no lift in it'}"
            )
        fitted = [
            rep.fitted_by_default or (include_flagged and rep.fittable) for rep in analysis.reps
        ]
        lifts += [
            DayLift(
                MeasuredLift.from_rep(rep, set_file.load_kg, knee_deg),
                rep.mean_velocity_m_s,
                tuple(rep.flags),
            )
            for rep, keep in zip(analysis.reps, fitted, strict=True)
            if keep
        ]
        per_file.append(
            {
                "file": str(set_file.path),
                "load_kg": set_file.load_kg,
                "format": analysis.format,
                "reps": len(analysis.reps),
                "reps_fitted": sum(fitted),
                "reps_not_fitted": [
                    {"rep": i + 1, "start_kind": rep.start_kind, "flags": list(rep.flags)}
                    for i, (rep, keep) in enumerate(zip(analysis.reps, fitted, strict=True))
                    if not keep
                ],
                # velocity figures of every rep found, fitted or not
                "mean_velocity_m_s": [round(r.mean_velocity_m_s, 4) for r in analysis.reps],
            }
        )
    if not lifts:
        raise RecordingError(
            "no rep to fit: every rep found is touch-and-go or partial (never fitted: the model "
            "starts from rest) or flagged (add --include-flagged to fit those you trust)"
        )
    day = assess(lifts, Body(body_mass_kg, limb_length_m, moment_arm_ratio), machine)
    if as_json:
        payload: dict[str, Any] = day.to_json(curves=curves)
        payload["files"] = per_file
        click.echo(json.dumps(payload))
        return
    _print_summary(day, per_file)


def _print_summary(day: DayResult, per_file: list[dict[str, Any]]) -> None:
    for f in per_file:
        left_out = "".join(
            f"; rep {x['rep']} not fitted ({', '.join(_why_not(x))})" for x in f["reps_not_fitted"]
        )
        click.echo(
            f"{f['file']}: {f['reps']} rep(s) at {f['load_kg']:g} kg ({f['format']}){left_out}"
        )
    r, m, s = day.fast_fraction, day.one_rm_kg, day.one_rm_at_start_angle_kg
    click.echo(f"fast-twitch fraction R  {r.estimate:.2f}  (95 % {r.ci95[0]:.2f}-{r.ci95[1]:.2f})")
    click.echo(
        f"model 1RM M*            {m.estimate:.1f} kg  (95 % {m.ci95[0]:.1f}-{m.ci95[1]:.1f})"
    )
    click.echo(
        f"1RM from {day.start_knee_angle_deg:g} deg        {s.estimate:.1f} kg  "
        f"(95 % {s.ci95[0]:.1f}-{s.ci95[1]:.1f})"
    )
    profile = day.load_velocity_profile
    if profile is not None:
        click.echo(
            f"load-velocity 1RM       {profile.one_rm_kg:.1f} kg  (at "
            f"{profile.minimal_velocity_threshold_m_s:.2f} m/s)"
        )
    click.echo(f"residual RMS            {day.rms_residual_m_s:.3f} m/s over {day.reps_used} reps")
    click.echo(f"quality                 {day.quality}")
    click.echo(day.message)


def _why_not(rep: dict[str, Any]) -> list[str]:
    """A rep left out, in words: touch-and-go, and its flags."""
    return (["touch-and-go"] if rep["start_kind"] != "rest" else []) + rep["flags"]
