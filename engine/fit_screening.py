"""Which reps to leave out of a fit, and the sentence that names them.

Before the fit, :func:`_screen` drops reps that hold several pushes (two reps
merged by the segmentation, or a restart); after it, :func:`_misfit_outliers`
names reps whose misfit stands far above the others' so the fit is repeated
without them (:func:`engine.fit.fit_lifts`).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from scipy.signal import find_peaks

from engine.fit_results import ExcludedRep, FitResult, MeasuredLift

#: A second velocity hump this prominent (fraction of the peak) makes a rep two pushes.
MULTI_PUSH_PROMINENCE = 0.3
#: A rep whose residual RMS exceeds this many times the median rep's is refitted without.
OUTLIER_RMS_FACTOR = 3.0
#: ... if it also exceeds this [m/s].
OUTLIER_MIN_RMS_M_S = 0.1


def _pushes(lift: MeasuredLift) -> int:
    """Number of separate velocity humps (pushes) in a rep."""
    peaks, _ = find_peaks(
        np.concatenate([[0.0], lift.v_m_s, [0.0]]),
        prominence=MULTI_PUSH_PROMINENCE * float(lift.v_m_s.max()),
    )
    return int(peaks.size)


def _screen(lifts: Sequence[MeasuredLift]) -> list[ExcludedRep]:
    """Reps that are not one push from rest (e.g. two reps merged by the segmentation)."""
    return [
        ExcludedRep(i, lift.load_kg, f"{n} pushes in one rep (reps merged or a restart)")
        for i, lift in enumerate(lifts)
        if (n := _pushes(lift)) > 1
    ]


def _exclusion_sentence(excluded: Sequence[ExcludedRep]) -> str:
    pushes = [e for e in excluded if "pushes" in e.reason]
    misfits = [e for e in excluded if "pushes" not in e.reason]
    parts = []
    if pushes:
        parts.append(f"{len(pushes)} with several pushes in one rep (merged reps or a restart)")
    if misfits:
        loads = ", ".join(f"{e.load_kg:g} kg" for e in misfits)
        parts.append(f"{len(misfits)} fitting far worse than the others ({loads})")
    n = len(excluded)
    return f"{n} rep{'s' if n > 1 else ''} left out: {'; '.join(parts)}."


def _misfit_outliers(result: FitResult) -> list[int]:
    """Indices (among the fitted reps) whose misfit stands far out from the others' (at least
    two reps are kept)."""
    rms = np.array(result.rms_residual_per_rep_m_s)
    if rms.size < 3:
        return []
    limit = max(OUTLIER_RMS_FACTOR * float(np.median(rms)), OUTLIER_MIN_RMS_M_S)
    outliers = [int(i) for i in np.flatnonzero(rms > limit)]
    return outliers if rms.size - len(outliers) >= 2 else []
