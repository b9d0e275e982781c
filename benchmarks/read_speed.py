"""Read speed and peak memory of a one-hour recording at 500 Hz (issue 11, item 7).

Goal of the issue: analysing a one-hour recording at 500 Hz (1.8 M samples)
takes <= 3 s and <= 400 MB peak in total, the read being a small fraction of
that. Two files are written to a temporary folder: a generic CSV (time and
three axes, six decimals) and a phyphox CSV ("Acceleration with g", quoted
header, ``E`` notation, five columns). Each measurement runs in a fresh
subprocess (so peak memory, ``ru_maxrss``, is that one call's process: the
interpreter, numpy, the file's bytes and the parse), three times; p50 and max
of wall time, CPU time (``time.process_time``: the machine is shared, so CPU
time is the fairer figure) and peak memory are printed, with the memory the
process held before the call (interpreter, numpy, scipy, the file's bytes).
``engine.signal.analyze_bytes`` (read + signal stage) is timed on the same
files, and each file's analysis is judged against the goal: one PASS/FAIL line
for CPU time, wall time and peak memory each (the CPU time is the fair figure
on a shared machine; the wall time shows the load).

Four earlier trees are quoted (they are no longer in the tree): the reader that
built Python lists per row, the numpy reader and analysis before the pandas
reader and the analysis's performance work (issue 11, item 7), the pandas
reader on translated chunks before it read each chunk's own text, and the pandas
reader with the analysis before it held fewer full-length arrays at once (the
tree reads with ``numpy.loadtxt`` now, the columns a reader uses in one pass).
``--blas-threads 1`` also analyses with OpenBLAS on one thread (its threads spin
on a busy machine in the rests' ``np.dot``).

    python benchmarks/read_speed.py               # read and analyze, 3 runs each
    python benchmarks/read_speed.py --read-only   # read only (faster)
    python benchmarks/read_speed.py --blas-threads 1   # also with one BLAS thread
    PYTHONPATH=<old checkout> python benchmarks/read_speed.py --runs 1  # another tree
"""

from __future__ import annotations

import argparse
import json
import os
import pathlib
import statistics
import subprocess
import sys
import tempfile

import numpy as np

#: Samples of the hour at 500 Hz.
N_SAMPLES = 3600 * 500
RATE_HZ = 500.0
RUNS = 3

#: The reader before this change (commit 00e900d), measured with this script on the 2-core
#: machine shared with six other sessions (load average 6-9), 2026-12-17: wall p50 of 3 runs,
#: CPU of 1 run (``PYTHONPATH=<that checkout> ... --runs 1``) [s], peak memory [MB].
BASELINE = {
    "generic-csv": {
        "read": {"wall": 23.25, "cpu": 11.59, "mb": 1284},
        "analyze": {"wall": 35.14, "cpu": 15.78, "mb": 1284},
    },
    "phyphox-csv": {
        "read": {"wall": 37.24, "cpu": 19.00, "mb": 2010},
        "analyze": {"wall": 91.04, "cpu": 20.85, "mb": 2022},
    },
}

#: The numpy reader (``numpy.fromstring`` per chunk) and the analysis before their
#: performance work (commit 3134e4d), measured with this script, 1 run, on the same machine
#: (load average 4-9), 2026-12-17.
PREVIOUS = {
    "generic-csv": {
        "read": {"wall": 8.51, "cpu": 2.79, "mb": 365},
        "analyze": {"wall": 21.37, "cpu": 5.55, "mb": 564},
    },
    "phyphox-csv": {
        "read": {"wall": 11.36, "cpu": 3.84, "mb": 419},
        "analyze": {"wall": 33.69, "cpu": 6.54, "mb": 641},
    },
}

#: The tree before the pandas reader read each chunk's own text (commit 660e31d: pandas on
#: translated chunks, the rows checked in numpy), measured with this script, 1 run, on the
#: same machine (load average 2-6), 2026-12-17.
BEFORE_OWN_TEXT = {
    "generic-csv": {
        "read": {"wall": 4.46, "cpu": 2.01, "mb": 349},
        "analyze": {"wall": 13.14, "cpu": 4.51, "mb": 441},
    },
    "phyphox-csv": {
        "read": {"wall": 8.78, "cpu": 3.11, "mb": 424},
        "analyze": {"wall": 9.74, "cpu": 3.88, "mb": 518},
    },
}

