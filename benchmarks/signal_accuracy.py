"""Accuracy of recordings -> reps against two generators' truth, with the tails (issue 11, item 7).

Two independently written generators make the sets:

- ``project``: :mod:`engine.synthetic` (the muscle model, several athletes, loads 40-95 %
  of the 1RM at the start angle, 1-6 reps, tilt up to 30 deg, offsets, white noise,
  50/100/200 Hz, jitter, drops, touchdown ringing), plus the nuisance knobs of its
  ``PhoneArtifacts``/``SetTiming`` that exist today (see :data:`PROJECT_NUISANCES`: a class
  whose knobs are all missing is drawn plain and says so);
- ``kinematic``: :mod:`engine.synthetic_kinematic` (its own motion and artifact model), one
  nuisance class of :data:`engine.synthetic_kinematic.NUISANCES` per set.

Each set is written in every export format (variants cycled over the sets), read back and
analysed. Found reps are matched to true reps one-to-one by largest time overlap. Printed
per generator, per format, per rate band (25-60, 100, 200, 400-500 Hz) and per nuisance
class: recordings, rep count exact (% of recordings: every true rep matched, partial ones
included, and no extra rep), true reps missed and extra reps found, median / p95 / max of
|peak velocity error| (%), |mean concentric velocity error| (m/s) and |time-to-peak error|
(s) over the matched full reps, the reps over 10 % peak error and how many of those the
pipeline flagged (``Rep.flags``), true partial reps found / flagged "partial", clipped
reps found / flagged "clipped", the start kind (rest / touch-and-go) agreeing with the
truth (%), and recordings refused (``LegpressError``), with the distinct refusal messages.
Then the figures of all recordings against the issue's "Done when" goals, one PASS/FAIL
line each. The baseline in the same run is the project generator's sets without zero-
velocity updates between reps (velocity zero only in the first and last rest, the drift
removed as one ramp over the whole recording).

    .venv/bin/python benchmarks/signal_accuracy.py          # ~2-3 min
    .venv/bin/python benchmarks/signal_accuracy.py --full   # 10x the sets
"""

from __future__ import annotations

import argparse
import dataclasses
import re
import time
from collections import Counter, defaultdict
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from engine.errors import LegpressError
from engine.params import Athlete, Lift, Machine
from engine.recordings import read_recording
from engine.signal import analyze
from engine.simulate import one_rm_at_start_angle_kg
from engine.synthetic import PhoneArtifacts, SetTiming, synthesize_set
from engine.synthetic_kinematic import NUISANCES, random_case
from engine.synthetic_writers import PHYPHOX_DIALECTS, write_recording

#: The issue's "Done when" goals over all recordings of both generators.
GOALS = {
    "count": 98.0,  # rep count exact [% of recordings], at least
    "peak_median": 1.5,  # |peak velocity error| [%], at most
    "peak_p95": 5.0,
    "mcv_median": 0.02,  # |mean concentric velocity error| [m/s], at most
    "mcv_p95": 0.06,
    "unflagged_over_10": 0,  # reps over 10 % peak error that are not flagged, at most
}
#: A rep this far off in peak velocity [%] must be flagged.
BAD_PEAK_PCT = 10.0

#: Writer options cycled per set for each format.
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
    "generic-csv": [
        {"units": "m/s^2"},
        {"units": "g"},
        {"axes": 1},
        {"units_style": "ax_m_s2"},
        {"units_style": "ax_mps2"},
        {"units_style": "acc_x [m/s²]"},
        {"units_style": "ax (g)"},
    ],
}
#: Rate bands [Hz] of the report (nominal rates).
RATE_BANDS = (("25-60 Hz", 0.0, 61.0), ("100 Hz", 61.0, 150.0), ("200 Hz", 150.0, 300.0))
RATE_BANDS += (("400-500 Hz", 300.0, 1e9),)

