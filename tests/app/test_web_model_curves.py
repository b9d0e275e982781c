"""The team map's model curves: the thesis' figures 14-15 ordering, for a real athlete."""

from __future__ import annotations

import numpy as np

from app.web import model_curves


def test_higher_r_lies_higher_and_to_the_left_at_every_load():
    curves = {c.fast_fraction: c for c in model_curves.curves(80.0, 200.0)}
    assert sorted(curves) == [0.0, 0.5, 1.0]
    slow, mid, fast = (curves[r] for r in (0.0, 0.5, 1.0))
    assert slow.loads_kg == mid.loads_kg == fast.loads_kg  # no load failed
    for lo, hi in ((slow, mid), (mid, fast)):
        assert np.all(np.asarray(hi.peak_velocity_m_s) > np.asarray(lo.peak_velocity_m_s))
        assert np.all(np.asarray(hi.time_to_peak_s) < np.asarray(lo.time_to_peak_s))
    # heavier loads: slower peak, later peak (thesis figure 5)
    assert np.all(np.diff(slow.peak_velocity_m_s) < 0)
    assert np.all(np.diff(slow.time_to_peak_s) > 0)


def test_reference_is_the_rounded_team_median_and_curves_are_cached():
    assert model_curves.reference([62.0, 81.0, 90.0], [180.0, 214.0, 260.0]) == (80.0, 210.0)
    assert model_curves.reference([], []) == (80.0, 200.0)
    assert model_curves.curves(80.0, 200.0) is model_curves.curves(80.0, 200.0)
