"""Poisson matcher on the toy set: off-grid refinement, exact shortlist, posterior summaries, bad input.

The Monte Carlo cells on the physics are in test_param_match_physics.py.
"""
from dataclasses import replace

import numpy as np
import pytest

from param_match_toy import BAD_WINDOWS, toy_set, toy_window
from tti_core.estimate import ConfidenceKind, Status
from tti_core.estimators.param_match.dispatch import MATCHERS, estimate
from tti_core.estimators.likelihood import intensity_term
from tti_core.estimators.param_match.poisson import (MASS_CUT, _candidates, _entries_with_mass, _gemm_bounds,
                                                     estimate_poisson, estimate_poisson_batch)
from tti_core.estimators.param_match.thesis import estimate_exhaustive


@pytest.mark.parametrize("atm, velocity_mps, range_m", [
    (4, 512.3, 2010.7), (4, 500.0, 1000.0), (10, 733.3, 3333.3), (20, 260.0, 180.0), (16, 1037.0, 4187.0)])
def test_refinement_removes_the_grid_quantization(atm, velocity_mps, range_m):
    """Noiseless (bright) off-grid windows: errors within a fifth of a grid step (25 m, 25 m/s)."""
    cset = toy_set()
    z = np.round(toy_window(atm, velocity_mps, range_m, 4000.0))
    est = estimate_poisson(z, cset)
    assert est.atmosphere_index == atm + 1 and est.status == Status.OK
    assert abs(est.range_m - range_m) <= 5.0
    assert abs(est.velocity_mps - velocity_mps) <= 5.0
    assert est.tti_s == pytest.approx(range_m / velocity_mps, rel=2e-3)
    assert est.intensity_mw_sr == pytest.approx(4000.0, rel=2e-2)
    grid = estimate_exhaustive(z, cset)  # the thesis variant is held to the entries
    assert abs(est.tti_s - range_m / velocity_mps) <= abs(grid.tti_s - range_m / velocity_mps) + 1e-4


def test_projection_bound_keeps_exactly_the_entries_with_mass():
    cset = toy_set()
    rng = np.random.default_rng(20)
    for window in (toy_window(4, 500, 1000, 50), toy_window(4, 250, 3000, 15), toy_window(22, 980, 800, 5),
                   toy_window(26, 200, 3000, 500), toy_window(0, 1100, 150, 500)):
        counts = rng.poisson(window).reshape(60).astype(float)
        shape = cset.log_p @ counts
        screen = cset.log_p @ counts.astype(np.float32)  # the batch's float32 GEMM, one column
        for with_intensity, every in ((False, shape),
                                      (True, shape + intensity_term(counts.sum(), np.log(cset.total_per_mw_sr)))):
            for bounds in (None, _gemm_bounds(screen)):  # the PCA bounds, and the GEMM's
                keep, scores, best_shape = _entries_with_mass(cset, counts, with_intensity, bounds)
                np.testing.assert_array_equal(keep, np.flatnonzero(every >= every.max() - MASS_CUT))
                np.testing.assert_allclose(scores, every[keep], rtol=1e-12)
                assert best_shape == pytest.approx(shape.max(), rel=1e-12)


def test_gemm_bound_holds_and_is_tight():
    """The float32 GEMM's error bound covers the float64 scores, and is tight enough that a bright
    window (1.5 million counts, bound 42 against MASS_CUT 20) has only a handful of entries scored exactly."""
    cset = toy_set()
    counts = np.random.default_rng(23).poisson(toy_window(4, 500, 1000, 500)).reshape(60).astype(float)
    exact = cset.log_p.astype(np.float64) @ counts
    bounds = _gemm_bounds(cset.log_p @ counts.astype(np.float32))
    assert np.all(bounds.upper >= exact) and bounds.level <= exact.max() - MASS_CUT
    assert _candidates(bounds, bounds.level).size <= 10


