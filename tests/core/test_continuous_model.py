"""The continuous stream model: the exact physics interpolated over the atmosphere grid.

Its bin means are held against the exact ones (joint/model's annulus tables of the same
atmosphere) off the grid's nodes, in units of the Poisson sd of the brightest test source
(500 mW/sr), and its analytic Jacobian against finite differences of its own means.
"""
import math

import numpy as np
import pytest

from tti_core.estimators.joint.model import atmosphere_tables
from tti_core.physics.atmosphere import Atmosphere
from tti_core.streams.continuous_model import ARENAS, aoa_cell, continuous_stream_model, grid_tables

EDGES_S = 0.1 * np.arange(20, -1, -1, dtype=float)


@pytest.fixture(scope="module")
def model():
    return continuous_stream_model()


def test_between_the_nodes_the_means_are_the_exact_physics(model):
    """Typically far below 0.1 Poisson sd of a 500 mW/sr window; at most 2 sd, in hazy air, where
    the physics itself (the Monte Carlo kernel's noise at large optical depth, and the scattering
    tables' linear interpolation between range nodes) is not smooth enough to interpolate closer
    (bench/continuous_model_accuracy.py measures the whole box)."""
    rng = np.random.default_rng(3)
    worst, typical = [], []
    for arena, ozone, visibility in [(0, 33.0, 11.0), (1, 97.0, 41.0), (2, 7.0, 5.5), (3, 141.0, 77.0)]:
        exact_tables = atmosphere_tables((Atmosphere(ozone, visibility, ARENAS[arena]),))
        range_m, velocity = rng.uniform(100, 4500, 60), rng.uniform(200, 1100, 60)
        exact = exact_tables.bin_means(np.zeros(60, int), range_m / velocity, velocity, EDGES_S)
        got = model.bin_means(np.full(60, arena), ozone, math.log(visibility), np.log(range_m / velocity),
                              np.log(velocity), EDGES_S).h
        sd = np.abs(got - exact) * 500.0 / np.sqrt(500.0 * exact)
        worst.append(sd.max())
        typical.append(np.median(sd))
    assert max(worst) < 2.0 and max(typical) < 0.2, (worst, typical)


def test_the_jacobian_is_the_derivative_of_the_means(model):
    rng = np.random.default_rng(5)
    n = 12
    arena = rng.integers(len(ARENAS), size=n)
    theta = np.column_stack([np.log(rng.uniform(0.5, 10, n)), np.log(rng.uniform(250, 900, n)), rng.uniform(5, 140, n),
                             rng.uniform(math.log(4), math.log(80), n)])
    keep = (np.exp(theta[:, 0] + theta[:, 1]) > 150) & (np.exp(theta[:, 0] + theta[:, 1]) < 4400)
    arena, theta = arena[keep], theta[keep]

    def means(t):
        return model.bin_means(arena, t[:, 2], t[:, 3], t[:, 0], t[:, 1], EDGES_S).h

    analytic = model.bin_means(arena, theta[:, 2], theta[:, 3], theta[:, 0], theta[:, 1], EDGES_S, jacobian=True).d_log_h
    for k, eps in enumerate((1e-5, 1e-5, 1e-4, 1e-5)):
        up, down = theta.copy(), theta.copy()
        up[:, k] += eps
        down[:, k] -= eps
        numeric = (np.log(means(up)) - np.log(means(down))) / (2 * eps)
        # the ozone and visibility slopes are exact; ln T and ln v cross the u grid's cubic pieces
        tolerance = 1e-6 if k >= 2 else 2e-3
        np.testing.assert_allclose(analytic[..., k], numeric, atol=tolerance * max(1.0, np.abs(numeric).max()))


def test_cached_tables_give_the_same_model(tmp_path, monkeypatch):
    """The grid's tables read back from the cache file make the same model as freshly derived."""
    from tti_core.streams.continuous_model import ContinuousStreamModel, Grid

    monkeypatch.setenv("TTI_CACHE_DIR", str(tmp_path))
    grid = Grid(3, 3)
    grid_tables.cache_clear()
    fresh = ContinuousStreamModel(grid=grid)
    assert list(tmp_path.glob("continuous_grid_*.npz"))
    grid_tables.cache_clear()
    cached = ContinuousStreamModel(grid=grid)
    np.testing.assert_array_equal(fresh.nodes, cached.nodes)
    grid_tables.cache_clear()


def test_aoa_cells_are_the_nearest_grid_point():
    assert aoa_cell(25.3, -15.2) == (26.0, -16.0)
    assert aoa_cell(0.9, -0.9) == (0.0, -0.0)
    assert aoa_cell(179.4, 3.0) == (180.0, 4.0)


def test_ranges_outside_the_span_are_refused(model):
    with pytest.raises(ValueError, match="span"):
        model.bin_means(np.array([0]), 40.0, math.log(20.0), math.log(20.0), math.log(1000.0), EDGES_S)
