"""The joint ring-and-window estimator: noiseless recovery, calibration, stream faults, bad input."""
import math

import numpy as np
import pytest
from scipy import stats

from tti_core.estimate import ConfidenceKind, Status
from tti_core.estimators.joint.model import default_model
from tti_core.estimators.joint.poisson import METHOD, estimate_joint, stream_cells
from tti_core.evaluation.sampling import draw_fast
from tti_core.evaluation.signals import signal_model, stream_means
from tti_core.physics.atmosphere import preset

CASES = [(5, 500.0, 1000.0, 50.0), (6, 750.0, 3000.0, 50.0), (22, 250.0, 1500.0, 150.0), (14, 1000.0, 300.0, 5.0)]


@pytest.fixture(scope="module")
def model():
    return default_model()


def means(atm, v, r, j):
    return stream_means(signal_model(preset(atm)), j, v, r)


@pytest.mark.parametrize("atm, v, r, j", CASES)
def test_noiseless_windows_give_the_true_tti_inside_the_interval(model, atm, v, r, j):
    m = means(atm, v, r, j)
    est = estimate_joint(m.rings, m.window, model)
    assert est.status in (Status.OK, Status.AT_BOUND) and est.method == METHOD
    assert est.interval_lower_s <= r / v <= est.interval_upper_s
    assert abs(est.tti_s - r / v) <= 2.0 * est.standard_error_s
    if (atm, v, r) == (5, 500.0, 1000.0):  # enough signal to tell the atmosphere (elsewhere a twin may win)
        assert est.atmosphere_index == atm
    assert est.confidence_kind is ConfidenceKind.POSTERIOR_20PCT and 0.0 <= est.confidence <= 1.0
    assert est.fit_cost < 1.0  # noiseless: the deviance of the true template is ~0


def check_calibration(model, cells, n, seed, coverage_limits=None, zms_limits=None):
    """Pooled over the cells' seeded windows: 90 % coverage within the 99.9 % binomial band of 0.9,
    mean (error / sd)^2 within the 99.9 % chi-square band of 1 (or within the limits given)."""
    hits, z2 = 0, []
    for atm, v, r, j in cells:
        draws = draw_fast(means(atm, v, r, j), n, seed=seed)
        for k in range(n):
            e = estimate_joint(draws.rings[k], draws.window[k], model)
            hits += e.interval_lower_s <= r / v <= e.interval_upper_s
            z2.append(((e.tti_s - r / v) / e.standard_error_s) ** 2)
    total = n * len(cells)
    low, high = stats.binom.interval(0.999, total, 0.9) if coverage_limits is None else (
        coverage_limits[0] * total, coverage_limits[1] * total)
    assert low <= hits <= high, (hits / total, low / total, high / total)
    z_low, z_high = stats.chi2.ppf([0.0005, 0.9995], total) / total if zms_limits is None else zms_limits
    assert z_low <= np.mean(z2) <= z_high, np.mean(z2)


def test_ninety_percent_intervals_cover_and_errors_match_the_reported_sd(model):
    """ATM 5, 500 m/s, 1000 m, 50 mW/sr: 200 seeded windows."""
    check_calibration(model, [(5, 500.0, 1000.0, 50.0)], 200, seed=11)


@pytest.mark.slow
def test_calibration_on_the_thesis_cells_of_three_atmospheres(model):
    """The 8 thesis cells (docs/design.md 8) in ATM 5, 6 and 22, 100 windows each (2,400 in all).

    Calibrated as issue 9 states it: coverage 85 to 95 %; mean (error / sd)^2 within 0.8 to 1.25.
    With the intensity prior these 2,400 windows cover 92.1 % with a mean of 0.90: slightly
    conservative, outside the 99.9 % bands of exact calibration that the 200-window test asserts.
    """
    from tti_core.evaluation.cases import THESIS_CELLS

    check_calibration(model, [(a, v, r, 50.0) for a in (5, 6, 22) for v, r in THESIS_CELLS], 100, seed=12,
                      coverage_limits=(0.85, 0.95), zms_limits=(0.8, 1.25))


def test_consistent_streams_split_into_the_four_annuli():
    rings = np.array([[5, 9, 2]] * 20)
    window = np.tile([1, 1, 1, 1, 1, 1, 1, 0, 0, 0], 20)  # 7 a bin: A = 5, B = 2, C = 7, D = 2
    mode, cells, fault = stream_cells(rings, window)
    assert (mode, fault) == ("joint", "")
    np.testing.assert_array_equal(cells.reshape(20, 4)[0], [5, 2, 7, 2])


@pytest.mark.parametrize("rings, window, mode, words", [
    (np.full((20, 3), 5.0), None, "rings", "window stream unusable (missing)"),
    (None, np.full(200, 3.0), "window", "ring stream unusable (missing)"),
    (np.full((20, 3), 5.0), np.full(200, 3.0), "rings", "inconsistent"),  # window bin 30 > rings 1 + 2 = 10
    (np.full((20, 3), 5.0), np.full(199, 3.0), "rings", "shape (199,)"),
    (np.full((20, 3), np.nan), np.full(200, 1.0), "window", "NaN"),
])
def test_an_unusable_stream_leaves_the_other(rings, window, mode, words):
    got, _, fault = stream_cells(rings, window)
    assert got == mode and words in fault


def test_a_stream_fault_is_flagged_and_estimated_from_the_other_stream(model):
    m = means(5, 500.0, 1000.0, 50.0)
    draws = draw_fast(m, 1, seed=2)
    for rings, window, words in ((draws.rings[0], None, "rings alone"), (None, draws.window[0], "window alone")):
        est = estimate_joint(rings, window, model)
        assert est.status is Status.STREAM_FAULT and words in est.message
        assert math.isfinite(est.tti_s) and est.interval_lower_s <= est.tti_s <= est.interval_upper_s
        assert not est.valid  # a consumer must opt in to a single-stream value


@pytest.mark.parametrize("rings, window, status", [
    (None, None, Status.BAD_INPUT),
    ("rings", [1, 2], Status.BAD_INPUT),
    (np.zeros((20, 3)), np.zeros(200), Status.NO_SIGNAL),
    (np.full((20, 3), -1.0), np.full(200, np.inf), Status.BAD_INPUT),
])
def test_bad_input_is_an_invalid_estimate_not_an_exception(model, rings, window, status):
    est = estimate_joint(rings, window, model)
    assert est.status is status and not est.valid and est.message
