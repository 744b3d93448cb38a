"""Seeded Monte Carlo of the parameter matchers on one cell: errors, intervals, paired comparison."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.stats import binom

from tti_core.param_match_poisson import estimate_poisson
from tti_core.param_match_thesis import estimate_coarse_to_fine, estimate_exhaustive


@dataclass(frozen=True)
class CellRuns:
    """Per-run TTI errors (estimate - truth) of each variant, and the Poisson intervals."""

    tti_s: float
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


def run_cell(cset, mean_window: np.ndarray, tti_s: float, runs: int, seed: int) -> CellRuns:
    """Poisson draws of mean_window through the three matchers."""
    rng = np.random.default_rng(seed)
    errors = {"thesis": [], "thesis_exhaustive": [], "poisson": []}
    se, covered, missed = [], [], []
    for _ in range(runs):
        z = rng.poisson(mean_window)
        fine, full, post = estimate_coarse_to_fine(z, cset), estimate_exhaustive(z, cset), estimate_poisson(z, cset)
        for name, est in (("thesis", fine), ("thesis_exhaustive", full), ("poisson", post)):
            errors[name].append(est.tti_s - tti_s)
        se.append(post.standard_error_s)
        covered.append(post.interval_lower_s <= tti_s <= post.interval_upper_s)
        missed.append((fine.range_m, fine.velocity_mps, fine.atmosphere_index)
                      != (full.range_m, full.velocity_mps, full.atmosphere_index))
    return CellRuns(tti_s, {k: np.array(v) for k, v in errors.items()}, np.array(se), np.array(covered),
                    np.array(missed))


def assert_poisson_no_worse(cell: CellRuns, rival: str = "thesis", z: float = 3.0):
    """Paired: mean(e_poisson^2 - e_rival^2) <= z standard errors of that mean."""
    diff = cell.errors["poisson"] ** 2 - cell.errors[rival] ** 2
    assert diff.mean() <= z * diff.std(ddof=1) / np.sqrt(cell.runs), (cell.rms("poisson"), cell.rms(rival))


def assert_coverage(cell: CellRuns, level: float = 0.90, two_sided: float = 1e-3):
    """Hits of the 90 % interval inside the central 1 - two_sided binomial band."""
    low, high = binom.ppf([two_sided / 2, 1 - two_sided / 2], cell.runs, level)
    assert low <= cell.covered.sum() <= high, (cell.covered.sum(), cell.runs)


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
