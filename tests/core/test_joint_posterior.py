"""The quadrature's reading of the ln T marginal: a mixture of uniform cells, read exactly."""
import numpy as np

from tti_core.joint_posterior import Cells, marginal_cdf, tti_summary


def test_lattice_histogram_and_sorted_merge_give_the_same_cdf():
    rng = np.random.default_rng(0)
    x = np.round(rng.uniform(0, 1, 50) / 0.05) * 0.05  # a lattice, with repeated points
    w = rng.uniform(size=50)
    w /= w.sum()
    hist = marginal_cdf(w, x, np.full(50, 0.05))
    merged = marginal_cdf(w, x, np.where(np.arange(50) == 0, 0.05 * (1 + 1e-9), 0.05))  # forces the merge
    q = np.linspace(-0.1, 1.1, 97)
    np.testing.assert_allclose(np.interp(q, *hist), np.interp(q, *merged), atol=1e-8)


def test_one_cell_is_a_uniform_in_ln_t():
    """One cell [ln 2 - 0.05, ln 2 + 0.05]: mean 2 sinh(0.05)/0.05, quantiles at exp(ln 2 -+ 0.045)."""
    cells = Cells(np.array([0]), np.array([np.log(2.0)]), np.array([6.0]), np.array([0.1]), np.array([0.1]),
                  np.array([0.0]))
    mean, sd, lower, upper, confidence = tti_summary(cells, 0.90, 0.2)
    assert np.isclose(mean, 2 * np.sinh(0.05) / 0.05)
    assert np.isclose(lower, 2 * np.exp(-0.045)) and np.isclose(upper, 2 * np.exp(0.045))
    assert confidence == 1.0 and 0 < sd < 0.1
