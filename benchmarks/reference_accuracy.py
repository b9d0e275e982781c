"""Accuracy of recordings -> reps on a real IMU set against a Vicon reference (issue 11, item 6).

The set: ``shared/fixtures/reference/kmove-vicon-squat-average/`` (see its README): one
person, 8 continuous squats (no rest at the bottom), a K-Move IMU at 75 Hz near shoulder
height that rotates 25-35 deg per rep, Vicon at 100 Hz on the sensor as the reference. It
is read from shared/ and never copied into the repository. ``imu.csv`` goes through
:func:`engine.signal.analyze_bytes` as a coach's upload would; found reps are matched to
the reference reps one-to-one by largest time overlap. Printed per rep: reference and
measured peak velocity, mean concentric velocity, travel, duration, start/end and the
errors; then reps found / 8, median and max |peak error| (%) and |MCV error| (m/s) against
the goals (every rep found, median |peak| <= 5 %, median |MCV| <= 0.05 m/s). A refusal or
no rep found is printed, and the run still exits 0.

    .venv/bin/python benchmarks/reference_accuracy.py
    .venv/bin/python benchmarks/reference_accuracy.py --fixture PATH
"""

from __future__ import annotations

import argparse
import json
import pathlib
import sys
from types import SimpleNamespace
from typing import Any

import numpy as np

from engine.errors import LegpressError
from engine.signal import analyze_bytes

#: The fixture, beside the repository (``/work/shared`` next to ``/work/main``).
FIXTURE = (
    pathlib.Path(__file__).resolve().parents[2]
    / "shared"
    / "fixtures"
    / "reference"
    / "kmove-vicon-squat-average"
)
#: The issue's goals on the real set.
GOALS = {"peak_median_pct": 5.0, "mcv_median_m_s": 0.05}


def _overlap(a: Any, b: Any) -> float:
    return min(a.end_s, b.end_s) - max(a.start_s, b.start_s)


def match(reference: list[Any], found: list[Any]) -> dict[int, Any]:
    """Reference rep index -> found rep, one-to-one by largest positive time overlap."""
    pairs = sorted(
        ((_overlap(r, f), i, j) for i, r in enumerate(reference) for j, f in enumerate(found)),
        reverse=True,
    )
    out: dict[int, Any] = {}
    used: set[int] = set()
    for overlap, i, j in pairs:
        if overlap > 0 and i not in out and j not in used:
            out[i] = found[j]
            used.add(j)
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fixture", type=pathlib.Path, default=FIXTURE)
    args = parser.parse_args()
    imu = args.fixture / "imu.csv"
    reference_path = args.fixture / "reference.json"
    if not imu.is_file() or not reference_path.is_file():
        print(f"reference set not found at {args.fixture}: nothing to measure")
        return 0
    meta = json.loads(reference_path.read_text())
    reference = [SimpleNamespace(**r) for r in meta["reps"]]
    n_ref = len(reference)
    print(
        f"reference accuracy: {meta.get('exercise', 'set')}, {n_ref} reps, IMU "
        f"{meta.get('imu_sample_rate_hz', '?')} Hz against Vicon "
        f"{meta.get('reference_sample_rate_hz', '?')} Hz"
    )
    data = imu.read_bytes()
    try:
        analysis = analyze_bytes(data, filename=imu.name)
    except LegpressError as exc:
        # the file states its unit as '_m_s2', which the readers may not know yet (issue 11,
        # item 1): measure the signal stage with the unit stated, as `--units` does
        print(f"refused as uploaded: {exc}")
        try:
            analysis = analyze_bytes(data, filename=imu.name, units="m/s^2")
        except LegpressError as again:
            print(f"refused with units m/s^2 stated too: {again}")
            print(f"FAIL  reps found 0 / {n_ref}")
            return 0
        print("measured with the unit stated (units='m/s^2', as `legpress analyze --units`)")
    found = list(analysis.reps)
    print(
        f"pipeline: {len(found)} reps found, format {analysis.format}, "
        f"{analysis.sample_rate_hz:.1f} Hz"
        + (f"; message: {analysis.message}" if analysis.message else "")
    )
    if not found:
        print(f"FAIL  reps found 0 / {n_ref}")
        return 0
    pairs = match(reference, found)
    heads = (
        "rep",
        "ref start-end s",
        "found start-end s",
        "peak ref",
        "meas",
        "err %",
        "MCV ref",
        "meas",
        "err m/s",
        "travel ref",
        "meas",
        "dur ref",
        "meas",
        "kind",
        "flags",
    )
    print(
        f"{heads[0]:>3} {heads[1]:>15} {heads[2]:>17} {heads[3]:>8} {heads[4]:>6} {heads[5]:>6} "
        f"{heads[6]:>7} {heads[7]:>6} {heads[8]:>7} {heads[9]:>10} {heads[10]:>6} "
        f"{heads[11]:>7} {heads[12]:>6}  {heads[13]:<12} {heads[14]}"
    )
    peak_err: list[float] = []
    mcv_err: list[float] = []
    for i, ref in enumerate(reference):
        rep = pairs.get(i)
        span = f"{ref.start_s:6.2f}-{ref.end_s:6.2f}"
        if rep is None:
            print(f"{i + 1:>3} {span:>15} {'not found':>17}")
            continue
        peak = 100 * (rep.peak_velocity_m_s - ref.peak_velocity_m_s) / ref.peak_velocity_m_s
        mcv = rep.mean_velocity_m_s - ref.mean_velocity_m_s
        peak_err.append(abs(peak))
        mcv_err.append(abs(mcv))
        print(
            f"{i + 1:>3} {span:>15} {f'{rep.start_s:6.2f}-{rep.end_s:6.2f}':>17} "
            f"{ref.peak_velocity_m_s:8.3f} {rep.peak_velocity_m_s:6.3f} {peak:+6.1f} "
            f"{ref.mean_velocity_m_s:7.3f} {rep.mean_velocity_m_s:6.3f} {mcv:+7.3f} "
            f"{ref.displacement_m:10.3f} {rep.displacement_m:6.3f} "
            f"{ref.duration_s:7.3f} {rep.duration_s:6.3f}  "
            f"{getattr(rep, 'start_kind', '?'):<12} {','.join(getattr(rep, 'flags', ())) or '-'}"
        )
    extra = len(found) - len(pairs)
    if extra:
        print(f"extra reps found (no reference rep overlaps them): {extra}")
    peak_med = float(np.median(peak_err))
    mcv_med = float(np.median(mcv_err))
    print(
        f"\nreps found {len(pairs)} / {n_ref}; |peak error| median {peak_med:.1f} %, max "
        f"{max(peak_err):.1f} %; |MCV error| median {mcv_med:.3f} m/s, max {max(mcv_err):.3f} m/s"
    )
    checks = [
        (f"every rep found ({len(pairs)} / {n_ref}, {extra} extra)", len(pairs) == n_ref),
        (
            f"median |peak error| {peak_med:.1f} % <= {GOALS['peak_median_pct']} %",
            peak_med <= GOALS["peak_median_pct"],
        ),
        (
            f"median |MCV error| {mcv_med:.3f} m/s <= {GOALS['mcv_median_m_s']} m/s",
            mcv_med <= GOALS["mcv_median_m_s"],
        ),
    ]
    for text, ok in checks:
        print(f"{'PASS' if ok else 'FAIL'}  {text}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
