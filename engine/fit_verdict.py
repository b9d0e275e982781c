"""The fit's verdict for the coach: a quality code and what would help."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from engine.fit_problem import _Setup
from engine.fit_results import Estimate, MeasuredLift, Quality, RepFit

#: R's 95 % interval wider than this: "R not determined by these lifts".
R_UNDETERMINED_WIDTH = 0.5
#: Residual RMS above this fraction of the median peak velocity is a poor fit.
POOR_FIT_RELATIVE_RMS = 0.12
#: ... and above this absolute level [m/s] (below it, any shape fits well enough).
POOR_FIT_MIN_RMS_M_S = 0.05
#: Loads as fractions of M* that make a well-spread session (the accuracy benchmark's).
SUGGESTED_LOAD_FRACTIONS = (0.50, 0.70, 0.85)


def assess(
    fast: Estimate,
    strength: Estimate,
    rms_m_s: float,
    lifts: Sequence[MeasuredLift],
    setup: _Setup,
    reps: Sequence[RepFit],
) -> tuple[Quality, str]:
    """Quality code and the coach's sentence."""
    peak = float(np.median([lift.v_m_s.max() for lift in lifts]))
    n_loads = len({lift.load_kg for lift in lifts})
    summary = (
        f"fast-twitch fraction {fast.estimate:.2f} (95 % interval {fast.ci95_low:.2f}–"
        f"{fast.ci95_high:.2f}), model 1RM {strength.estimate:.0f} kg "
        f"({strength.ci95_low:.0f}–{strength.ci95_high:.0f} kg), from {len(lifts)} "
        f"rep{'s' if len(lifts) != 1 else ''} at {n_loads} load{'s' if n_loads != 1 else ''}"
    )
    if rms_m_s > max(POOR_FIT_MIN_RMS_M_S, POOR_FIT_RELATIVE_RMS * peak):
        worst = max(reps, key=lambda r: r.rms_residual_m_s)
        return "poor_fit", (
            f"Poor fit: the model misses the measured curves by {rms_m_s:.2f} m/s on average "
            f"({100 * rms_m_s / peak:.0f} % of the peak velocity; worst rep at "
            f"{worst.load_kg:g} kg), so {summary} should not be trusted. Check the load and body "
            "mass entered, that the phone lay flat on the weight stack, and that every rep was "
            "one maximal push from a still start; then record again."
        )
    if fast.width > R_UNDETERMINED_WIDTH:
        return "r_undetermined", (
            f"R not determined by these lifts: {summary}. The curves fit, but a lower "
            "fast-twitch fraction with a higher 1RM fits them almost as well. "
            + _what_would_help(lifts, strength.estimate)
        )
    return "good", f"Good fit: {summary}."


def _what_would_help(lifts: Sequence[MeasuredLift], one_rm_kg: float) -> str:
    fractions = sorted({lift.load_kg / one_rm_kg for lift in lifts})
    wanted = [
        f for f in SUGGESTED_LOAD_FRACTIONS if all(abs(f - have) > 0.08 for have in fractions)
    ]
    if not wanted:
        heavy = round(0.92 * one_rm_kg / 2.5) * 2.5
        if max(fractions) < 0.9:
            return (
                f"A heavier set (2–3 maximal reps at about {heavy:g} kg, 92 % of the model 1RM) "
                "would separate them best; more reps at each load also help."
            )
        return "More reps at each load (3 or more) would narrow it."
    kg = ", ".join(f"{round(f * one_rm_kg / 2.5) * 2.5:g} kg" for f in wanted)
    which = "another load" if len(wanted) == 1 else "other loads"
    return (
        f"Add {which}: a set of 2–3 maximal reps at about {kg} "
        f"({', '.join(f'{100 * f:.0f} %' for f in wanted)} of the model 1RM)."
    )
