"""Tuning of :func:`engine.signal.analyze` (one frozen dataclass of documented defaults)."""

from __future__ import annotations

from dataclasses import dataclass

#: Longest stack travel [m] a leg press makes in one concentric phase. The stack moves with
#: the hip, 2L(1 - cos φ₀) from the start angle φ₀ to full extension (MODEL.md, figure 4):
#: 0.41 m for L = 0.48 m (table 1) and θ₀ = 70 deg, 2L = 0.96 m from a fully bent knee
#: (φ₀ = π/2, a knee folded shut, which no athlete reaches: at the knee's deepest flexion,
#: about 30 deg inner angle, it is 0.71 m); commercial machines travel up to about 0.8 m.
#: 0.9 m is that plus about 10 % for integration error.
MAX_STROKE_M = 0.9
#: Longest time [s] a rep may reach beyond the first or the last rest (its velocity there has
#: only one zero-velocity anchor). A rep starting as the stack leaves a rest has ended by then:
#: the benchmark's concentric phases (40-95 % of 1RM) last 0.3-1.4 s, grinding reps near
#: failure up to about 3 s. Beyond it an offset error of 0.05 m/s² has drifted 0.15 m/s.
MAX_UNANCHORED_S = 3.0


@dataclass(frozen=True)
class SignalOptions:
    """Tuning of :func:`analyze` (defaults chosen with ``benchmarks/signal_accuracy.py``).

    Attributes
    ----------
    max_rate_hz : float
        Resampling rate cap [Hz]; faster recordings are resampled to this.
    cutoff_hz : float
        Low-pass cut-off of the vertical acceleration [Hz], capped at
        ``cutoff_fraction`` of the rate.
    cutoff_fraction : float
        Largest cut-off as a fraction of the sampling rate.
    rest_smooth_hz : float
        Low-pass cut-off [Hz] of the signal whose spread finds quiet stretches.
    rest_window_s : float
        Window [s] of the rolling spread.
    rest_floor_m_s2 : float
        Least spread threshold [m/s²]; the noise adds to it.
    rest_level_factor : float
        A quiet sample's rolling mean lies within this many spread thresholds
        of the still phone's level.
    still_velocity_m_s, still_window_s : float
        Inside a rest the integrated velocity stays within ``still_velocity_m_s``
        plus the noise's 3-sigma drift over ``still_window_s`` [s] (see :func:`trim_rests`).
    anchor_rest_s : float
        Shortest quiet stretch [s] from which a rest before it is checked backwards.
    anchor_between_reps : bool
        Use the rests between reps as zero-velocity anchors (True); False keeps
        only the first and the last quiet stretch, a plain drift ramp over the
        whole recording (the benchmark's baseline).
    min_rest_s : float
        Shortest quiet stretch [s] taken as a possible rest.
    rest_velocity_ratio, rest_velocity_abs_m_s : float
        A quiet stretch is a rest if the velocity integrated up to it is at most
        ``rest_velocity_abs_m_s + rest_velocity_ratio * max |v|`` of the motion before.
    min_peak_velocity_m_s, min_displacement_m, min_duration_s : float
        Smallest concentric phase counted as a rep.
    onset_fraction : float
        Rep boundaries are found where v crosses this fraction of the rep's peak.
    max_displacement_m : float
        Longest upward travel [m] of a rep, :data:`MAX_STROKE_M`; a longer one is
        set aside as not a leg press (see :func:`engine.signal.implausible`).
    max_unanchored_s : float
        Longest time [s] a rep may reach before the first or after the last rest,
        :data:`MAX_UNANCHORED_S`; a later one is set aside.
    """

    max_rate_hz: float = 500.0
    cutoff_hz: float = 12.0
    cutoff_fraction: float = 0.3
    rest_smooth_hz: float = 4.0
    rest_window_s: float = 0.2
    rest_floor_m_s2: float = 0.05
    rest_level_factor: float = 1.5
    still_velocity_m_s: float = 0.01
    still_window_s: float = 0.5
    anchor_rest_s: float = 0.6
    anchor_between_reps: bool = True
    min_rest_s: float = 0.15
    rest_velocity_ratio: float = 0.2
    rest_velocity_abs_m_s: float = 0.04
    min_peak_velocity_m_s: float = 0.08
    min_displacement_m: float = 0.04
    min_duration_s: float = 0.15
    onset_fraction: float = 0.1
    max_displacement_m: float = MAX_STROKE_M
    max_unanchored_s: float = MAX_UNANCHORED_S


DEFAULT_OPTIONS = SignalOptions()
