"""Synthetic test days, end to end from phone files, to check the fitter's accuracy and intervals.

Each case draws an athlete (R, M*, body mass), records sets at loads of about
50/70/85 % of M* with 1–4 reps each through the synthetic phone of
:mod:`engine.synthetic` (noise, offsets, tilt, jitter, dropped samples, touchdown
ringing, per-rep knee-angle variation), writes each set as a phone export file,
reads it back through :func:`engine.signal.analyze_bytes` and fits the reps with
:func:`engine.fit.fit_lifts` knowing only the nominal loads and knee angle. Used
by ``benchmarks/fit_accuracy.py`` and ``tests/engine/test_calibration.py``.
"""

from __future__ import annotations

import pathlib
import tempfile
import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from engine import domain
from engine.errors import LegpressError
from engine.fit import Estimate, FitResult, MeasuredLift, fit_lifts
from engine.params import Athlete, Lift, Machine
from engine.profile import load_velocity_profile
from engine.signal import analyze_bytes
from engine.simulate import one_rm_at_start_angle_kg
from engine.synthetic import PhoneArtifacts, synthesize_set, write_recording

#: Loads of a session as fractions of M* (issue 4).
SESSION_LOAD_FRACTIONS = (0.50, 0.70, 0.85)
#: Export formats the synthetic sets are written in, in turn.
CASE_FORMATS = (
    "phyphox-csv",
    "sensorlogger-accelerometer",
    "physicstoolbox-gforce",
    "sensorlog-ios",
    "generic-csv",
)


@dataclass(frozen=True)
class CaseResult:
    """One synthetic test day and its fit."""

    fast_fraction: float
    one_rm_kg: float
    body_mass_kg: float
    sample_rate_hz: float
    reps_recorded: int
    fit: FitResult | None
    error: str | None
    fit_seconds: float
    lv_one_rm_kg: float | None
    one_rm_at_start_kg: float


def run_case(rng: np.random.Generator, folder: pathlib.Path, index: int = 0) -> CaseResult:
    """Draw, record, write, read back and fit one synthetic test day."""
    R = float(rng.uniform(0.05, 0.95))
    M = float(rng.uniform(130.0, 280.0))
    body_mass = float(rng.uniform(60.0, 100.0))
    rate = float(rng.uniform(50.0, 100.0))
    athlete = Athlete(body_mass, M, R)
    machine = Machine()
    lifts: list[MeasuredLift] = []
    mean_v: list[float] = []
    recorded = 0
    for k, fraction in enumerate(SESSION_LOAD_FRACTIONS):
        load = round(fraction * M / 2.5) * 2.5
        n_reps = int(rng.integers(1, 5))
        recorded += n_reps
        artifacts = PhoneArtifacts.random(rng, sample_rate_hz=rate)
        recording = synthesize_set(
            athlete, machine, Lift(load), n_reps=n_reps, artifacts=artifacts, rng=rng
        )
        fmt = CASE_FORMATS[(index + k) % len(CASE_FORMATS)]
        path = folder / f"case{index}-{k}.csv"
        path.write_bytes(write_recording(recording, fmt))
        analysis = analyze_bytes(path.read_bytes(), filename=path.name)
        lifts += [MeasuredLift.from_rep(rep, load) for rep in analysis.reps]
        mean_v += [rep.mean_velocity_m_s for rep in analysis.reps]
    start_1rm = one_rm_at_start_angle_kg(athlete, machine, domain.KNEE_ANGLE_DEG)
    try:
        lv = load_velocity_profile([lift.load_kg for lift in lifts], mean_v).one_rm_kg
    except LegpressError:
        lv = None
    started = time.process_time()
    try:
        fit, error = fit_lifts(lifts, body_mass_kg=body_mass), None
    except LegpressError as exc:
        fit, error = None, str(exc)
    seconds = time.process_time() - started
    return CaseResult(R, M, body_mass, rate, recorded, fit, error, seconds, lv, start_1rm)


def run_cases(n: int, seed: int) -> list[CaseResult]:
    """``n`` cases from one seed, files written to a temporary folder."""
    rng = np.random.default_rng(seed)
    with tempfile.TemporaryDirectory(prefix="legpress-calibration-") as tmp:
        return [run_case(rng, pathlib.Path(tmp), i) for i in range(n)]


@dataclass(frozen=True)
class Summary:
    """Accuracy and interval coverage over cases (fitted cases only)."""

    n_cases: int
    n_fitted: int
    median_abs_one_rm_error_pct: float
    median_abs_r_error: float
    median_r_width: float
    median_one_rm_width_pct: float
    coverage_r: float
    coverage_one_rm: float
    coverage_r_half_width: float
    coverage_one_rm_half_width: float
    median_abs_lv_error_pct: float
    quality_counts: dict[str, int]
    median_fit_cpu_s: float


def summarize(cases: Sequence[CaseResult]) -> Summary:
    """Medians and coverages; ``*_half_width`` shrink each interval to half around the estimate."""
    fitted = [c for c in cases if c.fit is not None]
    if not fitted:
        raise ValueError("no case was fitted")

    def fit_of(c: CaseResult) -> FitResult:
        assert c.fit is not None  # `fitted` holds fitted cases only
        return c.fit

    def covered(c: CaseResult, which: str, scale: float) -> bool:
        est: Estimate = getattr(c.fit, which)
        truth = c.fast_fraction if which == "fast_fraction" else c.one_rm_kg
        low = est.estimate - scale * (est.estimate - est.ci95_low)
        high = est.estimate + scale * (est.ci95_high - est.estimate)
        return low <= truth <= high

    lv = [abs(c.lv_one_rm_kg / c.one_rm_at_start_kg - 1) for c in fitted if c.lv_one_rm_kg]
    quality: dict[str, int] = {}
    for c in fitted:
        quality[fit_of(c).quality] = quality.get(fit_of(c).quality, 0) + 1
    return Summary(
        n_cases=len(cases),
        n_fitted=len(fitted),
        median_abs_one_rm_error_pct=100
        * float(np.median([abs(fit_of(c).one_rm_kg.estimate / c.one_rm_kg - 1) for c in fitted])),
        median_abs_r_error=float(
            np.median([abs(fit_of(c).fast_fraction.estimate - c.fast_fraction) for c in fitted])
        ),
        median_r_width=float(np.median([fit_of(c).fast_fraction.width for c in fitted])),
        median_one_rm_width_pct=100
        * float(np.median([fit_of(c).one_rm_kg.width / c.one_rm_kg for c in fitted])),
        coverage_r=float(np.mean([covered(c, "fast_fraction", 1.0) for c in fitted])),
        coverage_one_rm=float(np.mean([covered(c, "one_rm_kg", 1.0) for c in fitted])),
        coverage_r_half_width=float(np.mean([covered(c, "fast_fraction", 0.5) for c in fitted])),
        coverage_one_rm_half_width=float(np.mean([covered(c, "one_rm_kg", 0.5) for c in fitted])),
        median_abs_lv_error_pct=100 * float(np.median(lv)) if lv else float("nan"),
        quality_counts=quality,
        median_fit_cpu_s=float(np.median([c.fit_seconds for c in fitted])),
    )