#: The tree before numpy.loadtxt read the columns used in one pass and the analysis held fewer
#: full-length arrays at once (commit ad265bd: pandas, a whole table, sosfiltfilt's three
#: arrays), measured with this script, p50 of 3 runs, on the same machine at a load average
#: of 0.8, 2026-12-17.
BEFORE_LOADTXT = {
    "generic-csv": {
        "read": {"wall": 1.24, "cpu": 1.20, "mb": 336},
        "analyze": {"wall": 4.03, "cpu": 3.10, "mb": 420},
    },
    "phyphox-csv": {
        "read": {"wall": 1.61, "cpu": 1.58, "mb": 417},
        "analyze": {"wall": 3.71, "cpu": 3.59, "mb": 506},
    },
}

#: The goal of issue 11, item 7, for the whole analysis (``analyze_bytes``) of the hour.
GOAL_S, GOAL_MB = 3.0, 400.0

_CHILD = """
import json, resource, sys, time
from engine.recordings import read_recording
from engine.signal import analyze_bytes
path, what = sys.argv[1], sys.argv[2]
data = open(path, "rb").read()
base_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
start, cpu = time.perf_counter(), time.process_time()
if what == "read":
    rec = read_recording(data)
    n = rec.n_samples
else:
    result = analyze_bytes(data)
    n = len(result.reps)
elapsed, cpu = time.perf_counter() - start, time.process_time() - cpu
peak_mb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
print(json.dumps({"s": elapsed, "cpu": cpu, "mb": peak_mb, "base": base_mb, "n": n}))
"""


def stack_motion(
    rng: np.random.Generator, n_samples: int = N_SAMPLES, rate_hz: float = RATE_HZ
) -> tuple[np.ndarray, np.ndarray]:
    """A phone on a stack (an hour by default): gravity, sensor noise, a set of 8 reps every
    3 min; times [s] and specific force [m/s²]. ``benchmarks/upload_stall.py`` uploads it."""
    t = np.arange(n_samples) / rate_hz
    acc = rng.normal(0.0, 0.03, size=(n_samples, 3))
    acc[:, 2] += 9.81
    phase = t % 180.0
    in_set = phase < 8 * 2.5
    acc[in_set, 2] += 2.0 * np.sin(2 * np.pi * phase[in_set] / 2.5)
    return t, acc


def write_generic(path: pathlib.Path, t: np.ndarray, acc: np.ndarray) -> None:
    with path.open("w") as f:
        f.write("t (s),ax (m/s^2),ay (m/s^2),az (m/s^2)\n")
        np.savetxt(
            f, np.column_stack([t, acc]), fmt=["%.6f", "%.5f", "%.5f", "%.5f"], delimiter=","
        )


def write_phyphox(path: pathlib.Path, t: np.ndarray, acc: np.ndarray) -> None:
    names = ["Time (s)", *(f"Acceleration {a} (m/s^2)" for a in "xyz")]
    names.append("Absolute acceleration (m/s^2)")
    with path.open("w") as f:
        f.write(",".join(f'"{n}"' for n in names) + "\n")
        values = np.column_stack([t, acc, np.linalg.norm(acc, axis=1)])
        np.savetxt(f, values, fmt="%.9E", delimiter=",")


def measure(
    path: pathlib.Path, what: str, n_runs: int, blas_threads: int | None = None
) -> list[dict[str, float]]:
    env = dict(os.environ)
    if blas_threads:
        env["OPENBLAS_NUM_THREADS"] = str(blas_threads)
    runs = []
    for _ in range(n_runs):
        out = subprocess.run(
            [sys.executable, "-c", _CHILD, str(path), what],
            check=True,
            capture_output=True,
            text=True,
            env=env,
        )
        runs.append(json.loads(out.stdout.strip().splitlines()[-1]))
    return runs


