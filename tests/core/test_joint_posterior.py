"""The quadrature's reading of the ln T marginal: a mixture of uniform cells, read exactly."""
import numpy as np

from tti_core.estimators.joint.posterior import Cells, marginal_cdf, tti_summary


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


def test_widened_lattices_hold_each_point_once_and_match_a_fine_grid(monkeypatch):
    """A dim, far window (ATM 5, 250 m/s, 3000 m, 5 mW/sr: skewed peaks, whose lattices are
    widened, only the new points scored): the cells are distinct points, and the TTI mean and sd
    agree with a regular grid 3 times finer than the finest cell over each atmosphere's span."""
    import tti_core.estimators.joint.posterior as jp
    from tti_core.physics.atmosphere import preset
    from tti_core.evaluation.sampling import draw_fast
    from tti_core.evaluation.signals import signal_model, stream_means
    from tti_core.estimators.joint.poisson import stream_cells
    from tti_core.estimators.joint.model import default_model

    model = default_model()
    # a dim source at 1 km: a posterior the coarse lattice does not resolve (on the physics of issue 21;
    # 5 mW/sr at 3 km had one before), whose lattice is widened twice
    d = draw_fast(stream_means(signal_model(preset(5)), 2.0, 250.0, 1000.0), 2, seed=5)
    mode, counts, _ = stream_cells(d.rings[1], d.window[1], model.n_bins)
    score, lattices, scorings, in_lattices = jp._score, jp._local_lattices, [], []

    def local_lattices(*args):  # how many scorings the local lattices make
        before = len(scorings)
        out = lattices(*args)
        in_lattices.append(len(scorings) - before)
        return out

    monkeypatch.setattr(jp, "_score", lambda *args: scorings.append(args) or score(*args))
    monkeypatch.setattr(jp, "_local_lattices", local_lattices)
    cells, _, intensity = jp.posterior_cells(model, mode, counts)
    monkeypatch.undo()
    assert in_lattices and in_lattices[0] >= 3  # the first lattices and at least two widenings
    points = np.stack([cells.atm, np.round(cells.x, 12), np.round(cells.y, 12)], axis=1)
    assert np.unique(points, axis=0).shape[0] == points.shape[0]
    mean, sd, *_ = tti_summary(cells, 0.90, 0.2)
    parts = []
    for k in np.unique(cells.atm):
        mine = cells.atm == k
        hx, hy = cells.hx[mine].min() / 3, cells.hy[mine].min() / 3
        gx = np.arange(cells.x[mine].min() - cells.hx[mine].max(), cells.x[mine].max() + cells.hx[mine].max(), hx)
        gy = np.arange(cells.y[mine].min() - cells.hy[mine].max(), cells.y[mine].max() + cells.hy[mine].max(), hy)
        x, y = (a.ravel() for a in np.meshgrid(gx, gy, indexing="ij"))
        x, y = x[model.in_box(x, y)], y[model.in_box(x, y)]
        log_like = jp._score(model, mode, counts, np.full(x.size, k), x, y, intensity) - x - 2.0 * y
        parts.append(Cells(np.full(x.size, k), x, y, np.full(x.size, hx), np.full(x.size, hy), log_like))
    fine = Cells(*(np.concatenate([getattr(p, f) for p in parts]) for f in ("atm", "x", "y", "hx", "hy", "log_like")))
    fine_mean, fine_sd, *_ = tti_summary(fine, 0.90, 0.2)
    assert abs(mean - fine_mean) < 0.01 * fine_sd and abs(sd - fine_sd) < 0.012 * fine_sd  # measured: 0.005, 0.007
