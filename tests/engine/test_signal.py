"""Signal processing against analytic velocity profiles (no forward model needed)."""

from __future__ import annotations

import itertools
import math
import re

import numpy as np
import pytest

from engine.errors import RecordingError
from engine.params import Athlete, Lift, Machine
from engine.recordings import Recording
from engine.rests import trim_rests
from engine.signal import analyze, analyze_bytes, find_segments, regular_times
from engine.signal_options import MAX_STROKE_M
from engine.synthetic import PhoneArtifacts, SetTiming, synthesize_set
from engine.synthetic_writers import write_recording

G = 9.81
FINE = 1e-4


def half_sine(peak: float, duration: float):
    return lambda t: peak * np.sin(np.pi * t / duration)


def make_recording(
    concentric,
    duration: float,
    *,
    n_reps: int = 3,
    fs: float = 100.0,
    up=(0.0, 0.0, 1.0),
    gravity: bool = True,
    noise: float = 0.0,
    offset=(0.0, 0.0, 0.0),
    rest: float = 1.5,
    eccentric: float = 1.2,
    seed: int = 0,
) -> tuple[Recording, list[float]]:
    """Rest, then n_reps x (concentric, eccentric raised-cosine lowering, rest); a sensor that
    reports the mean acceleration over each sample interval. ``concentric`` may also be a
    list of (velocity function, duration) pairs, one per rep."""
    rng = np.random.default_rng(seed)
    pieces, starts, now = [np.zeros(int(rest / FINE))], [], rest
    phases = concentric if isinstance(concentric, list) else [(concentric, duration)] * n_reps
    for velocity, length in phases:
        t = np.arange(0.0, length, FINE)
        v = velocity(t)
        displacement = np.trapezoid(v, t)
        te = np.arange(0.0, eccentric, FINE)
        lowering = -displacement / eccentric * (1 - np.cos(2 * np.pi * te / eccentric))
        starts.append(now)
        pieces += [v, lowering, np.zeros(int(rest / FINE))]
        now += (t.size + te.size + int(rest / FINE)) * FINE
    v = np.concatenate(pieces)
    t_fine = np.arange(v.size) * FINE
    t_s = np.arange(0.0, t_fine[-1] - 1.0 / fs, 1.0 / fs)
    a = (np.interp(t_s + 0.5 / fs, t_fine, v) - np.interp(t_s - 0.5 / fs, t_fine, v)) * fs
    unit = np.asarray(up, dtype=float) / np.linalg.norm(up)
    acc = np.outer(a + (G if gravity else 0.0), unit) + np.asarray(offset)
    acc = acc + rng.normal(0.0, noise, size=acc.shape)
    return Recording("generic-csv", t_s, acc, gravity, fs), starts


def test_half_sine_reps_are_measured():
    peak, duration = 0.8, 0.8
    rec, starts = make_recording(half_sine(peak, duration), duration)
    result = analyze(rec)
    assert result.message is None
    assert len(result.reps) == 3
    for rep, start in zip(result.reps, starts, strict=True):
        assert rep.start_s == pytest.approx(start, abs=0.01)
        assert rep.duration_s == pytest.approx(duration, abs=0.015)
        assert rep.peak_velocity_m_s == pytest.approx(peak, rel=0.01)
        assert rep.time_to_peak_s == pytest.approx(duration / 2, abs=0.01)
        assert rep.mean_velocity_m_s == pytest.approx(2 * peak / np.pi, abs=0.01)
        assert rep.displacement_m == pytest.approx(2 * peak * duration / np.pi, rel=0.02)
        assert rep.t_s[0] == 0.0 and rep.v_m_s[0] == 0.0
        assert rep.t_s[-1] == pytest.approx(rep.duration_s)
        assert np.max(rep.v_m_s) == pytest.approx(rep.peak_velocity_m_s)


@pytest.mark.parametrize("fs", [50.0, 100.0, 200.0, 400.0])
def test_rates_from_50_to_400_hz(fs):
    rec, _ = make_recording(half_sine(1.0, 0.6), 0.6, fs=fs, noise=0.05, n_reps=2)
    reps = analyze(rec).reps
    assert len(reps) == 2
    for rep in reps:
        assert rep.peak_velocity_m_s == pytest.approx(1.0, rel=0.03)
        assert rep.time_to_peak_s == pytest.approx(0.3, abs=0.02)


