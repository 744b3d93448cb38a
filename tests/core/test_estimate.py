"""The shared posterior summaries of tti_core.estimate against scipy's normal distribution."""
import math

from scipy.stats import norm

from tti_core.estimate import CONFIDENCE_FRACTION, INTERVAL_LEVEL, gaussian_summary


def test_the_gaussian_interval_holds_its_level_and_the_confidence_its_band():
    tti_s, sd_s = 4.0, 0.7
    lower, upper, confidence = gaussian_summary(tti_s, sd_s)
    truth = norm(tti_s, sd_s)
    assert math.isclose(truth.cdf(upper) - truth.cdf(lower), INTERVAL_LEVEL, rel_tol=1e-12)
    assert math.isclose(truth.cdf(lower), (1 - INTERVAL_LEVEL) / 2, rel_tol=1e-9)
    band = CONFIDENCE_FRACTION * tti_s
    assert math.isclose(confidence, truth.cdf(tti_s + band) - truth.cdf(tti_s - band), rel_tol=1e-12)


def test_a_gaussian_with_no_spread_has_no_confidence_and_a_point_interval():
    lower, upper, confidence = gaussian_summary(4.0, 0.0)
    assert (lower, upper) == (4.0, 4.0)
    assert math.isnan(confidence)
