"""Monte Carlo draws of a case: the fast path's exact joint law, seeds keyed by repetition, and
the fast path against rendered images reduced by the rings code (the full path)."""
import numpy as np
import pytest

from tti_core.evaluation.cases import make_case
from tti_core.evaluation.estimators import ESTIMATORS
from tti_core.evaluation.sampling import draw_fast, draw_full
from tti_core.evaluation.signals import signal_model, stream_means

Z = 4.0  # Monte Carlo tolerance in standard errors (two-sided, a false alarm about once in 16,000)
CASE = make_case("sampling", 1500.0, 500.0, 50.0, atmosphere=5, seed=11)


def means_of(case, n_frames=200):
    model = signal_model(case.make_atmosphere(), case.azimuth_deg, case.elevation_deg)
    return stream_means(model, case.intensity_mw_sr, case.velocity_mps, case.range_m, n_frames=n_frames)


def assert_poisson(counts: np.ndarray, mu: np.ndarray):
    """Counts (reps, ...) of independent Poisson(mu) cells: the z-scores pooled over cells have mean 0
    and mean square 1 within Z standard errors (the z-scores' fourth moment is 3 + 1/mu)."""
    z = (counts - mu) / np.sqrt(mu)
    n = z.size
    assert abs(z.mean()) <= Z / np.sqrt(n), z.mean()
    spread = np.sqrt(np.mean(2.0 + 1.0 / np.broadcast_to(mu, counts.shape)) / n)
    assert abs(np.mean(z**2) - 1.0) <= Z * spread, np.mean(z**2)


def test_fast_path_draws_both_streams_with_their_joint_poisson_law():
    means = means_of(CASE)
    reps = 3000
    draws = draw_fast(means, reps, CASE.seed)
    assert draws.rings.shape == (reps, 20, 3) and draws.window.shape == (reps, 200)
    assert_poisson(draws.window, means.window)
    for ring in range(3):
        assert_poisson(draws.rings[..., ring], means.rings[:, ring])
    # the overlap: cov(ring 0, window bin) = var(ring 0) = its mean a; cov(ring 1, window bin) = b, the
    # window's share outside ring 0. Sample covariance of (A, A + B): sd sqrt((a + 2 a^2 + a b) / reps).
    window_bins = draws.window.reshape(reps, 20, 10).sum(axis=-1)
    a = means.rings[:, 0]
    b = means.window_bins - a
    for ring, expected, other in ((0, a, b), (1, b, a)):
        x, w = draws.rings[..., ring], window_bins
        cov = ((x - x.mean(0)) * (w - w.mean(0))).sum(0) / (reps - 1)
        sd = np.sqrt((expected + 2 * expected**2 + expected * other) / reps)
        assert abs(np.sum(cov - expected)) <= Z * np.sqrt(np.sum(sd**2)), (ring, cov / expected)
    assert not draws.saturated.any()


def test_repetition_r_is_the_same_whatever_the_number_drawn():
    means = means_of(CASE)
    many, few = draw_fast(means, 30, CASE.seed), draw_fast(means, 10, CASE.seed)
    np.testing.assert_array_equal(many.rings[:10], few.rings)
    np.testing.assert_array_equal(many.window[:10], few.window)
    assert not np.array_equal(draw_fast(means, 10, CASE.seed + 1).window, few.window)


#: Ring sums around the ESTIMATED AOA differ from the fixed-AOA means beyond Monte Carlo error: with
#: the source at the centre of the +x face (a pixel corner) the AOA comes out about 0.3 deg off and
#: ring 1 loses 1.2 to 1.6 % to rings 0 and 2 (measured, 6 repetitions of 200 frames at 1 and 2 km,
#: ATM 5). The window (10 deg) does not see it. The tests allow this much, relative, on the rings.
AOA_ESTIMATE_ALLOWANCE = 0.03


def test_full_path_with_the_true_aoa_has_the_fast_path_law():
    """Rendered frames, rings summed around the true AOA: exactly the fast path's Poisson law
    (20 frames a repetition here; the slow test runs whole windows)."""
    frames, reps = 20, 20
    means = means_of(CASE, frames)
    draws = draw_full(CASE, reps, n_frames=frames, known_aoa=True)
    assert draws.rings.shape == (reps, 2, 3) and draws.window.shape == (reps, frames)
    assert_poisson(draws.window, means.window)
    for ring in range(3):
        assert_poisson(draws.rings[..., ring], means.rings[:, ring])
    assert not (draws.saturated.any() or draws.lost.any())


def test_full_path_with_the_aoa_rings_code_agrees_within_the_aoa_allowance():
    frames, reps = 20, 20
    means = means_of(CASE, frames)
    draws = draw_full(CASE, reps, n_frames=frames)
    assert not (draws.saturated.any() or draws.lost.any())
    assert np.all(draws.aoa_error_rad < np.radians(1.0))  # within 1.5 pixels
    assert_poisson(draws.window, means.window)
    for ring in range(3):
        mu = means.rings[:, ring]
        se = np.sqrt(mu.sum() / reps)
        assert abs(draws.rings[..., ring].mean(axis=0).sum() - mu.sum()) <= Z * se + AOA_ESTIMATE_ALLOWANCE * mu.sum()


def assert_same_distribution(fast: np.ndarray, full: np.ndarray, what: str):
    """Two independent samples: means within Z combined standard errors, and mean squares too."""
    for f, g, name in ((fast, full, "mean"), (fast**2, full**2, "mean square")):
        se = np.sqrt(f.var(ddof=1) / f.size + g.var(ddof=1) / g.size)
        assert abs(f.mean() - g.mean()) <= Z * se, (what, name, f.mean(), g.mean(), se)


@pytest.mark.slow
@pytest.mark.parametrize("atmosphere, range_m, velocity_mps, azimuth_deg", [(5, 1000.0, 500.0, 0.0),
                                                                            (4, 2000.0, 750.0, 30.0)])
def test_fast_and_full_paths_agree_on_the_estimators(atmosphere, range_m, velocity_mps, azimuth_deg):
    """Whole windows through the aoa_rings code: every estimator's errors have the same mean and
    mean square as on the fast path, within Monte Carlo error."""
    case = make_case("agree", range_m, velocity_mps, 50.0, atmosphere=atmosphere, azimuth_deg=azimuth_deg,
                     elevation_deg=-10.0 if azimuth_deg else 0.0, seed=5)
    reps = 60
    means = means_of(case)
    full = draw_full(case, reps)
    fast = draw_fast(means, 4 * reps, case.seed)
    assert not (full.saturated.any() or full.lost.any())
    assert_poisson(full.window, means.window)
    for key in ("pm-thesis", "pm-poisson", "cf-thesis", "cf-profile"):
        est = ESTIMATORS[key]
        errors = [np.array([e.tti_s - case.tti_s for e in est.estimate(d, d.reps) if e.valid]) for d in (fast, full)]
        assert_same_distribution(*errors, key)
