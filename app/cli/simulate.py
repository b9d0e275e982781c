"""``legpress simulate``: one lift of the thesis' model (issue 2, item 5)."""

from __future__ import annotations

import click

from engine import domain


@click.command("simulate")
@click.option("--body-mass-kg", type=float, required=True, help="Athlete body mass BM [kg].")
@click.option("--load-kg", type=float, required=True, help="Weight-stack mass M_w [kg].")
@click.option(
    "--one-rm-kg", type=float, required=True, help="Model 1RM M* (from the fully bent knee) [kg]."
)
@click.option("--fast-fraction", type=float, required=True, help="Fast-twitch fraction R, 0-1.")
@click.option(
    "--limb-length-m",
    type=float,
    default=domain.LIMB_LENGTH_M,
    show_default=True,
    help="Thigh (= shank) length L [m].",
)
@click.option(
    "--ramp-deg",
    type=float,
    default=domain.RAMP_ANGLE_DEG,
    show_default=True,
    help="Ramp angle γ [°].",
)
@click.option(
    "--knee-deg",
    type=float,
    default=domain.KNEE_ANGLE_DEG,
    show_default=True,
    help="Start inner knee angle [°].",
)
@click.option("--chair-mass-kg", type=float, default=0.0, show_default=True, help="M_c [kg].")
@click.option(
    "--moment-arm-ratio",
    type=float,
    default=domain.MOMENT_ARM_RATIO,
    show_default=True,
    help="r/L.",
)
@click.option(
    "--coupling",
    type=click.Choice(["thesis", "work-consistent"]),
    default="thesis",
    show_default=True,
    help="Kinetics coupling ṽ = −G φ̇ (thesis) or −2G φ̇ (power-balanced).",
)
@click.option("--json", "as_json", is_flag=True, help="Print one JSON object.")
def simulate(
    body_mass_kg: float,
    load_kg: float,
    one_rm_kg: float,
    fast_fraction: float,
    limb_length_m: float,
    ramp_deg: float,
    knee_deg: float,
    chair_mass_kg: float,
    moment_arm_ratio: float,
    coupling: str,
    as_json: bool,
) -> None:
    """Simulate one leg-press lift and print its velocity curve and metrics."""
    import json
    import math

    from engine.params import Athlete, Lift, Machine
    from engine.simulate import one_rm_at_start_angle_kg
    from engine.simulate import simulate as run

    athlete = Athlete(
        body_mass_kg=body_mass_kg,
        one_rm_kg=one_rm_kg,
        fast_fraction=fast_fraction,
        limb_length_m=limb_length_m,
        moment_arm_ratio=moment_arm_ratio,
    )
    machine = Machine(ramp_angle_rad=math.radians(ramp_deg), chair_mass_kg=chair_mass_kg)
    lift = Lift(load_kg=load_kg, knee_angle_deg=knee_deg)
    traj = run(athlete, machine, lift, coupling=coupling)
    m = traj.metrics
    one_rm_start = one_rm_at_start_angle_kg(athlete, machine, knee_deg)
    if as_json:
        out = {
            "t_s": [round(x, 6) for x in traj.t_s.tolist()],
            "v_m_s": [round(x, 6) for x in traj.v_m_s.tolist()],
            "z_m": [round(x, 6) for x in traj.z_m.tolist()],
            "force": [round(x, 6) for x in traj.force.tolist()],
            "peak_velocity_m_s": m.peak_velocity_m_s,
            "time_to_peak_s": m.time_to_peak_s,
            "duration_s": m.duration_s,
            "mean_velocity_m_s": m.mean_velocity_m_s,
            "displacement_m": m.displacement_m,
            "end_reason": traj.end_reason,
            "one_rm_at_start_kg": one_rm_start,
            "coupling": coupling,
        }
        click.echo(json.dumps(out, allow_nan=False))
        return
    click.echo(
        f"Lift of {load_kg:g} kg by a {body_mass_kg:g} kg athlete "
        f"(M* = {one_rm_kg:g} kg, R = {fast_fraction:g}, start knee angle {knee_deg:g}°)\n"
        f"  peak velocity      {m.peak_velocity_m_s:.3f} m/s at {m.time_to_peak_s:.3f} s\n"
        f"  mean velocity      {m.mean_velocity_m_s:.3f} m/s\n"
        f"  duration           {m.duration_s:.3f} s ({traj.end_reason})\n"
        f"  displacement       {m.displacement_m:.3f} m\n"
        f"  1RM at start angle {one_rm_start:.1f} kg (M* is defined at the fully bent knee)"
    )