def test_batch_agrees_with_one_window_at_a_time():
    """estimate_poisson_batch (one GEMM for all windows) gives estimate_poisson's estimates to
    rounding, bad windows included, and a flat likelihood's too."""
    cset = toy_set()
    rng = np.random.default_rng(24)
    windows = [rng.poisson(toy_window(4, 500, 2000, 50)) for _ in range(3)]
    windows += [rng.poisson(toy_window(22, 980, 3000, 0.5)), BAD_WINDOWS[0][0], rng.poisson(toy_window(4, 250, 3000, 15))]
    numbers = ("tti_s", "standard_error_s", "interval_lower_s", "interval_upper_s", "confidence", "intensity_mw_sr",
               "fit_cost", "range_m", "velocity_mps")
    for one, batched in zip((estimate_poisson(w, cset) for w in windows), estimate_poisson_batch(windows, cset)):
        for field in numbers:
            assert getattr(batched, field) == pytest.approx(getattr(one, field), rel=1e-9, abs=1e-12, nan_ok=True)
        assert replace(batched, **{f: getattr(one, f) for f in numbers + ("compute_time_s",)}) == one


def test_posterior_summaries_are_consistent():
    cset = toy_set()
    rng = np.random.default_rng(21)
    for window in (toy_window(4, 500, 2000, 50), toy_window(4, 250, 3000, 15), toy_window(22, 980, 800, 5)):
        est = estimate_poisson(rng.poisson(window), cset)
        assert est.valid and est.confidence_kind == ConfidenceKind.POSTERIOR_20PCT
        assert est.interval_lower_s < est.tti_s < est.interval_upper_s and est.interval_level == 0.90
        assert 0.0 < est.standard_error_s < est.interval_upper_s - est.interval_lower_s
        assert 0.0 <= est.confidence <= 1.0 and est.fit_cost >= 0.0
        assert 1 <= est.atmosphere_index <= 27 and est.iterations >= cset.n_entries
    bright = estimate_poisson(rng.poisson(toy_window(4, 500, 1000, 50)), cset)
    dim = estimate_poisson(rng.poisson(toy_window(4, 250, 3000, 15)), cset)
    assert bright.confidence > 0.99 > 0.8 > dim.confidence  # the posterior knows which is which


def test_deviance_is_near_its_degrees_of_freedom_when_the_model_fits():
    cset = toy_set()
    rng = np.random.default_rng(22)
    deviances = [estimate_poisson(rng.poisson(toy_window(4, 500, 2000, 50)), cset).fit_cost for _ in range(40)]
    assert 40 < np.mean(deviances) < 70  # about chi-square, 59 dof less the fitted parameters


def test_edge_of_the_grid_is_flagged_at_bound():
    est = estimate_poisson(toy_window(4, 500, 4500, 50), toy_set())
    assert est.status == Status.AT_BOUND and est.valid and est.tti_s <= 4500 / 500 + 1e-9


@pytest.mark.parametrize("window, status", BAD_WINDOWS)
def test_bad_windows_give_an_invalid_estimate(window, status, recwarn):
    est = estimate_poisson(window, toy_set())
    assert est.status == Status[status] and not est.valid and est.message
    assert len(recwarn) == 0


def test_estimators_by_method_name():
    window = toy_window(4, 500, 2000, 50)
    untimed = lambda est: replace(est, compute_time_s=0.0)
    for method, estimator in MATCHERS.items():
        assert untimed(estimate(window, method, toy_set())) == untimed(estimator(window, toy_set()))
        assert estimate(window, method, toy_set()).method == method
    with pytest.raises(ValueError, match="method = 'curve_fit' is not accepted"):
        estimate(window, "curve_fit", toy_set())


def test_every_shape_score_equals_one_upcast_gemv():
    """The chunked float64 scores of a flat likelihood are those of upcasting the whole view."""
    from tti_core.estimators.param_match.poisson import UPCAST_ROWS, _every_shape_score
    cset = toy_set()
    assert cset.n_entries > 2 * UPCAST_ROWS
    counts = np.random.default_rng(21).poisson(2.0, 60).astype(float)
    np.testing.assert_array_equal(_every_shape_score(cset, counts), cset.log_p.astype(np.float64) @ counts)