@pytest.mark.parametrize(
    "up",
    [(0, 0, 1), (0, 0, -1), (1, 0, 0), (0, -1, 0), (math.sin(0.5), 0, math.cos(0.5))],
    ids=["flat", "face-down", "on-edge-x", "on-edge-y", "tilted-29deg"],
)
def test_any_orientation_with_offset(up):
    rec, _ = make_recording(
        half_sine(0.9, 0.7), 0.7, up=up, noise=0.05, offset=(0.08, -0.05, 0.06), n_reps=2
    )
    reps = analyze(rec).reps
    assert len(reps) == 2
    for rep in reps:
        assert rep.peak_velocity_m_s == pytest.approx(0.9, rel=0.03)
        assert rep.mean_velocity_m_s == pytest.approx(2 * 0.9 / np.pi, abs=0.02)


@pytest.mark.parametrize("up", [(0, 0, 1), (0.3, -0.2, -0.9)])
def test_gravity_removed_by_the_app(up):
    rec, _ = make_recording(half_sine(0.9, 0.7), 0.7, up=up, gravity=False, noise=0.03)
    result = analyze(rec)
    assert len(result.reps) == 3
    assert all(r.peak_velocity_m_s == pytest.approx(0.9, rel=0.03) for r in result.reps)


def test_single_axis_recording():
    rec, _ = make_recording(half_sine(0.7, 0.9), 0.9, n_reps=2)
    single = Recording("generic-csv", rec.t_s, rec.acc_m_s2[:, 2:3], True, rec.sample_rate_hz)
    reps = analyze(single).reps
    assert len(reps) == 2
    assert reps[0].peak_velocity_m_s == pytest.approx(0.7, rel=0.02)


def test_mean_propulsive_velocity_stops_where_deceleration_exceeds_g():
    peak, duration = 1.5, 0.4  # deceleration up to 1.5 pi / 0.4 = 11.8 m/s^2 > g
    rec, _ = make_recording(half_sine(peak, duration), duration, fs=400.0, n_reps=1)
    rep = analyze(rec).reps[0]
    t_p = duration / np.pi * np.arccos(-G * duration / (np.pi * peak))
    expected = peak * duration / np.pi * (1 - np.cos(np.pi * t_p / duration)) / t_p
    assert rep.mean_propulsive_velocity_m_s == pytest.approx(expected, rel=0.03)
    assert rep.mean_propulsive_velocity_m_s > rep.mean_velocity_m_s


def test_dropped_samples_and_jittered_stamps():
    rec, _ = make_recording(half_sine(0.8, 0.8), 0.8, fs=100.0, noise=0.05)
    rng = np.random.default_rng(1)
    keep = rng.uniform(size=rec.t_s.size) > 0.02
    keep[:5] = True
    stamps = rec.t_s + rng.normal(0, 0.1 / rec.sample_rate_hz, size=rec.t_s.size)
    bad = Recording("generic-csv", stamps[keep] - stamps[0], rec.acc_m_s2[keep], True, 100.0)
    reps = analyze(bad).reps
    assert len(reps) == 3
    for rep in reps:
        assert rep.peak_velocity_m_s == pytest.approx(0.8, rel=0.03)


def test_regular_times_recovers_the_clock_and_keeps_irregular_stamps():
    rng = np.random.default_rng(3)
    true = np.arange(2000) * 0.01
    stamps = true + rng.normal(0, 0.001, true.size)
    keep = np.ones(true.size, dtype=bool)
    keep[[100, 101, 700]] = False
    fitted, period, ticks = regular_times(stamps[keep])
    assert period == pytest.approx(0.01, rel=1e-4)
    np.testing.assert_allclose(fitted, true[keep] - true[0], atol=3e-4)
    np.testing.assert_array_equal(ticks, np.flatnonzero(keep))
    irregular = np.cumsum(rng.uniform(0.001, 0.02, 500))
    same, _, none = regular_times(irregular)
    np.testing.assert_array_equal(same, irregular)
    assert none is None


def test_constant_speed_lowering_is_not_a_rest():
    """A long eccentric at constant speed is quiet to an accelerometer but is no rest."""

    def trapezoid_lowering(t):
        return 0.9 * np.sin(np.pi * t / 0.7)

    rec, _ = make_recording(trapezoid_lowering, 0.7, eccentric=3.0, n_reps=2, noise=0.05)
    result = analyze(rec)
    assert len(result.reps) == 2
    assert result.reps[1].peak_velocity_m_s == pytest.approx(0.9, rel=0.03)


