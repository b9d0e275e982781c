"""Accuracy of recordings -> reps, against the forward model's truth (issue 3, item 3).

Synthetic sets (several athletes, loads 40-95 % of the 1RM at the start
angle, 1-6 reps, pauses at the top) pass through phone artifacts (tilt up to
30 deg, offsets up to 0.1 m/s^2, white noise 0.03-0.2 m/s^2, 50/100/200 Hz,
timestamp jitter, dropped samples, touchdown ringing), are written in every
export format, read back and analysed. Printed per format: rep count exact
(% of recordings), median |peak velocity error| (%), median |mean concentric
velocity error| (m/s), median |time-to-peak error| (s). The baseline in the
same run is the same pipeline without zero-velocity updates between reps:
velocity zero only in the first and last rest, the drift removed as one ramp
over the whole recording (what plain integration with a detrend gives).

    .venv/bin/python benchmarks/signal_accuracy.py          # ~1-2 min
    .venv/bin/python benchmarks/signal_accuracy.py --full   # 10x the sets
"""

from __future__ import annotations

import argparse
import time
from collections import defaultdict
from dataclasses import dataclass

import numpy as np

from engine.errors import LegpressError
from engine.params import Athlete, Lift, Machine
from engine.recordings import read_recording
from engine.signal import analyze
from engine.simulate import one_rm_at_start_angle_kg
from engine.synthetic import PhoneArtifacts, SyntheticSet, synthesize_set
from engine.synthetic_writers import PHYPHOX_DIALECTS, write_recording

GOALS = {"count": 98.0, "peak": 3.0, "mean": 0.02, "ttp": 0.03}

#: (label, format, writer options) cycled per set for the formats with variants.
VARIANTS: dict[str, list[dict[str, object]]] = {
    "phyphox-csv": [
        *({"separator": s, "decimal": d} for s, d in PHYPHOX_DIALECTS),
        {"resaved": True},
        {"gravity": False},
    ],
    "phyphox-zip": [{"gravity": True}, {"gravity": False}],
    "sensorlogger-accelerometer": [{"header": True}, {"header": False}],
    "sensorlogger-total": [{"header": True}, {"header": False}],
    "sensorlogger-zip": [{}],
    "physicstoolbox-gforce": [{}, {"ios": True, "european": True}],
    "physicstoolbox-linear": [{}, {"european": True}],
    "sensorlog-ios": [{"gravity": True}, {"gravity": False}],
    "generic-csv": [{"units": "m/s^2"}, {"units": "g"}, {"axes": 1}],
}


@dataclass
class Tally:
    recordings: int = 0
    exact: int = 0
    peak_pct: list[float] | None = None
    mean_m_s: list[float] | None = None
    ttp_s: list[float] | None = None
    failures: int = 0

    def __post_init__(self) -> None:
        self.peak_pct, self.mean_m_s, self.ttp_s = [], [], []


def random_set(rng: np.random.Generator) -> SyntheticSet:
    athlete = Athlete(
        body_mass_kg=float(rng.uniform(60, 100)),
        one_rm_kg=float(rng.uniform(150, 300)),
        fast_fraction=float(rng.uniform(0.1, 0.9)),
    )
    machine = Machine()
    top = one_rm_at_start_angle_kg(athlete, machine, 70.0)
    load = float(rng.uniform(0.40, 0.95)) * top
    return synthesize_set(
        athlete,
        machine,
        Lift(load_kg=round(load, 1)),
        n_reps=int(rng.integers(1, 7)),
        artifacts=PhoneArtifacts.random(rng),
        rng=rng,
    )


def score(tally: Tally, synthetic: SyntheticSet, data: bytes, **options: float | bool) -> None:
    tally.recordings += 1
    try:
        analysis = analyze(read_recording(data), **options)
    except LegpressError:
        tally.failures += 1
        return
    found = analysis.reps
    tally.exact += len(found) == len(synthetic.reps)
    for truth in synthetic.reps:
        if not found:
            break
        rep = min(found, key=lambda r: abs(r.start_s - truth.start_s))
        if abs(rep.start_s - truth.start_s) > 0.5 * truth.duration_s + 0.1:
            continue
        tally.peak_pct.append(
            100 * abs(rep.peak_velocity_m_s - truth.peak_velocity_m_s) / truth.peak_velocity_m_s
        )
        tally.mean_m_s.append(abs(rep.mean_velocity_m_s - truth.mean_velocity_m_s))
        tally.ttp_s.append(abs(rep.time_to_peak_s - truth.time_to_peak_s))


def line(label: str, t: Tally) -> str:
    def med(values: list[float]) -> float:
        return float(np.median(values)) if values else float("nan")

    count = 100.0 * t.exact / max(t.recordings, 1)
    return (
        f"{label:<31} {t.recordings:>4} {count:>8.1f} {med(t.peak_pct):>9.2f} "
        f"{med(t.mean_m_s):>9.4f} {med(t.ttp_s):>9.4f} {t.failures:>5}"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--full", action="store_true", help="10x the sets (about 15 min)")
    parser.add_argument("--sets", type=int, default=None, help="number of synthetic sets")
    parser.add_argument("--seed", type=int, default=2026)
    args = parser.parse_args()
    n_sets = args.sets or (200 if args.full else 20)
    rng = np.random.default_rng(args.seed)
    tallies: dict[str, Tally] = defaultdict(Tally)
    started = time.perf_counter()
    for i in range(n_sets):
        synthetic = random_set(rng)
        rate = f"{synthetic.sample_rate_hz:.0f} Hz"
        for fmt, variants in VARIANTS.items():
            options = variants[i % len(variants)]
            data = write_recording(synthetic, fmt, **options)
            score(tallies[fmt], synthetic, data)
            score(tallies[f"  at {rate}"], synthetic, data)
            score(tallies["all formats"], synthetic, data)
        baseline = write_recording(synthetic, "generic-csv")
        score(
            tallies["baseline (no ZUPT between reps)"],
            synthetic,
            baseline,
            anchor_between_reps=False,
        )
    elapsed = time.perf_counter() - started
    print(f"signal accuracy: {n_sets} synthetic sets x {len(VARIANTS)} formats, seed {args.seed}")
    print(
        f"goals: rep count exact >= {GOALS['count']:.0f} %, |peak v err| <= {GOALS['peak']:.0f} %, "
        f"|mean v err| <= {GOALS['mean']} m/s, |time-to-peak err| <= {GOALS['ttp']} s (medians)"
    )
    heads = ("recs", "count %", "peak %", "mean m/s", "ttp s", "fail")
    widths = (4, 8, 9, 9, 9, 5)
    print(f"{'format':<31} " + " ".join(f"{h:>{w}}" for h, w in zip(heads, widths, strict=True)))
    order = [*VARIANTS, "all formats"]
    order += sorted(k for k in tallies if k.startswith("  at"))
    order += ["baseline (no ZUPT between reps)"]
    for key in order:
        print(line(key, tallies[key]))
    print(f"elapsed {elapsed:.1f} s")


if __name__ == "__main__":
    main()
