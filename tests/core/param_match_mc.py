"""Seeded Monte Carlo of the parameter matchers on one cell: errors, intervals, paired comparison.

Also the physics cells the tests and bench/bench_param_match.py share: noiseless ring-bin means
of tti_core.streams.signal_model for an atmosphere (a table 3.1 preset or one between presets), a
closing velocity, a range at the window's end and an intensity.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
from scipy.stats import norm

from tti_core.estimators.likelihood import INTENSITY_PRIOR_MW_SR
from tti_core.estimators.param_match.poisson import estimate_poisson
from tti_core.estimators.param_match.thesis import estimate_coarse_to_fine, estimate_exhaustive
from tti_core.physics.atmosphere import Atmosphere, preset
from tti_core.streams.signal_model import SignalModel, ring_bin_means

#: Between the presets ATM 1, 2, 4 and 5 (ozone 10 / 40 ppb, visibility 5 / 23 km, rural): a
#: truth no entry of the canonical set was built from.
BETWEEN_PRESETS = Atmosphere(ozone_ppb=25.0, visibility_km=14.0, arena="rural")


@dataclass(frozen=True)
class PhysicsCell:
    """One engagement of the physics core at AOA (0, 0): atmosphere, velocity, end range, intensity."""

    atmosphere: int | Atmosphere  # a table 3.1 preset number, or an atmosphere of its own
    velocity_mps: float
    range_m: float
    intensity_mw_sr: float = 50.0

    @property
    def tti_s(self) -> float:
        return self.range_m / self.velocity_mps

    @property
    def label(self) -> str:
        atm = f"ATM {self.atmosphere}" if isinstance(self.atmosphere, int) else (
            f"O3 {self.atmosphere.ozone_ppb:g} ppb, V {self.atmosphere.visibility_km:g} km, {self.atmosphere.arena}")
        return f"{atm}, {self.velocity_mps:g} m/s, {self.range_m:g} m, {self.intensity_mw_sr:g} mW/sr"

    def mean_window(self) -> np.ndarray:
        """Noiseless ring sums (20, 3) of the engagement (what the canonical set tabulates)."""
        atm = preset(self.atmosphere) if isinstance(self.atmosphere, int) else self.atmosphere
        return ring_bin_means(_signal_model(atm), self.intensity_mw_sr, self.velocity_mps, self.range_m)


@functools.lru_cache(maxsize=None)
def _signal_model(atmosphere: Atmosphere) -> SignalModel:
    return SignalModel(atmosphere)


#: The cells of docs/design.md 8 with thesis rms figures (ATM 5, 50 mW/sr), one off the range and
#: velocity grid, and one in an atmosphere between presets.
PHYSICS_CELLS = [PhysicsCell(5, v, r) for v, r in ((500.0, 1000.0), (500.0, 2000.0), (250.0, 1000.0), (250.0, 2000.0),
                                                  (250.0, 1500.0), (250.0, 3000.0), (750.0, 1500.0), (750.0, 3000.0),
                                                  (512.3, 2012.7))] + [PhysicsCell(BETWEEN_PRESETS, 500.0, 2000.0)]


@dataclass(frozen=True)
class CellRuns:
    """Per-run TTI errors (estimate - truth) of each variant, and the Poisson intervals."""

    tti_s: np.ndarray  # the truth of each run (draws without a count left out)
    errors: dict[str, np.ndarray]
    standard_error_s: np.ndarray
    covered: np.ndarray
    missed_optimum: np.ndarray  # coarse-to-fine returned another entry than exhaustive

    @property
    def runs(self) -> int:
        return self.covered.size

    def bias(self, variant: str) -> float:
        return float(self.errors[variant].mean())

    def rms(self, variant: str) -> float:
        return float(np.sqrt(np.mean(self.errors[variant] ** 2)))


def run_windows(cset, mean_windows, tti_s, seed: int) -> CellRuns:
    """One Poisson draw of each mean window (runs, 20, 3) through the three matchers.

    A draw without a single count (a dim, far source) has nothing to match: every matcher says
    NO_SIGNAL, and the draw is left out of the runs. Any other draw must give valid estimates.
    """
    rng = np.random.default_rng(seed)
    errors = {"thesis": [], "thesis_exhaustive": [], "poisson": []}
    truths, se, covered, missed = [], [], [], []
    for mean_window, truth in zip(mean_windows, tti_s):
        z = rng.poisson(mean_window)
        if not z.any():
            continue
        truths.append(truth)
        fine, full, post = estimate_coarse_to_fine(z, cset), estimate_exhaustive(z, cset), estimate_poisson(z, cset)
        assert fine.valid and full.valid and post.valid, (fine.message, full.message, post.message)
        for name, est in (("thesis", fine), ("thesis_exhaustive", full), ("poisson", post)):
            errors[name].append(est.tti_s - truth)
        se.append(post.standard_error_s)
        covered.append(post.interval_lower_s <= truth <= post.interval_upper_s)
        missed.append((fine.range_m, fine.velocity_mps, fine.atmosphere_index)
                      != (full.range_m, full.velocity_mps, full.atmosphere_index))
    return CellRuns(np.array(truths, dtype=float), {k: np.array(v) for k, v in errors.items()}, np.array(se),
                    np.array(covered), np.array(missed))


def run_cell(cset, mean_window: np.ndarray, tti_s: float, runs: int, seed: int) -> CellRuns:
    """runs Poisson draws of one mean window through the three matchers."""
    return run_windows(cset, np.broadcast_to(mean_window, (runs,) + mean_window.shape), np.full(runs, tti_s), seed)


def run_physics_cell(cset, cell: PhysicsCell, runs: int, seed: int) -> CellRuns:
    return run_cell(cset, cell.mean_window(), cell.tti_s, runs, seed)


def grid_draws(cset, entries, intensities_mw_sr) -> tuple[np.ndarray, np.ndarray]:
    """Mean windows (n, 20, 3) and TTIs of engagements at canonical entries: the set's own templates."""
    means = cset.means[entries].astype(np.float64) * np.asarray(intensities_mw_sr, dtype=np.float64)[:, None]
    return means.reshape((-1,) + cset.vector_shape), cset.tti_s[entries]