def test_rest_only_gives_zero_reps_and_says_why():
    t = np.arange(0, 10, 0.01)
    rng = np.random.default_rng(0)
    acc = np.tile([0.1, 0.2, G], (t.size, 1)) + rng.normal(0, 0.05, (t.size, 3))
    result = analyze(Recording("generic-csv", t, acc, True, 100.0))
    assert result.reps == ()
    assert "rest" in result.message


def test_small_jiggles_are_not_reps():
    t = np.arange(0, 8, 0.01)
    rng = np.random.default_rng(0)
    bump = 0.5 * np.exp(-(((t - 4.0) / 0.05) ** 2))  # a knock on the plate
    acc = np.column_stack([0 * t, 0 * t, G + bump]) + rng.normal(0, 0.03, (t.size, 3))
    result = analyze(Recording("generic-csv", t, acc, True, 100.0))
    assert result.reps == ()
    assert result.message


def test_too_short_and_unknown_option():
    t = np.arange(0, 0.5, 0.01)
    acc = np.tile([0, 0, G], (t.size, 1))
    with pytest.raises(RecordingError, match="too short"):
        analyze(Recording("generic-csv", t, acc, True, 100.0))
    rec, _ = make_recording(half_sine(0.8, 0.8), 0.8, n_reps=1)
    with pytest.raises(RecordingError, match="unknown analysis option"):
        analyze(rec, bogus=1.0)


@pytest.mark.parametrize("fs", [50.0, 100.0])
def test_a_stop_within_one_sample_ends_the_rep_inside_that_interval(fs):
    """The model's lock-out stops the stack within a millisecond: the end must not be put a
    whole sample late (that would bias the mean velocity low by about 1/(fs duration))."""
    errors = []
    for shift in np.linspace(0.0, 1.0 / fs, 5, endpoint=False):
        duration = 0.5 + shift

        def ramp(t, d=duration):
            return 1.6 * t / d

        rec, starts = make_recording(ramp, duration, fs=fs, n_reps=1)
        rep = analyze(rec).reps[0]
        errors.append(rep.end_s - (starts[0] + duration))
    assert abs(np.mean(errors)) < 0.2 / fs
    assert max(abs(e) for e in errors) < 0.6 / fs


@pytest.mark.parametrize("gravity", [True, False])
def test_a_sample_dropped_at_the_lock_out_does_not_break_the_set(gravity):
    """The whole stop can fall into one dropped sample; the rests still anchor every rep."""

    def ramp(t):
        return 1.8 * t / 0.45

    rec, starts = make_recording(
        ramp, 0.45, fs=100.0, n_reps=3, noise=0.03, gravity=gravity, up=(0.2, -0.3, -0.9)
    )
    keep = np.ones(rec.t_s.size, dtype=bool)
    for start in starts:  # drop the sample whose interval holds the stop
        keep[int(np.argmin(np.abs(rec.t_s - (start + 0.45))))] = False
    dropped = Recording("generic-csv", rec.t_s[keep], rec.acc_m_s2[keep], gravity, 100.0)
    reps = analyze(dropped).reps
    assert len(reps) == 3
    for rep, start in zip(reps, starts, strict=True):
        assert rep.start_s == pytest.approx(start, abs=0.02)
        assert rep.peak_velocity_m_s == pytest.approx(1.8, rel=0.05)


# --- what a leg press cannot make --------------------------------------------------------


def _no_overlap(reps) -> bool:
    return all(a.end_s <= b.start_s for a, b in itertools.pairwise(reps))


def test_the_real_jumping_file_is_not_taken_for_a_set(real_fixtures):
    """A person jumping (phyphox, gravity removed): 36 "reps" before, some overlapping, with
    metres of travel. Now none of its movements passes for a rep, and the message says why."""
    data = (real_fixtures / "phyphox-ios-without-g-jumping.csv").read_bytes()
    result = analyze_bytes(data)
    assert _no_overlap(result.reps)
    assert all(rep.displacement_m <= MAX_STROKE_M for rep in result.reps)
    if not result.reps:
        assert result.message.startswith("this does not look like a leg-press set")
        assert "stroke" in result.message and "Upload the recording of the set" in result.message
    else:
        assert "set aside" in result.message