#: A knob's value from the generator and the set's nominal rate [Hz].
Drawer = Callable[[np.random.Generator, float], object]
#: Nuisance classes of the project generator: knob name -> value drawer, for the fields of
#: ``SetTiming`` or ``PhoneArtifacts`` that engine.synthetic has (a knob it lacks is
#: skipped; a class without any of its knobs is drawn plain and reported "not wired").
#: "all nuisances" draws ``PhoneArtifacts.random(nuisances=True)`` and ``SetTiming.random``.
PROJECT_NUISANCES: dict[str, dict[str, Drawer]] = {
    "plain": {},
    "touch_and_go": {"style": lambda r, f: "touch_and_go"},
    "mixed": {"style": lambda r, f: "mixed"},
    "partial": {"partial_probability": lambda r, f: 0.3},
    "ease_off": {"ease_off_probability": lambda r, f: 1.0},
    "handling": {"handling_s": lambda r, f: (1.0, 3.0)},
    "batching": {"batch_size": lambda r, f: (2, 10)},
    "clipping": {
        "clip_g": lambda r, f: 2.0,
        "ringing_m_s2": lambda r, f: float(r.uniform(4.0, 15.0)),
    },
    "jitter": {"jitter_fraction": lambda r, f: float(r.uniform(0.1, 0.3))},
    "drops": {"drop_fraction": lambda r, f: float(r.uniform(0.01, 0.03))},
    "rate_off": {
        "actual_rate_hz": lambda r, f: f * (1 + float(r.choice([-1, 1]) * r.uniform(0.005, 0.015)))
    },
    "fastest": {"sample_rate_hz": lambda r, f: float(r.uniform(400.0, 500.0))},
    "slow": {"sample_rate_hz": lambda r, f: 25.0},
    "variation": {
        "knee_angle_jitter_deg": lambda r, f: 4.0,
        "fatigue_fraction": lambda r, f: float(r.uniform(0.02, 0.04)),
    },
    "all nuisances": {},
}


def _percentile(values: list[float], q: float) -> float:
    return float(np.percentile(values, q)) if values else float("nan")


@dataclass
class Tally:
    """What the recordings of one row of the report gave."""

    recordings: int = 0
    exact: int = 0
    missed: int = 0
    extra: int = 0
    peak_pct: list[float] = field(default_factory=list)
    mcv_m_s: list[float] = field(default_factory=list)
    ttp_s: list[float] = field(default_factory=list)
    over: int = 0
    over_flagged: int = 0
    partial_true: int = 0
    partial_found: int = 0
    partial_flagged: int = 0
    clipped_found: int = 0
    clipped_flagged: int = 0
    kind_agree: int = 0
    kind_total: int = 0
    refused: int = 0
    messages: Counter[str] = field(default_factory=Counter)

    def add(self, other: Tally) -> None:
        for f in dataclasses.fields(self):
            mine, theirs = getattr(self, f.name), getattr(other, f.name)
            if isinstance(mine, list):
                mine.extend(theirs)
            elif isinstance(mine, Counter):
                mine.update(theirs)
            else:
                setattr(self, f.name, mine + theirs)


# --- the sets ---------------------------------------------------------------------------


def _knobs(
    cls: type, wanted: dict[str, Drawer], rng: np.random.Generator, rate_hz: float
) -> dict[str, Any]:
    """The knobs of ``wanted`` that ``cls`` has (drawn only for those)."""
    have = {f.name for f in dataclasses.fields(cls)}
    return {name: draw(rng, rate_hz) for name, draw in wanted.items() if name in have}


