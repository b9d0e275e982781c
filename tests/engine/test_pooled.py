"""Pooled R across test days (engine.pooled): one R shared by the days, M* free per day."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from engine.day import Body, DayLift, DayResult, assess
from engine.errors import FitError, SolverError
from engine.fit import DEFAULT_MACHINE, MeasuredLift
from engine.params import Machine
from engine.pooled import SCHEMA_VERSION, PooledDay, PooledResult, fit_pooled
from engine.simulate import simulate_batch

TRUE_R = 0.6
LOAD_FRACTIONS = (0.5, 0.7, 0.85)
#: A machine unlike the default one (ramp 30°, no chair): flatter, with a heavy sled.
OTHER_MACHINE = Machine(ramp_angle_rad=math.radians(15.0), chair_mass_kg=40.0)


def _day(
    label: str,
    R: float,
    M: float,
    *,
    seed: int,
    body_mass_kg: float = 80.0,
    machine: Machine = DEFAULT_MACHINE,
    knee: float = 70.0,
    noise: float = 0.03,
    fit_machine: Machine | None = None,
) -> PooledDay:
    """Model curves at 50/70/85 % of M*, 2 reps per load with their own start times and
    white noise [m/s], on ``machine``; the day says it was on ``fit_machine`` (default: the
    same machine)."""
    rng = np.random.default_rng(seed)
    loads = [round(f * M / 2.5) * 2.5 for f in LOAD_FRACTIONS]
    batch = simulate_batch(
        fast_fraction=R,
        one_rm_kg=M,
        load_kg=np.asarray(loads, float),
        knee_angle_deg=knee,
        body_mass_kg=body_mass_kg,
        ramp_angle_rad=machine.ramp_angle_rad,
        chair_mass_kg=machine.chair_mass_kg,
        dt_s=5e-4,
        max_duration_s=5.0,
    )
    lifts = []
    for i, load in enumerate(loads):
        v = np.nan_to_num(batch.v_m_s[i])
        for _ in range(2):
            shift = rng.uniform(-0.02, 0.03)
            t = np.arange(0.0, batch.duration_s[i] - shift, 0.01)
            samples = np.interp(t + shift, batch.t_s, v, left=0.0, right=0.0)
            lifts.append(
                MeasuredLift(float(load), knee, t, samples + noise * rng.standard_normal(t.size))
            )
    return PooledDay(label, tuple(lifts), body_mass_kg, fit_machine or machine)


@pytest.fixture(scope="module")
def block():
    """Three days of one block: R shared, M* rising 5 % a day, body mass changing a little."""
    days = [
        _day(f"day{k}", TRUE_R, 200.0 * 1.05**k, seed=k, body_mass_kg=80.0 + 0.5 * k)
        for k in range(3)
    ]
    fits = [day.fit() for day in days]
    return days, fits, fit_pooled(days, fits)


def _width(estimate) -> float:
    low, high = estimate.ci95
    return high - low


def test_pooled_r_interval_is_narrower_than_any_one_day_s(block) -> None:
    _, _, pooled = block
    own = [_width(d.own_fast_fraction) for d in pooled.days]
    assert _width(pooled.fast_fraction) < min(own)
    # three days of about equal information: about 1/√3 of one day's width
    assert _width(pooled.fast_fraction) < 0.75 * float(np.median(own))


def test_pooled_fit_recovers_a_known_r_and_each_day_s_m_star(block) -> None:
    days, _, pooled = block
    low, high = pooled.fast_fraction.ci95
    assert low <= TRUE_R <= high
    assert pooled.fast_fraction.estimate == pytest.approx(TRUE_R, abs=0.03)
    assert pooled.consistent
    for k, day in enumerate(pooled.days):
        truth = 200.0 * 1.05**k
        assert day.label == days[k].label
        assert day.one_rm_kg.estimate == pytest.approx(truth, rel=0.015)
        assert day.one_rm_kg.ci95[0] <= truth <= day.one_rm_kg.ci95[1]
        # M* at the shared R is tighter than the day's own, whose R is free
        assert _width(day.one_rm_kg) < _width(day.own_one_rm_kg)


def test_a_pool_of_one_day_is_that_day_s_own_fit(block) -> None:
    days, fits, _ = block
    alone = fit_pooled(days[:1], fits[:1])
    own = fits[0]
    assert alone.fast_fraction.estimate == pytest.approx(own.fast_fraction.estimate, abs=2e-3)
    assert alone.fast_fraction.ci95[0] == pytest.approx(own.fast_fraction.ci95_low, abs=3e-3)
    assert alone.fast_fraction.ci95[1] == pytest.approx(own.fast_fraction.ci95_high, abs=3e-3)
    m = alone.days[0].one_rm_kg
    assert m.estimate == pytest.approx(own.one_rm_kg.estimate, rel=2e-3)
    assert m.ci95[0] == pytest.approx(own.one_rm_kg.ci95_low, rel=3e-3)
    assert m.ci95[1] == pytest.approx(own.one_rm_kg.ci95_high, rel=3e-3)
    assert alone.agreement_p == 1.0


def test_days_on_different_machines_and_angles_use_their_own_inputs() -> None:
    first = _day("default machine, 70°", TRUE_R, 200.0, seed=11)
    other = _day("flat sled, 60°", TRUE_R, 200.0, seed=12, machine=OTHER_MACHINE, knee=60.0)
    pooled = fit_pooled([first, other])
    low, high = pooled.fast_fraction.ci95
    assert low <= TRUE_R <= high
    for day in pooled.days:
        assert day.one_rm_kg.estimate == pytest.approx(200.0, rel=0.015)
    assert pooled.days[1].ramp_angle_rad == pytest.approx(OTHER_MACHINE.ramp_angle_rad)
    assert pooled.days[1].chair_mass_kg == OTHER_MACHINE.chair_mass_kg
    assert pooled.days[1].start_knee_angle_deg == 60.0
    # the control: the second day's lifts told the first day's machine misread its M*
    wrong = _day(
        "flat sled, 60°",
        TRUE_R,
        200.0,
        seed=12,
        machine=OTHER_MACHINE,
        knee=60.0,
        fit_machine=DEFAULT_MACHINE,
    )
    misread = fit_pooled([first, wrong]).days[1].one_rm_kg
    assert abs(misread.estimate / 200.0 - 1.0) > 0.05
    assert not misread.ci95[0] <= 200.0 <= misread.ci95[1]


def test_a_change_in_one_day_changes_the_pooled_result(block) -> None:
    days, fits, pooled = block
    changed_day = _day("day2", 0.45, 215.0, seed=2, body_mass_kg=81.0)
    changed = fit_pooled([*days[:2], changed_day], [*fits[:2], changed_day.fit()])
    assert changed.fast_fraction.estimate < pooled.fast_fraction.estimate - 0.01
    assert changed.days[2].one_rm_kg.estimate != pytest.approx(
        pooled.days[2].one_rm_kg.estimate, rel=0.01
    )
    assert changed.days[2].body_mass_kg == 81.0
    # the unchanged days keep their own fits; their M* moves with the pooled R only
    for before, after in zip(pooled.days[:2], changed.days[:2], strict=True):
        assert after.own_fast_fraction == before.own_fast_fraction
    assert changed.to_json() != pooled.to_json()


def test_days_that_disagree_on_r_are_said_to() -> None:
    slow = _day("slow", 0.25, 200.0, seed=21, noise=0.01)
    fast = _day("fast", 0.85, 200.0, seed=22, noise=0.01)
    pooled = fit_pooled([slow, fast])
    assert not pooled.consistent
    assert pooled.agreement_p < 0.05
    assert "disagree" in pooled.message


def test_json_round_trip(block) -> None:
    _, _, pooled = block
    stored = json.loads(json.dumps(pooled.to_json()))
    assert stored["schema_version"] == SCHEMA_VERSION
    assert PooledResult.from_json(stored) == pooled
    with pytest.raises(ValueError, match="schema version"):
        PooledResult.from_json({**stored, "schema_version": SCHEMA_VERSION + 1})
    with pytest.raises(ValueError, match="not a pooled result"):
        PooledResult.from_json({"schema_version": SCHEMA_VERSION})


def test_fits_that_are_not_the_days_fits_are_refused(block) -> None:
    days, fits, _ = block
    with pytest.raises(FitError, match="not a fit of its lifts"):
        fit_pooled(days[:2], [fits[1], fits[0]])
    with pytest.raises(FitError, match="one fit per day"):
        fit_pooled(days, fits[:2])
    with pytest.raises(FitError, match="no test day"):
        fit_pooled([])


def test_a_day_that_cannot_be_fitted_is_named(block) -> None:
    days, _, _ = block
    light = PooledDay("the light day", days[1].lifts, body_mass_kg=5.0)
    with pytest.raises(FitError, match="day 'the light day': body mass"):
        fit_pooled([days[0], light])


def _stored(day: PooledDay) -> dict:
    """The day assessed (engine.day.assess, as the worker does) in its stored JSON form."""
    lifts = [DayLift(lift, float(np.mean(lift.v_m_s))) for lift in day.lifts]
    result = assess(lifts, Body(day.body_mass_kg), day.machine)
    return json.loads(json.dumps(result.to_json(), allow_nan=False))


@pytest.fixture(scope="module")
def stored_block(block):
    days, _, _ = block
    return [_stored(day) for day in days]


def test_a_pool_of_stored_results_is_the_pool_of_the_fits(block, stored_block) -> None:
    days, _, pooled = block
    from_stored = fit_pooled(days, [DayResult.from_json(s) for s in stored_block])
    assert from_stored.fast_fraction.estimate == pytest.approx(
        pooled.fast_fraction.estimate, abs=1e-6
    )
    assert from_stored.fast_fraction.ci95 == pytest.approx(pooled.fast_fraction.ci95, abs=1e-6)
    assert from_stored.agreement_p == pytest.approx(pooled.agreement_p, abs=1e-6)
    for a, b in zip(from_stored.days, pooled.days, strict=True):
        # the stored curves are rounded to a micro-unit: M* moves by far less than its width
        assert a.one_rm_kg.estimate == pytest.approx(b.one_rm_kg.estimate, rel=1e-6)
        assert a.one_rm_kg.ci95 == pytest.approx(b.one_rm_kg.ci95, rel=1e-6)
        assert a.own_fast_fraction == b.own_fast_fraction


def test_a_result_stored_before_the_r_profile_fits_its_day_again(block, stored_block) -> None:
    days, _, pooled = block
    old = {k: v for k, v in stored_block[1].items() if k != "r_profile"} | {"schema_version": 2}
    read = [DayResult.from_json(stored_block[0]), DayResult.from_json(old), None]
    assert read[1].r_profile is None
    mixed = fit_pooled(days, read)
    assert mixed.fast_fraction.estimate == pytest.approx(pooled.fast_fraction.estimate, abs=1e-6)
    assert mixed.days[1].one_rm_kg.estimate == pytest.approx(
        pooled.days[1].one_rm_kg.estimate, rel=1e-6
    )


def test_a_stored_result_of_other_reps_or_another_profile_is_refused(block, stored_block) -> None:
    days, _, _ = block
    # a rep whose samples changed after the fit (read again, edited): not the day's lifts
    edited = json.loads(json.dumps(stored_block[0]))
    edited["reps"][0]["v_m_s"][5] += 0.01
    with pytest.raises(FitError, match="not a fit of its lifts"):
        fit_pooled(days[:2], [DayResult.from_json(edited), DayResult.from_json(stored_block[1])])
    # a stored R profile the day's reps do not reproduce (the ridge rows re-evaluate it):
    # moved by 0.05 in R, about the day's half-width
    shifted = json.loads(json.dumps(stored_block[0]))
    rise = shifted["r_profile"]["rise"]
    shifted["r_profile"]["rise"] = rise[5:] + rise[-1:] * 5
    with pytest.raises(SolverError, match="differs from its fit's profile"):
        fit_pooled(days[:2], [DayResult.from_json(shifted), DayResult.from_json(stored_block[1])])
