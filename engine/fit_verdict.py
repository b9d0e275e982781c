"""The fit's verdict for the coach: a quality code and what would help.

Goodness of fit (issue 12, finding 2). A residual RMS threshold alone never sees a
misspecified model: the fit bends R and M* until the residual is small, and what
is left is a few hundredths of a m/s, the size of a phone's own error. What the
phone's error does not have is *a shape shared from rep to rep*: the velocity error
of an integrated, rest-anchored accelerometer is a random walk of its own in every
rep, while a model that does not describe the lifts misses every rep in the same
way (too slow early, too fast at the peak, ...). :func:`goodness_of_fit` therefore
resamples each rep's residual over its fitted window on a common normalised time
u = (t − t₀)/(t_end − t₀) ∈ [0, 1] (:data:`COHERENCE_POINTS` points), e_i(u), and
looks at their mean curve ē(u) = (1/G) Σ_i e_i(u):

- the *shared misfit* s = RMS_u ē(u) / v_peak (v_peak the median peak velocity):
  independent rep errors average out of ē as 1/√G, a model error does not. The
  fit is called poor when s exceeds :data:`SHARED_MISFIT_LIMIT` with at least
  :data:`COHERENCE_MIN_REPS` reps;
- the *coherence* C = ‖Σ_i e_i‖² / Σ_i ‖e_i‖² (reported, not judged on): the residual
  energy the reps share in units of one rep's, ≈ 1 for independent errors, up to G
  when every rep carries the same error curve.

Both are the between-rep part of a one-way functional analysis of variance of the
residual curves (Ramsay & Silverman 2005, chapter 13). They need no noise level
and no correction for autocorrelation (a white-noise χ² against the noise measured
in the rests would be wrong by the long-run factor of :mod:`engine.intervals`, 4-9
here): the reps are compared with each other. The limit is calibrated on synthetic
phone recordings, every rep at its own start angle read off its travel
(``benchmarks/fit_verdict.py``), to flag at most 5 % of well-specified fits. The
gross-misfit rule (residual RMS above :data:`POOR_FIT_RELATIVE_RMS` of the peak
velocity) is kept for curves that are not lifts at all.

What no residual can show: τ₁/τ₂ and r/L trade off against R and leave the residuals
as good as before (issue 12, finding 4); the sensitivity band
(:mod:`engine.sensitivity`) reports them instead.

References
----------
.. [1] J. O. Ramsay and B. W. Silverman, *Functional Data Analysis*, 2nd ed.,
   Springer, 2005, chapter 13 (functional analysis of variance).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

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
#: Points of normalised time on which the reps' residual curves are compared.
COHERENCE_POINTS = 32
#: Fewest reps for the coherence to judge (with two, one shared wiggle is chance).
COHERENCE_MIN_REPS = 3
#: Shared misfit (RMS of the reps' mean residual curve over the median peak velocity)
#: above this: the model misses every rep the same way. Sound synthetic phone days stay
#: below 0.004 (0.0012 median, 0 of 24 flagged); the work-consistent coupling in the truth
#: gives 0.025 (21 of 24 flagged; ``benchmarks/fit_verdict.py``).
SHARED_MISFIT_LIMIT = 0.006


@dataclass(frozen=True)
class GoodnessOfFit:
    """How well the model describes the lifts (module docstring).

    Attributes
    ----------
    shared_misfit : float
        s = RMS of the mean residual curve over the median peak velocity [-] (NaN with
        fewer than :data:`COHERENCE_MIN_REPS` reps).
    coherence : float
        C = ‖Σe_i‖²/Σ‖e_i‖² [-]: ≈ 1 for independent rep errors, up to the number of
        reps for one error shared by all (NaN with fewer than :data:`COHERENCE_MIN_REPS`).
    relative_rms : float
        Residual RMS over the median peak velocity [-].
    n_reps : int
        Reps compared.
    misfit : bool
        Whether the verdict says the model does not describe these lifts.
    """

    shared_misfit: float
    coherence: float
    relative_rms: float
    n_reps: int
    misfit: bool

    def to_dict(self) -> dict[str, Any]:
        return {
            "shared_misfit": _finite(self.shared_misfit),
            "shared_misfit_limit": SHARED_MISFIT_LIMIT,
            "coherence": _finite(self.coherence),
            "relative_rms": self.relative_rms,
            "n_reps": self.n_reps,
            "misfit": self.misfit,
        }


def _finite(x: float) -> float | None:
    return float(x) if np.isfinite(x) else None


def residual_curves(reps: Sequence[RepFit], points: int = COHERENCE_POINTS) -> np.ndarray:
    """(G, points) residuals (measured − model velocity [m/s]) of each rep over its fitted
    window, linearly resampled at ``points`` points of u = (t − t₀)/(t_end − t₀) ∈ [0, 1]."""
    u = np.linspace(0.0, 1.0, points)
    curves = []
    for rep in reps:
        n = max(int(np.searchsorted(rep.t_s, rep.fitted_until_s, side="right")), 2)
        t = rep.t_s[:n]
        e = rep.v_m_s[:n] - rep.model_v_m_s[:n]
        curves.append(np.interp(u, (t - t[0]) / (t[-1] - t[0]), e))
    return np.array(curves)


def goodness_of_fit(reps: Sequence[RepFit], rms_m_s: float) -> GoodnessOfFit:
    """Shared misfit and coherence of a fit's reps (module docstring).

    Parameters
    ----------
    reps : sequence of RepFit
        The fitted reps (measured and model velocity at the samples, fitted window).
    rms_m_s : float
        The fit's residual RMS [m/s].
    """
    peak = float(np.median([rep.v_m_s.max() for rep in reps]))
    relative = rms_m_s / peak
    if len(reps) < COHERENCE_MIN_REPS:
        return GoodnessOfFit(math.nan, math.nan, relative, len(reps), False)
    E = residual_curves(reps)
    shared = float(np.sqrt(np.mean(E.mean(axis=0) ** 2))) / peak
    total = float(np.sum(E * E))
    coherence = float(np.sum(E.sum(axis=0) ** 2) / total) if total > 0 else math.nan
    misfit = bool(shared > SHARED_MISFIT_LIMIT)
    return GoodnessOfFit(shared, coherence, relative, len(reps), misfit)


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
    worst = max(reps, key=lambda r: r.rms_residual_m_s)
    if rms_m_s > max(POOR_FIT_MIN_RMS_M_S, POOR_FIT_RELATIVE_RMS * peak):
        return "poor_fit", (
            f"Poor fit: the model misses the measured curves by {rms_m_s:.2f} m/s on average "
            f"({100 * rms_m_s / peak:.0f} % of the peak velocity; worst rep at "
            f"{worst.load_kg:g} kg), so {summary} should not be trusted. Check the load and body "
            "mass entered, that the phone lay flat on the weight stack, and that every rep was "
            "one maximal push from a still start; then record again."
        )
    goodness = goodness_of_fit(reps, rms_m_s)
    if goodness.misfit:
        return "poor_fit", (
            f"Poor fit: the model does not describe these lifts. It misses every rep the same "
            f"way (their mean misfit is {100 * goodness.shared_misfit:.1f} % of the peak "
            f"velocity, where the phone's own errors average out below "
            f"{100 * SHARED_MISFIT_LIMIT:.1f} %), so "
            f"{summary} should not be trusted. Check the load and body mass entered, the "
            "machine's ramp angle, chair mass and friction, and that every rep was one "
            "maximal push from a still start."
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