def _line(label: str, runs: list[dict[str, float]]) -> str:
    times = [r["s"] for r in runs]
    cpus = [r["cpu"] for r in runs]
    mbs = [r["mb"] for r in runs]
    base = statistics.median(r["base"] for r in runs)
    return (
        f"{label:<28} wall p50 {statistics.median(times):6.2f} s max {max(times):6.2f} s | "
        f"CPU p50 {statistics.median(cpus):5.2f} s max {max(cpus):5.2f} s | "
        f"peak p50 {statistics.median(mbs):5.0f} MB max {max(mbs):5.0f} MB "
        f"(before the call {base:.0f} MB) | n={runs[0]['n']}"
    )


def _quoted(label: str, before: dict[str, float]) -> str:
    return (
        f"{label:<28} wall p50 {before['wall']:6.2f} s{'':11}| "
        f"CPU     {before['cpu']:5.2f} s{'':10}| peak     {before['mb']:5.0f} MB"
    )


def _verdicts(name: str, runs: list[dict[str, float]]) -> list[str]:
    """PASS/FAIL of one file's analysis against the goal: CPU time, wall time, peak memory."""
    cpu = statistics.median(r["cpu"] for r in runs)
    wall = statistics.median(r["s"] for r in runs)
    peak = statistics.median(r["mb"] for r in runs)
    checks = [
        ("CPU time p50", cpu, GOAL_S, "s"),
        ("wall time p50", wall, GOAL_S, "s"),
        ("peak memory p50", peak, GOAL_MB, "MB"),
    ]
    return [
        f"{'PASS' if value <= goal else 'FAIL'} {name:<12} analyze_bytes {what:<16} "
        f"{value:7.2f} {unit} (goal <= {goal:g} {unit})"
        for what, value, goal, unit in checks
    ]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--read-only", action="store_true", help="time the read only")
    parser.add_argument("--analyze", action="store_true", help=argparse.SUPPRESS)  # the default
    parser.add_argument("--runs", type=int, default=RUNS, help="runs per measurement")
    parser.add_argument(
        "--blas-threads",
        type=int,
        default=None,
        help="also analyse with OPENBLAS_NUM_THREADS set to this (np.dot of the rests' drift "
        "lines costs ~0.6 s of CPU an hour in OpenBLAS' threads on a busy 2-core machine)",
    )
    args = parser.parse_args()
    rng = np.random.default_rng(11)
    t, acc = stack_motion(rng)
    print(f"read speed: 1 h at {RATE_HZ:g} Hz ({N_SAMPLES:,} samples), {args.runs} runs each")
    verdicts = []
    with tempfile.TemporaryDirectory() as folder:
        files = {
            "generic-csv": pathlib.Path(folder) / "hour.csv",
            "phyphox-csv": pathlib.Path(folder) / "hour-phyphox.csv",
        }
        write_generic(files["generic-csv"], t, acc)
        write_phyphox(files["phyphox-csv"], t, acc)
        for name, path in files.items():
            size_mb = path.stat().st_size / 1e6
            print(f"\n{name} ({size_mb:.0f} MB)")
            for what, before in BASELINE[name].items():
                print(_quoted(f"{what} list reader (quoted)", before))
            for what, before in PREVIOUS[name].items():
                print(_quoted(f"{what} 3134e4d (quoted)", before))
            for what, before in BEFORE_OWN_TEXT[name].items():
                print(_quoted(f"{what} 660e31d (quoted)", before))
            for what, before in BEFORE_LOADTXT[name].items():
                print(_quoted(f"{what} ad265bd (quoted)", before))
            print(_line("read_recording", measure(path, "read", args.runs)))
            if not args.read_only:
                runs = measure(path, "analyze", args.runs)
                print(_line("analyze_bytes (read+signal)", runs))
                verdicts += _verdicts(name, runs)
                if args.blas_threads:
                    runs = measure(path, "analyze", args.runs, args.blas_threads)
                    print(_line(f"  with {args.blas_threads} BLAS thread(s)", runs))
                    verdicts += _verdicts(f"{name} BLAS {args.blas_threads}", runs)
    print(f"\ngoal (whole analysis): <= {GOAL_S:g} s and <= {GOAL_MB:g} MB peak")
    print("\n".join(verdicts))


if __name__ == "__main__":
    main()