def project_set(rng: np.random.Generator, nuisance: str) -> tuple[Any, bool]:
    """A set of the project generator; and whether the nuisance's knobs exist."""
    athlete = Athlete(
        body_mass_kg=float(rng.uniform(60, 100)),
        one_rm_kg=float(rng.uniform(150, 300)),
        fast_fraction=float(rng.uniform(0.1, 0.9)),
    )
    machine = Machine()
    top = one_rm_at_start_angle_kg(athlete, machine, 70.0)
    load = float(rng.uniform(0.40, 0.95)) * top
    wanted = PROJECT_NUISANCES[nuisance]
    wired = True
    if nuisance == "all nuisances":
        try:
            artifacts = PhoneArtifacts.random(rng, nuisances=True)  # type: ignore[call-arg]
            timing = SetTiming.random(rng)  # type: ignore[attr-defined]
        except (TypeError, AttributeError):
            artifacts, timing, wired = PhoneArtifacts.random(rng), SetTiming(), False
    else:
        artifacts = PhoneArtifacts.random(rng)
        phone_knobs = _knobs(PhoneArtifacts, wanted, rng, artifacts.sample_rate_hz)
        timing_knobs = _knobs(SetTiming, wanted, rng, artifacts.sample_rate_hz)
        artifacts = dataclasses.replace(artifacts, **phone_knobs)
        timing = SetTiming(**timing_knobs)
        wired = not wanted or bool(phone_knobs or timing_knobs)
    synthetic = synthesize_set(
        athlete,
        machine,
        Lift(load_kg=round(load, 1)),
        n_reps=int(rng.integers(1, 7)),
        artifacts=artifacts,
        timing=timing,
        rng=rng,
    )
    return synthetic, wired


def rate_band(rate_hz: float) -> str:
    return next(name for name, lo, hi in RATE_BANDS if lo <= rate_hz < hi)


# --- scoring ----------------------------------------------------------------------------


def _overlap(a: Any, b: Any) -> float:
    return min(a.end_s, b.end_s) - max(a.start_s, b.start_s)


def match(truth: Iterable[Any], found: Iterable[Any]) -> list[tuple[Any, Any]]:
    """One-to-one pairs (true rep, found rep) by largest positive time overlap."""
    pairs = sorted(
        ((_overlap(t, f), i, j) for i, t in enumerate(truth) for j, f in enumerate(found)),
        reverse=True,
    )
    truth, found = list(truth), list(found)
    used_t: set[int] = set()
    used_f: set[int] = set()
    out = []
    for overlap, i, j in pairs:
        if overlap <= 0 or i in used_t or j in used_f:
            continue
        used_t.add(i)
        used_f.add(j)
        out.append((truth[i], found[j]))
    return sorted(out, key=lambda p: p[0].start_s)


def score(synthetic: Any, data: bytes, **options: float | bool) -> Tally:
    """Read and analyse one file and compare its reps with the truth."""
    tally = Tally(recordings=1)
    truth = list(synthetic.reps)
    tally.partial_true = sum(bool(getattr(r, "partial", False)) for r in truth)
    try:
        analysis = analyze(read_recording(data), **options)
    except LegpressError as exc:
        tally.refused = 1
        # one line per kind of refusal: its first clause, numbers masked
        tally.messages[re.sub(r"\d[\d.e+]*", "#", str(exc).split(":")[0])[:100]] += 1
        return tally
    found = list(analysis.reps)
    pairs = match(truth, found)
    tally.exact = int(len(pairs) == len(truth) == len(found))
    tally.missed = len(truth) - len(pairs)
    tally.extra = len(found) - len(pairs)
    for true, rep in pairs:
        flags = tuple(getattr(rep, "flags", ()))
        tally.kind_total += 1
        tally.kind_agree += getattr(rep, "start_kind", "rest") == getattr(
            true, "start_kind", "rest"
        )
        if getattr(true, "clipped", False):  # the kinematic truth knows its clipped reps
            tally.clipped_found += 1
            tally.clipped_flagged += "clipped" in flags
        if getattr(true, "partial", False):
            tally.partial_found += 1
            tally.partial_flagged += "partial" in flags
            continue
        peak = 100 * abs(rep.peak_velocity_m_s - true.peak_velocity_m_s) / true.peak_velocity_m_s
        tally.peak_pct.append(peak)
        tally.mcv_m_s.append(abs(rep.mean_velocity_m_s - true.mean_velocity_m_s))
        tally.ttp_s.append(abs(rep.time_to_peak_s - true.time_to_peak_s))
        if peak > BAD_PEAK_PCT:
            tally.over += 1
            tally.over_flagged += bool(flags)
    return tally


