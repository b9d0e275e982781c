"""The demo tells the truth about time: no test day after today or after its plan's end."""

from __future__ import annotations

import datetime as dt

import pytest

from app.demo import ROSTER, TEST_WEEKS, day_of_test, plan_end, plan_start


@pytest.mark.parametrize("offset", range(14))
def test_every_demo_test_day_lies_between_the_plans_start_and_today(offset: int) -> None:
    today = dt.date(2026, 12, 14) + dt.timedelta(days=offset)  # two weeks from a Monday
    start = plan_start(today)
    days = [day_of_test(start, w, k) for w in TEST_WEEKS for k in range(len(ROSTER))]
    assert start.weekday() == 0
    assert min(days) >= start
    assert max(days) <= today, f"{today:%A}: a test on {max(days)}"
    assert plan_end(start) >= max(days), "the plan ends after its last test"
    # the last test week is the latest the calendar allows: a week later would reach past today
    later = plan_start(today + dt.timedelta(weeks=1))
    assert later == start + dt.timedelta(weeks=1)
