"""``legpress fit FILE:LOAD_KG ...``: R and M* from one test day's recordings."""

from __future__ import annotations

import json
import math
import pathlib
from dataclasses import dataclass
from typing import Any

import click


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
    default=0.48,
    show_default=True,
    help="Thigh (= shank) length [m].",
)
@click.option(
    "--moment-arm-ratio",
    type=float,
    default=0.075,
    show_default=True,
    help="Knee moment arm over limb length r/L [-].",
)
@click.option(
    "--ramp-deg",
    type=float,
    default=30.0,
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
    default=70.0,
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
    from app.services.verdict import judge
    from engine.errors import RecordingError
    from engine.fit import MeasuredLift, fit_lifts
    from engine.params import Machine
    from engine.signal import analyze_bytes

    set_files = [parse_set(text) for text in sets]
    machine = Machine(ramp_angle_rad=math.radians(ramp_deg), chair_mass_kg=chair_mass_kg)
    lifts, mean_velocities, per_file, lift_flags = [], [], [], []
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
        used = [rep for rep, keep in zip(analysis.reps, fitted, strict=True) if keep]
        lifts += [MeasuredLift.from_rep(rep, set_file.load_kg, knee_deg) for rep in used]
        mean_velocities += [rep.mean_velocity_m_s for rep in used]
        lift_flags += [rep.flags for rep in used]
        per_file.append(
            {
                "file": str(set_file.path),
                "load_kg": set_file.load_kg,
                "format": analysis.format,
                "reps": len(analysis.reps),
                "reps_fitted": len(used),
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
    result = fit_lifts(
        lifts,
        body_mass_kg=body_mass_kg,
        limb_length_m=limb_length_m,
        moment_arm_ratio=moment_arm_ratio,
        machine=machine,
    )
    profile = _load_velocity(lifts, mean_velocities, result)
    quality, message = judge(result, lift_flags)
    if as_json:
        payload: dict[str, Any] = result.to_dict(curves=curves)
        payload["quality"], payload["message"] = quality, message
        payload["files"] = per_file
        payload["load_velocity_profile"] = profile
        click.echo(json.dumps(payload))
        return
    _print_summary(result, per_file, profile, quality, message)


def _load_velocity(lifts, mean_velocities, result) -> dict[str, Any] | None:
    """The coaches' load-velocity 1RM on the reps the fit used (None with one load)."""
    from engine.errors import FitError
    from engine.profile import load_velocity_profile

    excluded = {e.index for e in result.excluded}
    used = [i for i in range(len(lifts)) if i not in excluded]
    try:
        return load_velocity_profile(
            [lifts[i].load_kg for i in used], [mean_velocities[i] for i in used]
        ).to_dict()
    except FitError:
        return None


def _print_summary(result, per_file, profile, quality: str, message: str) -> None:
    r, m, s = result.fast_fraction, result.one_rm_kg, result.one_rm_at_start_angle_kg
    for f in per_file:
        left_out = "".join(
            f"; rep {x['rep']} not fitted ({', '.join(_why_not(x))})" for x in f["reps_not_fitted"]
        )
        click.echo(
            f"{f['file']}: {f['reps']} rep(s) at {f['load_kg']:g} kg ({f['format']}){left_out}"
        )
    click.echo(
        f"fast-twitch fraction R  {r.estimate:.2f}  (95 % {r.ci95_low:.2f}-{r.ci95_high:.2f})"
    )
    click.echo(
        f"model 1RM M*            {m.estimate:.1f} kg  (95 % {m.ci95_low:.1f}-{m.ci95_high:.1f})"
    )
    click.echo(
        f"1RM from {result.start_knee_angle_deg:g} deg        {s.estimate:.1f} kg  "
        f"(95 % {s.ci95_low:.1f}-{s.ci95_high:.1f})"
    )
    if profile is not None:
        click.echo(
            f"load-velocity 1RM       {profile['one_rm_kg']:.1f} kg  (at "
            f"{profile['minimal_velocity_threshold_m_s']:.2f} m/s)"
        )
    click.echo(
        f"residual RMS            {result.rms_residual_m_s:.3f} m/s over {result.reps_used} reps"
    )
    click.echo(f"quality                 {quality}")
    click.echo(message)


def _why_not(rep: dict[str, Any]) -> list[str]:
    """A rep left out, in words: touch-and-go, and its flags."""
    return (["touch-and-go"] if rep["start_kind"] != "rest" else []) + rep["flags"]
