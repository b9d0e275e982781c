"""How each rep started, and how far its figures can be trusted.

A coach meets the worst rep, not the median one, so every rep found in a
recording says how it started and carries its own quality:

- **start**: from rest (the stack still before it: the model's initial
  state, MODEL.md "Equations of motion") or touch-and-go (the lowering turned
  straight into the push);
- **anchoring**: how long the stretch between the moments of zero velocity
  (rests or turnarounds) around it is, over which the drift is removed as a line;
- **drift**: how much velocity the zero-velocity update removed over the rep,
  against its peak;
- **consistency**: its travel against the set's other reps (the stroke is
  fixed by the seat and the lock-out, so travel varies by a few per cent from
  rep to rep; a rep that travelled far less is partial or failed);
- **rotation**: without a gyroscope, how far the phone tilted from the vertical
  the integration assumes fixed;
- **clipping**: whether the accelerometer hit its range limit in the stretch
  whose velocity the rep's anchors determine.

Each check gives a score in [0, 1], 0.5 at its limit; a score below 0.5 sets
the rep's flag (:data:`engine.signal.REP_FLAGS`), and the rep's confidence is
the lowest score.
"""

from __future__ import annotations

from dataclasses import replace
from typing import TYPE_CHECKING

import numpy as np

from engine.orientation import TILT_FLAG_DEG

if TYPE_CHECKING:
    from engine.signal import Rep

#: The stack counts as still before a rep when its speed stayed below this [m/s] over
#: :data:`START_WINDOW_S` before the start; a touch-and-go rep comes out of a lowering at
#: 0.2-0.6 m/s that reaches zero only at the turnaround.
STILL_BEFORE_M_S = 0.05
#: How long before a rep's start [s] the stack must have been still for a start from rest.
START_WINDOW_S = 0.3
#: A rep that travelled less than this fraction of the set's typical travel is partial
#: (stopped short, or failed). A change of the start angle by 4 deg changes the travel by
#: about 7 % (MODEL.md: z = 2L (cos φ - cos φ₀)), so only a stopped push falls this short.
PARTIAL_FRACTION = 0.6
#: Relative deviation of the travel from the set's typical travel at which a rep is
#: inconsistent (score 0.5).
TRAVEL_LIMIT = 0.15
#: Drift removed over a rep, as a fraction of its peak velocity, at which it is flagged.
DRIFT_LIMIT = 0.05
#: Least drift [m/s] that counts: below it the noise's own random walk dominates.
DRIFT_FLOOR_M_S = 0.02
#: Longest stretch [s] between the zero-velocity anchors around a rep (a rest or a
#: turnaround before it, another after it) at which it still counts as anchored. Between
#: two anchors the drift is removed as a straight line, exact for a constant offset; over
#: a touch-and-go set of 8 reps (20 s) a slowly changing offset starts to bend it.
ANCHOR_LIMIT_S = 20.0


def start_kind(t_s: np.ndarray, v_m_s: np.ndarray, start_s: float) -> str:
    """``"rest"`` when the stack was still over :data:`START_WINDOW_S` before ``start_s``,
    ``"touch_and_go"`` otherwise."""
    lo, hi = np.searchsorted(t_s, (start_s - START_WINDOW_S, start_s))
    if hi <= lo or start_s - t_s[0] < 0.5 * START_WINDOW_S:
        return "rest"  # the recording starts with the rep: nothing says it moved before
    return "rest" if float(np.max(np.abs(v_m_s[lo:hi]))) < STILL_BEFORE_M_S else "touch_and_go"


def typical_travel_m(travels: np.ndarray) -> float:
    """The set's typical travel [m]: the median of the largest group of reps whose travels
    agree with one of them within :data:`TRAVEL_LIMIT`, among the reps too long to be
    partial reps of the longest one (:data:`PARTIAL_FRACTION`); the longer group where two
    are as large.

    The stroke is fixed by the seat and the lock-out, so the whole reps of a set agree
    within a few per cent (start angle and fatigue change a rep's travel by under 10 %),
    and a rep off by more stands apart either way: a partial rep falls short, a rep merged
    with its lowering or carried by drift travels further. Reps shorter than a partial
    rep's limit of the longest may be its partial reps, however many agree (a set ending
    in failed reps); reps longer than that are not, and where more of them agree than
    with the longest, the longest is the rep that overran. Before, the reps within 75 % of
    the longest one were the whole ones: a single rep run 40 % long then set the typical
    travel and flagged the set's right reps instead of itself.
    """
    if travels.size == 0:
        return 0.0
    whole = travels[travels >= PARTIAL_FRACTION * travels.max()]
    agree = np.abs(whole[None, :] / whole[:, None] - 1.0) <= TRAVEL_LIMIT
    size = agree.sum(axis=1)
    largest = np.flatnonzero(size == size.max())
    centre = largest[np.argmax(whole[largest])]
    return float(np.median(whole[agree[centre]]))


