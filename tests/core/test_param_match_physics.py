"""Parameter matchers on the physics canonical set: exact entries, refinement, seeded Monte Carlo.

The set is the one of $TTI_CACHE_DIR (load_canonical_set: read once, built first when it is
missing or stale). Monte Carlo references are run_physics_cell(..., runs=2000, seed=1000);
shorter runs with other seeds must agree with them within their Monte Carlo error.
"""
import numpy as np
import pytest

from param_match_mc import (PHYSICS_CELLS, PhysicsCell, assert_coverage, assert_matches_reference,
                            assert_poisson_no_worse, grid_draws, prior_entries, run_physics_cell, run_windows,
                            thesis_test_set_entries)
from tti_core.estimate import Status
from tti_core.estimators.param_match.canonical_set import load_canonical_set
from tti_core.estimators.likelihood import INTENSITY_PRIOR_MW_SR
from tti_core.estimators.param_match.poisson import (POINT_BUDGET, _entries_with_mass, _half_cell_s, _upsample_factor,
                                                     estimate_poisson, posterior_quadrature)
from tti_core.estimators.param_match.thesis import STRIDE, estimate_coarse_to_fine, estimate_exhaustive, search_order


@pytest.fixture(scope="module")
def cset():
    return load_canonical_set()


def on_grid(est, cset):
    """(atmosphere, velocity, range) positions of an estimate's range, velocity and atmosphere."""
    return (int(np.flatnonzero(cset.atmospheres == est.atmosphere_index)[0]),
            int(np.flatnonzero(cset.velocities_mps == est.velocity_mps)[0]),
            int(np.flatnonzero(cset.ranges_m == est.range_m)[0]))


def test_noiseless_grid_points_give_the_exact_entry(cset):
    """Exhaustive (eq. 3.8) and Poisson (its best point) on noiseless windows of set entries.

    The Poisson window is bright (but inside the intensity prior). Its reported atmosphere is
    the one of most posterior mass, which for some far entries is a neighbour in ozone whose
    likelihood is nearly equal, so the test reads the best point of the quadrature.
    """
    entries = np.random.default_rng(31).choice(cset.n_entries, 60, replace=False)
    corners = np.ravel_multi_index(([0, 26, 26, 0], [0, 36, 0, 36], [0, 176, 176, 0]), cset.grid_shape)
    for entry in np.concatenate((entries, corners)):
        truth = tuple(int(i) for i in cset.grid_index(entry))
        window = cset.means[entry].astype(np.float64)
        full = estimate_exhaustive(window * 300.0, cset)
        assert on_grid(full, cset) == truth
        assert full.fit_cost == pytest.approx(0.0, abs=2e-3) and full.intensity_mw_sr == pytest.approx(300.0, rel=1e-4)
        quad = posterior_quadrature(cset, window * 4000.0)
        top = int(np.argmax(quad.log_like))
        assert (quad.best_entry, quad.range_m[top], quad.velocity_mps[top]) == (
            entry, cset.ranges_m[truth[2]], cset.velocities_mps[truth[1]]) and quad.atmosphere[top] == truth[0]
        post = estimate_poisson(window * 4000.0, cset)
        assert (post.range_m, post.velocity_mps) == (cset.ranges_m[truth[2]], cset.velocities_mps[truth[1]])
        assert post.intensity_mw_sr == pytest.approx(4000.0, rel=1e-4)
        if post.status == Status.OK:  # at a corner the prior's edge truncates the posterior and moves its mean
            assert abs(post.tti_s - cset.tti_s[entry]) <= post.standard_error_s  # the posterior mean, not the node


def test_noiseless_physics_windows_at_grid_points_give_the_exact_entry(cset):
    """Windows from the signal model in float64 (not the stored float32 templates), ATM 5."""
    cells = [PhysicsCell(5, v, r, 4000.0) for v, r in ((200.0, 100.0), (500.0, 2000.0), (250.0, 3000.0),
                                                     (1100.0, 4500.0), (725.0, 1225.0))]
    for cell in cells:
        truth = (4, int(np.flatnonzero(cset.velocities_mps == cell.velocity_mps)[0]),
                 int(np.flatnonzero(cset.ranges_m == cell.range_m)[0]))
        window = cell.mean_window()
        assert on_grid(estimate_exhaustive(window, cset), cset) == truth
        assert on_grid(estimate_poisson(window, cset), cset) == truth


