"""fit_lifts finds the SSE minimum at every protocol, heavy loads included (issue 12, finding 1).

Sets of 3 reps at 90/100/110 % M* ("heavy") or 30/70/110 % M* ("wide") from 70°, all
liftable (from 70° the 1RM is ≈ 1.28 M*). Before the fix, the search's profile
stencils stayed where the coarse ridge put them (≈ 1 % low in M*) and never reached
the valley: R off by up to 0.05, the SSE at the truth 100-5,000× below the estimate's,
and intervals excluding the truth.

Two kinds of data, from the same six athletes (R 0.2-0.8, M* 150-300 kg, body mass
60-100 kg):

- noiseless model curves at a reference-accurate step (0.5 ms, four times finer
  than the fit's): the estimate must be exact and its SSE no higher than the
  truth's, i.e. the search found the minimum;
- the same curves with a small white measurement noise, so that the 95 % intervals
  have a width set by the noise: the search must end at least as low as the truth,
  and the intervals must cover the truth (5 of 6 athletes). (On noiseless curves
  the intervals shrink to the forward model's own time-discretisation error, about
  ±0.0005 in R, and miss the truth at every protocol, the default one included: a
  property of noiseless data, not of the search.)
"""

from __future__ import annotations

import numpy as np
import pytest

from engine.fit import DEFAULT_MACHINE, MeasuredLift, fit_lifts
from engine.fit_problem import _FINE_DT_S, _setup
from engine.simulate import simulate_batch

#: (R, M* [kg], body mass [kg]) of the test athletes.
ATHLETES = (
    (0.21, 290.0, 62.0),
    (0.32, 205.0, 95.0),
    (0.47, 220.0, 80.0),
    (0.60, 168.0, 70.0),
    (0.74, 225.0, 88.0),
    (0.79, 152.0, 100.0),
)
PROTOCOLS = {"heavy": (0.90, 1.00, 1.10), "wide": (0.30, 0.70, 1.10)}
#: White measurement noise of the second kind of data [m/s] (the phone chain leaves ≈ 0.03).
NOISE_M_S = 0.005


def _set(R, M, bm, fractions, *, noise_m_s=0.0, reps=3, fs=100.0, seed=0):
    """Model velocity curves of ``reps`` reps per load, sampled at ``fs`` with random starts."""
    rng = np.random.default_rng(seed)
    loads = np.array(fractions) * M
    batch = simulate_batch(
        fast_fraction=R, one_rm_kg=M, load_kg=loads, body_mass_kg=bm, dt_s=5e-4, max_duration_s=10.0
    )
    assert not batch.failed.any()
    lifts = []
    for i, load in enumerate(loads):
        v = np.nan_to_num(batch.v_m_s[i])
        for _ in range(reps):
            shift = rng.uniform(-0.02, 0.03)
            t = np.arange(0.0, batch.duration_s[i] - shift, 1.0 / fs)
            samples = np.interp(t + shift, batch.t_s, v, left=0.0, right=0.0)
            lifts.append(
                MeasuredLift(
                    float(load), 70.0, t, samples + noise_m_s * rng.standard_normal(t.size)
                )
            )
    return lifts


def _sse(lifts, bm, R, M) -> np.ndarray:
    setup = _setup(lifts, bm, 0.48, 0.075, DEFAULT_MACHINE)
    sse, _, _ = setup.sse(np.asarray(R, float), np.asarray(M, float), _FINE_DT_S)
    return sse


@pytest.mark.slow
@pytest.mark.parametrize("protocol", sorted(PROTOCOLS))
def test_noiseless_heavy_and_wide_sets_are_recovered_exactly(protocol) -> None:
    misses = []
    for k, (R, M, bm) in enumerate(ATHLETES):
        lifts = _set(R, M, bm, PROTOCOLS[protocol], seed=k)
        fit = fit_lifts(lifts, body_mass_kg=bm)
        r_hat, m_hat = fit.fast_fraction.estimate, fit.one_rm_kg.estimate
        sse_truth, sse_hat = _sse(lifts, bm, [R, r_hat], [M, m_hat])
        if abs(r_hat - R) > 0.01 or abs(m_hat / M - 1) > 0.005 or sse_hat > 1.5 * sse_truth:
            misses.append(
                f"R {R} -> {r_hat:.3f}, M* {M} -> {m_hat:.1f}, SSE x{sse_hat / sse_truth:.3g}"
            )
    assert not misses, f"{protocol}: " + "; ".join(misses)