def test_no_real_recording_gives_overlapping_segments(real_fixtures):
    paths = sorted(real_fixtures.glob("*.csv")) + sorted(real_fixtures.glob("*.zip"))
    analysed = 0
    for path in paths:
        try:
            result = analyze_bytes(path.read_bytes(), filename=path.name)
        except RecordingError:
            continue  # e.g. the metadata file: not a recording
        analysed += 1
        segments = find_segments(result.t_s, result.v_m_s, np.zeros_like(result.v_m_s))
        assert _no_overlap(segments), path.name
        assert _no_overlap(result.reps), path.name
        assert all(rep.displacement_m <= MAX_STROKE_M for rep in result.reps), path.name
    assert analysed >= 5


def test_a_movement_longer_than_the_stroke_is_set_aside_and_the_reps_kept():
    rep = (half_sine(0.8, 0.8), 0.8)  # 0.41 m, the model's stroke from 70 deg
    jump = (half_sine(2.4, 0.9), 0.9)  # 1.38 m upwards: no leg press travels that far
    rec, starts = make_recording([rep, jump, rep, rep], 0.0, noise=0.03)
    result = analyze(rec)
    assert [r.start_s for r in result.reps] == pytest.approx(
        [starts[0], starts[2], starts[3]], abs=0.01
    )
    assert all(r.peak_velocity_m_s == pytest.approx(0.8, rel=0.02) for r in result.reps)
    assert result.message.startswith("3 rep(s) kept, 1 upward movement(s) set aside")
    assert re.search(r"travelled 1\.3[78] m upwards", result.message) and "stroke" in result.message
    # the stroke is an option: a machine with a short stroke refuses all of them
    short = analyze(rec, max_displacement_m=0.3)
    assert short.reps == ()
    assert short.message.startswith("this does not look like a leg-press set")
    assert "at most 0.30 m" in short.message


def _oscillation(n_cycles: int, *, rest_after: bool, fs: float = 100.0) -> Recording:
    """1.5 s of rest, then touch-and-go reps (v = 0.6 sin(2 pi t / 1.6), 0.31 m up and down)."""
    rest, period = 1.5, 1.6
    t = np.arange(0.0, rest + n_cycles * period + (1.5 if rest_after else -0.4), FINE)
    moving = (t > rest) & (t < rest + n_cycles * period)
    v = np.where(moving, 0.6 * np.sin(2 * np.pi * (t - rest) / period), 0.0)
    t_s = np.arange(0.0, t[-1] - 1.0 / fs, 1.0 / fs)
    a = (np.interp(t_s + 0.5 / fs, t, v) - np.interp(t_s - 0.5 / fs, t, v)) * fs
    noise = np.random.default_rng(5).normal(0.0, 0.03, (t_s.size, 3))
    return Recording("generic-csv", t_s, np.outer(a + G, [0.0, 0.0, 1.0]) + noise, True, fs)


def test_touch_and_go_reps_are_read_with_or_without_a_rest_after_the_set():
    """Touch-and-go reps between a rest before and after the set are all reps, anchored by
    the rests; without the rest after (the phone stopped mid-set, like the real IMU set's
    continuous squats), the turnarounds anchor them. Until issue 11 only the reps within
    max_unanchored_s of the rest before were kept (2 of 8)."""
    bracketed = analyze(_oscillation(8, rest_after=True))
    assert len(bracketed.reps) == 8 and bracketed.message is None
    assert all(r.displacement_m == pytest.approx(0.306, abs=0.01) for r in bracketed.reps)
    assert _no_overlap(bracketed.reps)
    open_ended = analyze(_oscillation(8, rest_after=False))
    assert len(open_ended.reps) == 8
    # the first push leaves the rest before the set, whose start the turnarounds place late
    travels = [r.displacement_m for r in open_ended.reps]
    assert travels[1:] == pytest.approx([0.306] * 7, abs=0.04)
    assert travels[0] == pytest.approx(0.306, abs=0.08)
    assert _no_overlap(open_ended.reps)
    assert [r.start_kind for r in open_ended.reps][1:] == ["touch_and_go"] * 7