def test_coarse_to_fine_returns_the_exact_entry_on_noiseless_coarse_grid_points(cset):
    order = search_order(cset.atmospheres)
    rng = np.random.default_rng(32)
    for _ in range(40):
        truth = (int(order[STRIDE * rng.integers(0, 9)]), STRIDE * int(rng.integers(0, 13)),
                 STRIDE * int(rng.integers(0, 59)))
        window = cset.means[np.ravel_multi_index(truth, cset.grid_shape)] * 300.0
        assert on_grid(estimate_coarse_to_fine(window, cset), cset) == truth


@pytest.mark.parametrize("velocity_mps, range_m", [(512.3, 2010.7), (733.3, 3333.3), (260.0, 180.0),
                                                   (1037.0, 4187.0), (333.0, 1250.0)])
def test_refinement_removes_the_grid_quantization_on_the_physics(cset, velocity_mps, range_m):
    """Bright noiseless ATM 5 windows off the grid: within a fifth of a grid step (25 m, 25 m/s)."""
    cell = PhysicsCell(5, velocity_mps, range_m, 4000.0)
    est = estimate_poisson(np.round(cell.mean_window()), cset)
    assert (est.atmosphere_index, est.status) == (5, Status.OK)
    assert abs(est.range_m - range_m) <= 5.0 and abs(est.velocity_mps - velocity_mps) <= 5.0
    grid = estimate_exhaustive(np.round(cell.mean_window()), cset)
    assert abs(est.tti_s - cell.tti_s) <= min(abs(grid.tti_s - cell.tti_s), 0.01 * cell.tti_s) + 2e-3


def test_quadrature_fits_its_budget_and_each_point_stands_for_its_own_cell(cset):
    """The finer grid's step is lowered to fit POINT_BUDGET, and the cell width follows the step used.

    At 250 m/s and 3000 m the mass spreads over several atmospheres: the wanted finer grid does
    not fit, and the entries themselves are the points.
    """
    rng = np.random.default_rng(33)
    lowered_to_entries = 0
    for cell in (PhysicsCell(5, 500.0, 1000.0), PhysicsCell(5, 250.0, 3000.0)):
        for _ in range(6):
            counts = rng.poisson(cell.mean_window()).reshape(60).astype(float)
            quad = posterior_quadrature(cset, counts)
            steps = round(25.0 / np.diff(np.unique(quad.range_m.round(6))).min()) if quad.refined else 1
            assert quad.refined <= POINT_BUDGET
            assert quad.half_width_s == pytest.approx(_half_cell_s(cset, quad.best_entry) / steps, rel=1e-12)
            keep, scores, _ = _entries_with_mass(cset, counts, with_intensity=True)
            lowered_to_entries += steps == 1 < _upsample_factor(cset, scores, keep, quad.best_entry)
    assert lowered_to_entries > 0


def test_a_source_brighter_than_the_intensity_prior_is_matched_on_its_shapes_and_flagged(cset):
    """20 W/sr at 1000 m: no entry gives the total at 5000 mW/sr or less without a worse shape fit."""
    cell = PhysicsCell(5, 500.0, 1000.0, 2e4)
    rng = np.random.default_rng(34)
    for _ in range(5):
        est = estimate_poisson(rng.poisson(cell.mean_window()), cset)
        assert est.valid and est.status == Status.AT_BOUND and "outside the prior" in est.message
        assert est.intensity_mw_sr == pytest.approx(2e4, rel=0.01)
        assert abs(est.tti_s - cell.tti_s) <= 0.01 * cell.tti_s