# --- report -----------------------------------------------------------------------------

HEADS = (
    ("recs", 5),
    ("count%", 6),
    ("miss", 4),
    ("xtra", 4),
    ("peak% med", 9),
    ("p95", 6),
    ("max", 6),
    ("mcv med", 8),
    ("p95", 6),
    ("max", 6),
    ("ttp med", 8),
    ("p95", 6),
    ("max", 6),
    (">10%", 5),
    ("flagd", 5),
    ("part f/fl", 9),
    ("clip f/fl", 9),
    ("kind%", 6),
    ("refused", 7),
)
LABEL = 30


def header() -> str:
    return f"{'':<{LABEL}} " + " ".join(f"{h:>{w}}" for h, w in HEADS)


def line(label: str, t: Tally) -> str:
    def three(values: list[float], fmt: str) -> list[str]:
        return [format(_percentile(values, q), fmt) for q in (50, 95, 100)]

    count = 100.0 * t.exact / max(t.recordings, 1)
    kind = 100.0 * t.kind_agree / t.kind_total if t.kind_total else float("nan")
    partial = f"{t.partial_found}/{t.partial_flagged}" if t.partial_true else "-"
    cells = [
        str(t.recordings),
        f"{count:.1f}",
        str(t.missed),
        str(t.extra),
        *three(t.peak_pct, ".2f"),
        *three(t.mcv_m_s, ".3f"),
        *three(t.ttp_s, ".3f"),
        str(t.over),
        str(t.over_flagged),
        f"{partial}" + (f" of {t.partial_true}" if t.partial_true else ""),
        f"{t.clipped_found}/{t.clipped_flagged}" if t.clipped_found else "-",
        f"{kind:.0f}",
        str(t.refused),
    ]
    return f"{label:<{LABEL}} " + " ".join(
        f"{c:>{w}}" for c, (_, w) in zip(cells, HEADS, strict=True)
    )