def test_one_upward_movement_is_at_most_one_rep():
    """A push that slows almost to a stop and speeds up again, without the stack coming down,
    is one concentric phase: never two reps that share time."""

    def two_humps(t):
        return np.where(
            t < 0.5, 0.9 * np.sin(np.pi * t / 0.5), 0.02 + 0.3 * np.sin(np.pi * (t - 0.5) / 0.4)
        )

    rec, starts = make_recording(two_humps, 0.9, n_reps=2, noise=0.02)
    reps = analyze(rec).reps
    assert len(reps) == 2
    assert [r.start_s for r in reps] == pytest.approx(starts, abs=0.01)
    assert _no_overlap(reps)


def test_a_pause_running_into_a_slow_lowering_keeps_only_the_pause():
    """A pause at the top followed by a lowering too gentle for the accelerometer is one quiet
    run whose middle already moves (benchmark seed 2026, set 20: the stretch was taken for a
    rest, the next rest was then refused and a rep travelled 1.04 m). The pause alone is kept."""
    fs, tolerance = 50.0, 0.05
    pause, lowering = 33, 57  # samples
    v = np.concatenate([np.zeros(pause), -0.6 / fs * np.arange(1, lowering + 1)])
    v += np.random.default_rng(1).normal(0.0, 0.005, v.size)
    kept = trim_rests(v, [(0, v.size)], tolerance)
    assert kept
    assert all(np.ptp(v[a:b]) <= 2 * tolerance for a, b in kept)
    assert any(a < 5 and b >= pause - 5 for a, b in kept)  # the pause itself


@pytest.mark.parametrize("seed", [1, 3, 4, 8, 14])
def test_a_steady_lowering_after_a_fast_rep_does_not_displace_the_rest_after_it(seed):
    """Fast reps (2.6 m/s), a short pause at the top, a slow 2 s lowering, a short rest, 50 Hz.

    The lowering's steady bottom (0.4 m/s) is quiet for 0.2 s, and the allowance of 20 % of
    the rep's peak on the way to it let it pass as a rest; the true rest after it then failed
    against it, and the next rep merged with the lowering into a 'movement' of about 1 m.
    """
    timing = SetTiming(
        top_pause_s=(0.1, 0.2), top_pause_probability=1.0, eccentric_s=(2.0, 2.0), rest_s=(0.5, 0.7)
    )
    artifacts = PhoneArtifacts(sample_rate_hz=50.0, jitter_fraction=0.02, drop_fraction=0.0)
    s = synthesize_set(
        Athlete(body_mass_kg=80.0, one_rm_kg=250.0, fast_fraction=0.5),
        Machine(),
        Lift(load_kg=90.0),
        n_reps=3,
        artifacts=artifacts,
        timing=timing,
        rng=np.random.default_rng(seed),
    )
    analysis = analyze_bytes(write_recording(s, "generic-csv"))
    assert analysis.message is None
    assert len(analysis.reps) == 3
    for rep, truth in zip(analysis.reps, s.reps, strict=True):
        assert rep.peak_velocity_m_s == pytest.approx(truth.peak_velocity_m_s, rel=0.03)
        assert rep.displacement_m == pytest.approx(truth.displacement_m, abs=0.05)


def test_a_short_opening_rest_is_held_to_its_own_line_not_its_middle_thirds():
    """A first rest of 1.6 s at 100 Hz whose still velocity is the random walk of 0.15 m/s²
    of noise (project generator, seed 11, batching: the line through its middle third
    sloped 0.045 m/s per s by chance, its ends left that line by more than the tolerance,
    the rest was cut to its middle and refused, and the set's first rep was unanchored).
    Before, 13 of these 50 were cut; a run that opens the recording is now held to the
    line from its first sample through its middle third."""
    fs, tolerance, n = 100.0, 0.0275, 160
    cut = 0
    for seed in range(50):
        v = np.cumsum(np.random.default_rng(seed).normal(0.0, 0.15 / fs, n))
        kept = trim_rests(v, [(0, n)], tolerance, round(1.48 * fs))
        cut += not kept or kept[0][1] - kept[0][0] < 0.9 * n
    assert cut == 0
    # the stack leaving it is still no rest
    push = np.concatenate([v, v[-1] + 0.01 * np.arange(1, 41) ** 1.5, np.full(50, 0.5)])
    (kept,) = trim_rests(push, [(0, n + 40)], tolerance, round(1.48 * fs))
    assert kept[0] == 0 and 0.9 * n <= kept[1] <= n + 8
