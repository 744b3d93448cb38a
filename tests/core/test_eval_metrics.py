"""Per-case metrics of an estimator's repetitions and their exact pooling over cases."""
import math

import numpy as np
import pytest

from tti_core.estimate import Estimate, Status
from tti_core.evaluation.metrics import case_metrics, coverage_band, group, pool


def estimate(tti, lower=math.nan, upper=math.nan, confidence=math.nan, status=Status.OK, se=math.nan):
    return Estimate("test", status, tti_s=tti, interval_lower_s=lower, interval_upper_s=upper, confidence=confidence,
                       standard_error_s=se)


def test_case_metrics_of_known_repetitions():
    truth = 2.0
    reps = [estimate(1.9, 1.5, 2.5, 0.8, se=0.1), estimate(2.3, 2.1, 2.6, 0.6, se=0.2),
            estimate(2.0, 1.0, math.inf, 0.4, Status.AT_BOUND),
            Estimate("test", Status.DIVERGED), estimate(2.5)]
    m = case_metrics(reps, truth)
    errors = np.array([-0.1, 0.3, 0.0, 0.5])
    assert (m["reps"], m["n_valid"], m["valid_fraction"]) == (5, 4, 0.8)
    assert m["mean_tti_s"] == pytest.approx(2.175) and m["bias_s"] == pytest.approx(errors.mean())
    assert m["rms_s"] == pytest.approx(np.sqrt(np.mean(errors**2)))
    assert m["within_20pct"] == pytest.approx(3 / 5)  # 2.5 is 25 % off, the diverged run counts as a miss
    assert m["at_bound_fraction"] == pytest.approx(1 / 5)
    assert (m["n_interior"], m["rms_interior_s"]) == (3, pytest.approx(np.sqrt(np.mean(errors[[0, 1, 3]] ** 2))))
    assert (m["n_interval"], m["coverage"]) == (3, pytest.approx(2 / 3))  # 2.1..2.6 misses the truth
    assert m["median_interval_width_s"] == pytest.approx(1.0) and m["mean_confidence"] == pytest.approx(0.6)
    assert m["statuses"] == "AT_BOUND:1 DIVERGED:1 OK:3"
    assert m["median_abs_error_s"] == pytest.approx(0.2)
    assert (m["n_se"], m["zms"]) == (2, pytest.approx((1.0 + 1.5**2) / 2))


def test_no_estimate_at_all_gives_nan_not_an_error():
    m = case_metrics([Estimate("test", Status.SINGULAR)] * 3, 4.0)
    assert m["valid_fraction"] == 0 and math.isnan(m["rms_s"]) and math.isnan(m["coverage"])


def test_pooling_equals_the_metrics_of_all_repetitions_together():
    rng = np.random.default_rng(3)
    truth = 3.0
    per_case, everything = [], []
    for n in (7, 12, 5):
        reps = [estimate(truth + e, truth + e - 1.0, truth + e + w, se=w, status=Status.AT_BOUND if e < -0.5 else Status.OK)
                if e < 1.5 else Estimate("test", Status.DIVERGED)
                for e, w in zip(rng.normal(0.2, 0.8, n), rng.uniform(0.5, 2.0, n))]
        per_case.append({**case_metrics(reps, truth), "tti_s": truth, "crlb_s": 0.5})
        everything += reps
    pooled, direct = pool(per_case), case_metrics(everything, truth)
    assert 0 < direct["at_bound_fraction"] < 1
    for key in ("valid_fraction", "mean_tti_s", "bias_s", "rms_s", "within_20pct", "coverage", "zms",
                "at_bound_fraction", "rms_interior_s"):
        assert pooled[key] == pytest.approx(direct[key], rel=1e-12), key
    assert pooled["n_interval"] == direct["n_interval"] and pooled["cases"] == 3
    low, high = pooled["coverage_band"]
    assert low < pooled["coverage"] < high


def test_coverage_band_is_the_exact_binomial_interval():
    low, high = coverage_band(90, 100)
    assert (low, high) == pytest.approx((0.8238, 0.9510), abs=5e-4)  # Clopper-Pearson 95 %
    assert all(math.isnan(x) for x in coverage_band(0, 0))


def test_group_keeps_first_appearance_order():
    rows = [{"a": 2, "b": 1}, {"a": 1, "b": 1}, {"a": 2, "b": 3}]
    assert list(group(rows, "a")) == [(2,), (1,)] and len(group(rows, "a", "b")) == 3