def goal_lines(t: Tally) -> list[str]:
    count = 100.0 * t.exact / max(t.recordings, 1)
    unflagged = t.over - t.over_flagged
    checks = [
        (
            "rep count exact",
            f"{count:.1f} %",
            f">= {GOALS['count']:.0f} %",
            count >= GOALS["count"],
        ),
        (
            "median |peak error|",
            f"{_percentile(t.peak_pct, 50):.2f} %",
            f"<= {GOALS['peak_median']} %",
            _percentile(t.peak_pct, 50) <= GOALS["peak_median"],
        ),
        (
            "p95 |peak error|",
            f"{_percentile(t.peak_pct, 95):.2f} %",
            f"<= {GOALS['peak_p95']} %",
            _percentile(t.peak_pct, 95) <= GOALS["peak_p95"],
        ),
        (
            "median |MCV error|",
            f"{_percentile(t.mcv_m_s, 50):.4f} m/s",
            f"<= {GOALS['mcv_median']} m/s",
            _percentile(t.mcv_m_s, 50) <= GOALS["mcv_median"],
        ),
        (
            "p95 |MCV error|",
            f"{_percentile(t.mcv_m_s, 95):.4f} m/s",
            f"<= {GOALS['mcv_p95']} m/s",
            _percentile(t.mcv_m_s, 95) <= GOALS["mcv_p95"],
        ),
        (
            f"unflagged reps over {BAD_PEAK_PCT:.0f} %",
            f"{unflagged} of {t.over}",
            "0",
            unflagged <= GOALS["unflagged_over_10"],
        ),
        ("recordings refused", f"{t.refused} of {t.recordings}", "0", t.refused == 0),
    ]
    return [
        f"  {'PASS' if ok else 'FAIL'}  {name:<28} {value:>16}   goal {goal}"
        for name, value, goal, ok in checks
    ]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--full", action="store_true", help="10x the sets (about 25 min)")
    parser.add_argument("--sets", type=int, default=None, help="sets per generator")
    parser.add_argument("--seed", type=int, default=2026)
    parser.add_argument("--generator", choices=("both", "project", "kinematic"), default="both")
    parser.add_argument(
        "--nuisance",
        action="append",
        default=None,
        help="only this nuisance class (repeatable; names of either generator)",
    )
    args = parser.parse_args()
    n_sets = args.sets or (150 if args.full else 15)
    generators = ("project", "kinematic") if args.generator == "both" else (args.generator,)
    tallies: dict[tuple[str, str], Tally] = defaultdict(Tally)
    unwired: set[str] = set()
    started = time.perf_counter()
    for gen in generators:
        rng = np.random.default_rng([args.seed, generators.index(gen)])
        classes = list(PROJECT_NUISANCES if gen == "project" else NUISANCES)
        if args.nuisance:
            classes = [c for c in classes if c in args.nuisance]
            if not classes:
                continue
        for i in range(n_sets):
            nuisance = classes[i % len(classes)]
            if gen == "project":
                synthetic, wired = project_set(rng, nuisance)
                if not wired:
                    unwired.add(nuisance)
                    nuisance = f"{nuisance} (not wired)"
            else:
                nuisance, synthetic = random_case(rng, nuisance)
            band = rate_band(synthetic.sample_rate_hz)
            for fmt, variants in VARIANTS.items():
                data = write_recording(synthetic, fmt, **variants[i % len(variants)])
                t = score(synthetic, data)
                for key in (fmt, f"  at {band}", f"  {nuisance}", "all"):
                    tallies[(gen, key)].add(t)
            if gen == "project":
                baseline = write_recording(synthetic, "generic-csv")
                tallies[(gen, "baseline (no ZUPT between reps)")].add(
                    score(synthetic, baseline, anchor_between_reps=False)
                )
    elapsed = time.perf_counter() - started

    print(
        f"signal accuracy: {n_sets} sets per generator x {len(VARIANTS)} formats, "
        f"seed {args.seed}; errors over matched full reps; count exact = every true rep "
        f"matched (partials too), no extra"
    )
    print("columns: miss/xtra: true reps not found / found reps matching none; |peak err| %,")
    print("|MCV err| m/s, |ttp err| s as median/p95/max; >10%: reps over")
    print("10 % peak error, flagd: of those flagged; part f/fl: true partials found/flagged")
    print("'partial'; clip f/fl: matched reps with clipped samples (kinematic truth) / flagged")
    print("'clipped'; kind%: start kind agreeing with the truth")
    for gen in generators:
        print(f"\n== generator: {gen} ==")
        print(header())
        keys = [k for g, k in tallies if g == gen]
        order = [*VARIANTS]
        order += [f"  at {name}" for name, _, _ in RATE_BANDS if f"  at {name}" in keys]
        order += sorted(k for k in keys if k.startswith("  ") and not k.startswith("  at"))
        order += ["all"]
        order += [k for k in keys if k.startswith("baseline")]
        for key in order:
            if (gen, key) in tallies:
                print(line(key, tallies[(gen, key)]))
    if unwired:
        print(
            "\nproject nuisance classes drawn plain (engine.synthetic has none of their "
            f"knobs yet): {', '.join(sorted(unwired))}"
        )
    combined = Tally()
    for gen in generators:
        combined.add(tallies[(gen, "all")])
    for gen in generators:
        messages = tallies[(gen, "all")].messages
        if messages:
            print(f"\nrefusals, {gen} generator (recordings, kind of message):")
            for message, count in messages.most_common():
                print(f"  {count:>4}  {message}")
    for gen in generators:
        print(f"\ngoals, {gen} generator:")
        print("\n".join(goal_lines(tallies[(gen, "all")])))
    if len(generators) > 1:
        print("\ngoals, both generators (issue 11 'Done when'):")
        print("\n".join(goal_lines(combined)))
    print(f"\nelapsed {elapsed:.1f} s")


if __name__ == "__main__":
    main()