@pytest.mark.slow
@pytest.mark.parametrize("protocol", sorted(PROTOCOLS))
def test_intervals_cover_the_truth_on_heavy_and_wide_sets(protocol) -> None:
    # The search must end at least as low as the truth (a candidate it could have found),
    # to a tenth of the interval threshold; the 95 % intervals must cover the truth in 5
    # of the 6 athletes (one miss is allowed: with calibrated intervals 2+ misses in 6 have
    # probability 3 %; the wide set's athlete 4 misses by 0.001 in R, at 1.5 Δ, with its
    # estimate at the exact profile minimum).
    worse, r_misses, m_misses = [], [], []
    for k, (R, M, bm) in enumerate(ATHLETES):
        lifts = _set(R, M, bm, PROTOCOLS[protocol], noise_m_s=NOISE_M_S, seed=10 + k)
        fit = fit_lifts(lifts, body_mass_kg=bm)
        r, m = fit.fast_fraction, fit.one_rm_kg
        sse_truth, sse_hat = _sse(lifts, bm, [R, r.estimate], [M, m.estimate])
        if sse_hat > sse_truth + 0.1 * fit.noise.threshold:
            worse.append(f"R {R}: SSE {sse_hat:.4g} at the estimate, {sse_truth:.4g} at the truth")
        if not r.contains(R):
            r_misses.append(f"R {R} -> {r.estimate:.3f} [{r.ci95_low:.3f}, {r.ci95_high:.3f}]")
        if not m.contains(M):
            m_misses.append(f"M* {M} -> {m.estimate:.1f} [{m.ci95_low:.1f}, {m.ci95_high:.1f}]")
    assert not worse, f"{protocol}: " + "; ".join(worse)
    assert len(r_misses) <= 1, f"{protocol}: " + "; ".join(r_misses)
    assert len(m_misses) <= 1, f"{protocol}: " + "; ".join(m_misses)


class _Bowl:
    """A stand-in objective: SSE = (log M* − c(R))² · curvature, exactly quadratic, with
    its valley far from where the stencils start; ``sse`` counts its calls."""

    def __init__(self, valley, log_m_low=-10.0, curvature=100.0):
        self.valley, self.log_m_low, self.curvature, self.calls = valley, log_m_low, curvature, 0

    def sse(self, R, M, dt_s):
        from engine.alignment import Misfit

        self.calls += 1
        sse = self.curvature * (np.log(M) - self.valley(R)) ** 2
        misfit = Misfit(sse, sse[:, None], np.zeros((sse.size, 1)))
        return sse, misfit, np.zeros((sse.size, 1, 2))


def test_stencils_move_until_the_vertex_lies_inside() -> None:
    from engine.fit_search import _ridge_rows

    R = np.linspace(0.0, 1.0, 5)
    bowl = _Bowl(lambda r: 5.0 + 0.1 * r)  # valley 5-10 % above the start, at 0.2 % steps
    rows = _ridge_rows(bowl, R, np.full(R.size, 5.0), 0.002, np.arange(-2, 3), 1e-3)
    assert rows.c == pytest.approx(5.0 + 0.1 * R, abs=1e-9)
    assert rows.a == pytest.approx(0.0, abs=1e-12)
    assert rows.b == pytest.approx(100.0)
    assert 2 < rows.stencil_calls == bowl.calls <= 8


def test_a_valley_below_the_feasibility_bound_settles_on_the_bound() -> None:
    from engine.fit_search import _ridge_rows

    bowl = _Bowl(lambda r: np.full_like(r, 4.0), log_m_low=5.0)
    rows = _ridge_rows(bowl, np.array([0.5]), np.array([5.1]), 0.01, np.arange(-2, 3), 1e-3)
    assert rows.c[0] == pytest.approx(5.0)
    assert bowl.calls <= 3


def test_a_valley_out_of_reach_is_a_solver_error() -> None:
    from engine.errors import SolverError
    from engine.fit_search import _ridge_rows

    bowl = _Bowl(lambda r: np.full_like(r, 50.0))
    with pytest.raises(SolverError, match="did not find the SSE valley"):
        _ridge_rows(bowl, np.array([0.5]), np.array([5.0]), 0.002, np.arange(-2, 3), 1e-3)