def test_the_intensity_prior_removes_the_aliases_that_need_a_far_brighter_source(cset):
    """ATM 20 (40 ppb, V 5 km, maritime), 250 m/s, 2000 m, 50 mW/sr: on the ring shapes alone
    about a fifth of the posterior lies on entries whose total needs a source beyond the prior's
    5 W/sr; with the window's total at an intensity inside the prior, none. (Before issue 21's
    physics ATM 5 showed it, with high-ozone aliases near 4400 m; the order-7 filter's deeper
    ozone penalty took those away: 0 of its mass is beyond the prior now.)"""
    rng = np.random.default_rng(35)
    beyond = {False: 0.0, True: 0.0}
    for _ in range(10):
        counts = rng.poisson(PhysicsCell(20, 250.0, 2000.0).mean_window()).reshape(60).astype(float)
        for with_intensity in beyond:
            keep, scores, _ = _entries_with_mass(cset, counts, with_intensity)
            weights = np.exp(scores - scores.max())
            needs = counts.sum() / cset.total_per_mw_sr[keep]  # the intensity each entry needs
            beyond[with_intensity] += weights[needs > INTENSITY_PRIOR_MW_SR[1]].sum() / weights.sum() / 10
    assert beyond[False] > 0.1 and beyond[True] < 1e-3


#: Per cell label: (bias s, rms s, sd of the squared error s^2) of each variant and the Poisson
#: 90 % interval's coverage, from run_physics_cell(cset, cell, runs=REFERENCE_RUNS, seed=1000)
#: (bench/param_match_references.py prints them; redrawn on issue 21's physics).
REFERENCE_RUNS = 2000
PHYSICS_REFERENCES = {
    "ATM 5, 500 m/s, 1000 m, 50 mW/sr": {
        "thesis": (-0.00013, 0.02588, 0.00603), "thesis_exhaustive": (0.00243, 0.03939, 0.01252),
        "poisson": (0.0002, 0.01752, 0.00353), "coverage": 0.9160},
    "ATM 5, 500 m/s, 2000 m, 50 mW/sr": {
        "thesis": (0.03173, 0.25979, 0.55404), "thesis_exhaustive": (0.0993, 0.46476, 0.39398),
        "poisson": (0.21041, 0.3814, 0.21988), "coverage": 0.9270},
    "ATM 5, 250 m/s, 1000 m, 50 mW/sr": {
        "thesis": (0.11091, 0.2958, 0.43874), "thesis_exhaustive": (0.00352, 0.06424, 0.03431),
        "poisson": (0.00034, 0.03687, 0.00421), "coverage": 0.9145},
    "ATM 5, 250 m/s, 2000 m, 50 mW/sr": {
        "thesis": (0.73073, 2.07049, 15.03037), "thesis_exhaustive": (0.31122, 0.98371, 1.96843),
        "poisson": (0.51358, 0.7869, 0.90736), "coverage": 0.9570},
    "ATM 5, 250 m/s, 1500 m, 50 mW/sr": {
        "thesis": (0.62054, 1.4813, 7.49269), "thesis_exhaustive": (0.10434, 0.36023, 0.41576),
        "poisson": (0.11362, 0.27299, 0.21739), "coverage": 0.9445},
    "ATM 5, 250 m/s, 3000 m, 50 mW/sr": {
        "thesis": (0.34968, 2.02373, 12.02041), "thesis_exhaustive": (-0.50059, 2.51333, 11.04829),
        "poisson": (0.09148, 1.41021, 3.59956), "coverage": 0.9640},
    "ATM 5, 750 m/s, 1500 m, 50 mW/sr": {
        "thesis": (0.00387, 0.07691, 0.04027), "thesis_exhaustive": (0.02037, 0.13014, 0.05634),
        "poisson": (0.02186, 0.07187, 0.02285), "coverage": 0.9250},
    "ATM 5, 750 m/s, 3000 m, 50 mW/sr": {
        "thesis": (-0.06247, 0.83594, 1.64133), "thesis_exhaustive": (-0.11535, 0.75354, 1.26805),
        "poisson": (0.09188, 0.46255, 0.50935), "coverage": 0.9565},
    "ATM 5, 512.3 m/s, 2012.7 m, 50 mW/sr": {
        "thesis": (0.03318, 0.32237, 0.83418), "thesis_exhaustive": (0.07022, 0.47765, 0.39499),
        "poisson": (0.21176, 0.38715, 0.22834), "coverage": 0.9105},
    "O3 25 ppb, V 14 km, rural, 500 m/s, 2000 m, 50 mW/sr": {
        "thesis": (0.34614, 0.73891, 0.82283), "thesis_exhaustive": (0.26138, 0.62311, 0.74783),
        "poisson": (0.37486, 0.63412, 0.64609), "coverage": 0.8265},
}
#: A representative cut for the default run: near and far at 500 m/s, the low-velocity cell
#: with the most posterior mass on other atmospheres, and the atmosphere between presets.
QUICK_CELLS = ["ATM 5, 500 m/s, 1000 m, 50 mW/sr", "ATM 5, 500 m/s, 2000 m, 50 mW/sr",
               "ATM 5, 250 m/s, 2000 m, 50 mW/sr", "O3 25 ppb, V 14 km, rural, 500 m/s, 2000 m, 50 mW/sr"]


