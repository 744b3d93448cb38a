"""Poisson matcher: off-grid refinement, posterior summaries, Monte Carlo against the thesis variant."""
from dataclasses import replace

import numpy as np
import pytest

from param_match_mc import assert_coverage, assert_matches_reference, assert_poisson_no_worse, run_cell
from param_match_toy import BAD_WINDOWS, toy_set, toy_window
from tti_core.estimate import ConfidenceKind, Status
from tti_core.param_match import ESTIMATORS, estimate
from tti_core.param_match_poisson import MASS_CUT, _entries_with_mass, estimate_poisson
from tti_core.param_match_thesis import estimate_exhaustive


@pytest.mark.parametrize("atm, velocity_mps, range_m", [
    (4, 512.3, 2010.7), (4, 500.0, 1000.0), (10, 733.3, 3333.3), (20, 260.0, 180.0), (16, 1037.0, 4187.0)])
def test_refinement_removes_the_grid_quantization(atm, velocity_mps, range_m):
    """Noiseless (very bright) off-grid windows: errors within a fifth of a grid step (25 m, 25 m/s)."""
    cset = toy_set()
    z = np.round(toy_window(atm, velocity_mps, range_m, 5000.0))
    est = estimate_poisson(z, cset)
    assert est.atmosphere_index == atm + 1 and est.status == Status.OK
    assert abs(est.range_m - range_m) <= 5.0
    assert abs(est.velocity_mps - velocity_mps) <= 5.0
    assert est.tti_s == pytest.approx(range_m / velocity_mps, rel=2e-3)
    assert est.intensity_mw_sr == pytest.approx(5000.0, rel=2e-2)
    grid = estimate_exhaustive(z, cset)  # the thesis variant is held to the entries
    assert abs(est.tti_s - range_m / velocity_mps) <= abs(grid.tti_s - range_m / velocity_mps) + 1e-4


def test_projection_bound_keeps_exactly_the_entries_with_mass():
    cset = toy_set()
    rng = np.random.default_rng(20)
    for window in (toy_window(4, 500, 1000, 50), toy_window(4, 250, 3000, 15), toy_window(22, 980, 800, 5),
                   toy_window(26, 200, 4400, 5), toy_window(0, 1100, 150, 500)):
        counts = rng.poisson(window).reshape(60).astype(float)
        keep, scores = _entries_with_mass(cset, counts)
        every = cset.log_p @ counts
        np.testing.assert_array_equal(keep, np.flatnonzero(every >= every.max() - MASS_CUT))
        np.testing.assert_allclose(scores, every[keep], rtol=1e-12)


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
    assert bright.confidence > 0.99 > 0.6 > dim.confidence  # the posterior knows which is which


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


#: Toy cells (atmosphere position, velocity m/s, range m, intensity mW/sr) and, per variant, the
#: (bias s, rms s, sd of the squared error s^2) of run_cell(..., runs=2000, seed=1000): the
#: reference that shorter runs with other seeds must agree with within their Monte Carlo error
#: (a regression check of behaviour; param_match_mc.reference computes the triple).
TOY_CELLS = {
    (4, 500.0, 1000.0, 50.0): {"thesis": (-0.00132, 0.02611, 0.00919), "thesis_exhaustive": (-0.00132, 0.02611, 0.00919),
                               "poisson": (0.00010, 0.01185, 0.00019)},
    (4, 500.0, 2000.0, 50.0): {"thesis": (0.30710, 0.96553, 2.41064), "thesis_exhaustive": (0.23596, 0.91558, 1.52272),
                               "poisson": (0.42758, 0.78261, 0.98506)},
    (4, 512.3, 2012.7, 50.0): {"thesis": (0.29960, 0.97701, 2.35297), "thesis_exhaustive": (0.24708, 0.96861, 2.48119),
                               "poisson": (0.43967, 0.83392, 1.33350)},
}


def check_cell(cell_key, runs, seed):
    atm, velocity_mps, range_m, intensity = cell_key
    cell = run_cell(toy_set(), toy_window(atm, velocity_mps, range_m, intensity), range_m / velocity_mps, runs, seed)
    for variant, ref in TOY_CELLS[cell_key].items():
        assert_matches_reference(cell, variant, *ref)
    assert_poisson_no_worse(cell, "thesis")
    assert_poisson_no_worse(cell, "thesis_exhaustive")
    assert_coverage(cell)
    spread = cell.errors["poisson"].std(ddof=1)  # the posterior sd speaks of the spread, not of the bias
    assert abs(spread / np.sqrt(np.mean(cell.standard_error_s**2)) - 1.0) <= 4.0 / np.sqrt(2 * runs)


@pytest.mark.parametrize("cell_key", list(TOY_CELLS))
def test_monte_carlo_on_toy_cells(cell_key):
    check_cell(cell_key, runs=150, seed=7)


@pytest.mark.slow
@pytest.mark.parametrize("cell_key", list(TOY_CELLS))
def test_monte_carlo_on_toy_cells_long(cell_key):
    check_cell(cell_key, runs=1000, seed=8)


def test_estimators_by_method_name():
    window = toy_window(4, 500, 2000, 50)
    untimed = lambda est: replace(est, compute_time_s=0.0)
    for method, estimator in ESTIMATORS.items():
        assert untimed(estimate(window, method, toy_set())) == untimed(estimator(window, toy_set()))
        assert estimate(window, method, toy_set()).method == method
    with pytest.raises(ValueError, match="method = 'curve_fit' is not accepted"):
        estimate(window, "curve_fit", toy_set())