def assess(
    reps: list[Rep],
    t_s: np.ndarray,
    v_m_s: np.ndarray,
    v_raw_m_s: np.ndarray,
    anchors: list[tuple[int, int]],
    clipped_s: np.ndarray | None = None,
    turned_deg: list[float] | None = None,
) -> list[Rep]:
    """The reps with their start kind, flags and confidence.

    Parameters
    ----------
    reps : list of Rep
        The recording's reps in time order.
    t_s, v_m_s, v_raw_m_s : numpy.ndarray
        The velocity's times [s], the anchored velocity and the velocity as
        integrated [m/s].
    anchors : list of (int, int)
        Zero-velocity anchors (rests or turnarounds) as index ranges into ``t_s``.
    clipped_s : numpy.ndarray, optional
        Times [s] of samples at the accelerometer's range limit.
    turned_deg : list of float, optional
        Per rep, the largest tilt [deg] of the phone from the fixed vertical, where
        no gyroscope could follow it (:func:`engine.orientation.tilt_without_gyro`).
    """
    travels = np.array([rep.displacement_m for rep in reps])
    typical = typical_travel_m(travels)
    drift = v_raw_m_s - v_m_s
    anchor_lo = np.array([t_s[a] for a, _ in anchors]) if anchors else np.zeros(0)
    anchor_hi = np.array([t_s[b - 1] for _, b in anchors]) if anchors else np.zeros(0)
    clipped = clipped_s if clipped_s is not None else np.zeros(0)
    assessed = []
    for k, rep in enumerate(reps):
        scores: dict[str, float] = {}
        if turned_deg is not None:
            scores["rotation"] = _score(turned_deg[k], TILT_FLAG_DEG)
        deviation = rep.displacement_m / typical - 1.0 if typical > 0 else 0.0
        if rep.displacement_m < PARTIAL_FRACTION * typical:
            scores["partial"] = 0.0
        else:
            scores["inconsistent"] = _score(abs(deviation), TRAVEL_LIMIT)
        removed = abs(_at(t_s, drift, rep.end_s) - _at(t_s, drift, rep.start_s))
        if removed > DRIFT_FLOOR_M_S:
            scores["drift"] = _score(removed / rep.peak_velocity_m_s, DRIFT_LIMIT)
        before = anchor_hi[anchor_hi <= rep.start_s + 1e-9]
        after = anchor_lo[anchor_lo >= rep.end_s - 1e-9]
        span_lo = before[-1] if before.size else -np.inf
        span_hi = after[0] if after.size else np.inf
        scores["unanchored"] = _score(span_hi - span_lo, ANCHOR_LIMIT_S)
        if np.any((clipped >= span_lo) & (clipped <= span_hi)):
            scores["clipped"] = 0.0
        flags = tuple(name for name, score in scores.items() if score < 0.5)
        assessed.append(
            replace(
                rep,
                start_kind=start_kind(t_s, v_m_s, rep.start_s),
                flags=flags,
                confidence=round(float(min(scores.values(), default=1.0)), 3),
            )
        )
    return assessed


def _score(value: float, limit: float) -> float:
    """1 at 0, 0.5 at ``limit``, falling towards 0 beyond it."""
    if not np.isfinite(value):
        return 0.0
    return float(1.0 / (1.0 + (value / limit) ** 2))


def _at(t_s: np.ndarray, x: np.ndarray, time_s: float) -> float:
    return float(np.interp(time_s, t_s, x))


def clipped_times(
    t_s: np.ndarray, acc_m_s2: np.ndarray, *, min_count: int = 3, min_level_m_s2: float = 14.0
) -> np.ndarray:
    """Times [s] of samples where an axis sits at the accelerometer's range limit.

    A saturated axis repeats its extreme value exactly, however briefly it is
    driven past it (a touchdown's ringing clips single samples): an axis whose
    largest (or smallest) value occurs in at least ``min_count`` samples, and
    lies beyond ``min_level_m_s2`` (a phone's ranges are ±2, 4, 8 or 16 g; 1.4 g
    at least, so a still axis reading g is never taken for one), clipped there.
    """
    hits = np.zeros(t_s.size, dtype=bool)
    for axis in acc_m_s2.T:
        for extreme in (axis.max(), axis.min()):
            if abs(extreme) < min_level_m_s2:
                continue
            at = axis == extreme
            if at.sum() >= min_count:
                hits |= at
    return t_s[hits]