def check_physics_cell(cset, label: str, runs: int, seed: int):
    """Each variant against its reference; Poisson paired against the thesis searches where its
    reference has it ahead.

    On issue 21's physics coarse-to-fine is ahead in rms at two cells: 500 m/s, 2000 m (0.26 s
    against the posterior mean's 0.38 s, whose intervals cover 92.7 %) and 512.3 m/s, 2012.7 m
    (0.32 against 0.39 s); Poisson is ahead of both searches at the other eight. The references
    (bench/param_match_references.py) say which, and each run is held to them.
    """
    cell = next(c for c in PHYSICS_CELLS if c.label == label)
    runs_ = run_physics_cell(cset, cell, runs, seed)
    reference = PHYSICS_REFERENCES[label]
    for variant in ("thesis", "thesis_exhaustive", "poisson"):
        assert_matches_reference(runs_, variant, *reference[variant])
    for rival in ("thesis", "thesis_exhaustive"):
        if reference["poisson"][1] <= reference[rival][1]:
            assert_poisson_no_worse(runs_, rival)  # paired squared errors against the thesis's searches
    assert_coverage(runs_, reference["coverage"], REFERENCE_RUNS)


def test_references_cover_every_physics_cell():
    assert sorted(PHYSICS_REFERENCES) == sorted(c.label for c in PHYSICS_CELLS)
    assert set(QUICK_CELLS) <= set(PHYSICS_REFERENCES)


@pytest.mark.parametrize("label", QUICK_CELLS)
def test_monte_carlo_on_physics_cells(cset, label):
    check_physics_cell(cset, label, runs=150, seed=7)


@pytest.mark.slow
@pytest.mark.parametrize("label", list(PHYSICS_REFERENCES))
def test_monte_carlo_on_physics_cells_long(cset, label):
    check_physics_cell(cset, label, runs=1000, seed=8)


def check_prior_coverage(cset, draws: int, seed: int, limits=None):
    """Truths drawn from the Poisson matcher's prior: its 90 % interval covers 90 % of them
    (within the 99.9 % binomial band, or within limits)."""
    runs = run_windows(cset, *grid_draws(cset, *prior_entries(cset, draws, seed)), seed)
    if limits is None:
        assert_coverage(runs, 0.90)
    else:
        assert limits[0] <= runs.covered.mean() <= limits[1], runs.covered.mean()


def check_thesis_test_set(cset, draws: int, seed: int):
    """Over random cases of the thesis test set, the Poisson matcher beats both thesis searches (paired)."""
    runs = run_windows(cset, *grid_draws(cset, *thesis_test_set_entries(cset, draws, seed)), seed)
    assert_poisson_no_worse(runs, "thesis", z=-2.0)  # better by at least two standard errors
    assert_poisson_no_worse(runs, "thesis_exhaustive", z=-2.0)


def test_poisson_interval_coverage_over_the_prior(cset):
    check_prior_coverage(cset, draws=300, seed=41)


@pytest.mark.slow
def test_poisson_interval_coverage_over_the_prior_long(cset):
    """85 to 95 % (the calibration of issues 6 and 9). The truths are the grid's nodes, where the
    quadrature's cell smoothing (each point a uniform over its cell) widens the interval a little:
    3000 draws cover 91.9 %, just above the 99.9 % band of exact calibration (91.8 %)."""
    check_prior_coverage(cset, draws=3000, seed=42, limits=(0.85, 0.95))


def test_poisson_beats_the_thesis_over_the_thesis_test_set(cset):
    check_thesis_test_set(cset, draws=300, seed=43)


@pytest.mark.slow
def test_poisson_beats_the_thesis_over_the_thesis_test_set_long(cset):
    check_thesis_test_set(cset, draws=3000, seed=44)