def thesis_test_set_entries(cset, draws: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Random cases of the thesis test set (docs/design.md 8), all on the canonical grid: entries, intensities.

    ATM 1..27, ranges 100..4500 m step 100, velocities 250, 500, 750, 1000 m/s and intensities
    5, 15, 50, 150, 500 mW/sr, each uniform.
    """
    rng = np.random.default_rng(seed)
    atm = rng.integers(0, cset.grid_shape[0], draws)
    v = np.searchsorted(cset.velocities_mps, rng.choice([250.0, 500.0, 750.0, 1000.0], draws))
    r = np.searchsorted(cset.ranges_m, rng.choice(np.arange(100.0, 4501.0, 100.0), draws))
    return np.ravel_multi_index((atm, v, r), cset.grid_shape), rng.choice([5.0, 15.0, 50.0, 150.0, 500.0], draws)


def prior_entries(cset, draws: int, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Engagements drawn from the Poisson matcher's prior: entries uniform (its nodes), intensities
    log-uniform over INTENSITY_PRIOR_MW_SR."""
    rng = np.random.default_rng(seed)
    low, high = np.log(INTENSITY_PRIOR_MW_SR)
    return rng.integers(0, cset.n_entries, draws), np.exp(rng.uniform(low, high, draws))


def assert_poisson_no_worse(cell: CellRuns, rival: str = "thesis", z: float = 3.0):
    """Paired: mean(e_poisson^2 - e_rival^2) <= z standard errors of that mean."""
    diff = cell.errors["poisson"] ** 2 - cell.errors[rival] ** 2
    assert diff.mean() <= z * diff.std(ddof=1) / np.sqrt(cell.runs), (cell.rms("poisson"), cell.rms(rival))


def assert_coverage(cell: CellRuns, level: float = 0.90, reference_runs: int | None = None,
                    two_sided: float = 1e-3):
    """The fraction of runs inside the 90 % interval within the central 1 - two_sided band around level.

    Normal approximation of the binomial; when level is a reference run's coverage over
    reference_runs draws, the band also holds that estimate's own error.
    """
    spread = level * (1 - level) * (1 / cell.runs + (1 / reference_runs if reference_runs else 0.0))
    assert abs(cell.covered.mean() - level) <= norm.isf(two_sided / 2) * np.sqrt(spread), (cell.covered.mean(), level)


def reference(cell: CellRuns, variant: str) -> tuple[float, float, float]:
    """(bias, rms, standard deviation of the squared error) in s, s, s^2: what a reference keeps."""
    e = cell.errors[variant]
    return float(e.mean()), cell.rms(variant), float((e**2).std(ddof=1))


def assert_matches_reference(cell: CellRuns, variant: str, bias_s: float, rms_s: float, sd_sq_s2: float,
                             z: float = 4.0):
    """Bias and mean squared error within z Monte Carlo standard errors of a reference run's.

    Each standard error takes the larger spread of the reference's and this run's (of e for the
    bias, of e^2 for the mean square) over sqrt(runs): a short run that draws none of the rare
    large errors (an alias in another atmosphere) is held to the reference's spread, and one
    that draws one is judged with the spread that draw implies.
    """
    e = cell.errors[variant]
    sd_e = max(np.sqrt(max(rms_s**2 - bias_s**2, 0.0)), e.std(ddof=1))
    sd_sq = max(sd_sq_s2, (e**2).std(ddof=1))
    assert abs(e.mean() - bias_s) <= z * sd_e / np.sqrt(cell.runs), (variant, e.mean(), bias_s)
    assert abs(np.mean(e**2) - rms_s**2) <= z * sd_sq / np.sqrt(cell.runs), (variant, cell.rms(variant), rms_s)
