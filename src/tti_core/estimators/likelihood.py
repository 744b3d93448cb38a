"""What the Poisson likelihoods of param_match/poisson, curve_fit/profile and joint/ share: the
checked counts of a window, the intensity prior's term b of the window's total, and the
goodness-of-fit check that turns an estimate from data the model cannot produce into MISFIT.

A window's counts are Poisson with means J h (J the source intensity in mW/sr, h the model's
means per mW/sr). Holding J to its prior's range INTENSITY_PRIOR_MW_SR adds to the ring-shape
log-likelihood the term b of the total (intensity_term; param_match/poisson.py derives it).
When no intensity inside the range explains the total (the best score with b falls more than
PRIOR_CONFLICT below the best without it), both estimators drop b and flag AT_BOUND.
"""
from __future__ import annotations

import math

import numpy as np

from dataclasses import replace
from functools import cache

from scipy.special import gammaincc, gammaln, xlogy

from tti_core.estimate import Estimate, Status, invalid

#: Floor of a cell's multinomial probability: an empty cell is improbable, not impossible.
P_FLOOR = 1e-12
INTENSITY_PRIOR_MW_SR = (1.0, 5000.0)  # thesis 3.2.2's typical 5..500 mW/sr, widened 5 times down, 10 up
PRIOR_CONFLICT = 10.0  # max L - max (L + b) above this: no intensity inside the prior fits; b is dropped


def window_counts(method: str, z, n_elements: int = 60) -> np.ndarray | Estimate:
    """The window as a float64 60-vector, or the invalid estimate that says why it cannot be one."""
    try:
        counts = np.asarray(z, dtype=np.float64)
    except (TypeError, ValueError):
        return invalid(method, Status.BAD_INPUT, f"ring sums are not numbers (got {type(z).__name__})")
    if counts.size != n_elements or counts.ndim not in (1, 2):
        return invalid(method, Status.BAD_INPUT,
                       f"ring sums have shape {counts.shape}: expected ({n_elements // 3}, 3) or ({n_elements},)")
    counts = counts.reshape(n_elements)
    if not np.isfinite(counts).all():
        return invalid(method, Status.BAD_INPUT, "ring sums contain NaN or infinite values")
    if (counts < 0).any():
        return invalid(method, Status.BAD_INPUT, "ring sums contain negative counts")
    if counts.sum() <= 0:
        return invalid(method, Status.NO_SIGNAL, "ring sums are all zero: nothing to match")
    return counts


def intensity_term(n_counts: float, log_total_per_mw_sr) -> np.ndarray:
    """b of each entry: the log-likelihood of the total N with the intensity held to its prior's range.

    N (log x - x + 1) with x = s* H / N and s* = N / H clipped to INTENSITY_PRIOR_MW_SR: 0 inside.
    """
    log_n = math.log(n_counts)
    low, high = (math.log(s) for s in INTENSITY_PRIOR_MW_SR)
    log_x = np.clip(log_n - log_total_per_mw_sr, low, high) + log_total_per_mw_sr - log_n
    return n_counts * (log_x - np.expm1(log_x))


# ---- goodness of fit -----------------------------------------------------------------------------
#
# An estimator's fit_cost is the Poisson deviance D = 2 sum(n ln(n / mu) - (n - mu)) of the window's
# counts n at its best fit mu (multinomial estimators: mu = N p, the same sum). If the data come
# from the model, each cell's unit deviance has a mean and variance that depend on its mu only:
# 1 + 1/(6 mu) and 2 + 2/(3 mu) for large mu (the Bartlett-corrected mean, McCullagh and Nelder,
# Generalized Linear Models, 2nd ed., 6.2; both terms verified by exact sums), and at most
# unit_deviance_bounds() at any mu. A cell holding COUNT_LARGE counts or more takes its count for
# mu; a dimmer one, whose mu its count pins poorly, takes the bounds, which can only lower the
# test's false alarms. A model's means are trusted to a relative precision eps per cell (its own:
# PRESET_PRECISION, GROWTH_PRECISION): a mean known to eps makes a count vary by mu (1 + eps^2 mu)
# (a gamma-Poisson mixture), so a bright cell's unit deviance has mean 1 + eps^2 mu and variance
# twice its square. Each fitted parameter takes about 1 from the mean and 2 from the variance
# (the chi-square's degrees of freedom). D is then taken as a gamma of that mean and variance, and
# p = P(D' >= D): p below MISFIT_P says that no source in the model's prior gives data like these
# (hostile or corrupted sums, a stuck or saturated sensor, a second source).
# bench/bench_misfit.py measures the precisions, the false alarms on clean simulated windows and
# the detections, with and without the precision (bench/results/misfit.json).

#: p-value below which an estimate is MISFIT: the test's false-alarm rate where the model holds to
#: its precision (bench/bench_misfit.py measures it on clean windows; the target is at most 1e-3).
MISFIT_P = 1e-4
#: Cells with at least this many counts take their count for mu in the moments; dimmer ones the bounds.
COUNT_LARGE = 10
#: Relative precision of the 27 presets' templates (param_match/poisson, joint/): an atmosphere
#: between the presets has ring shapes this far from the best preset's, about the 99th percentile
#: (bench/bench_misfit.py: 300 atmospheres drawn between the presets' levels at grid ranges and
#: velocities, sqrt(2 KL) at the best canonical entry: 1.5 % median, 2.8 % at the 90th percentile,
#: 4.7 % at the 99th, 6.5 % at most). Without it an engagement in such an atmosphere fails the
#: test once its counts are high enough: at 1 %, 7.5 % of the offgrid set's clean windows did.
PRESET_PRECISION = 0.05
#: Relative precision of eq. 4.12's growth (curve_fit/profile) against the physics' rho window
#: (the same measurement: 0.08 % median, 0.39 % at the 90th percentile, 0.78 % at the 99th, 1.3 % at most).
GROWTH_PRECISION = 0.01
#: Relative precision of the continuous stream model (param_match/continuous, joint/continuous)
#: against the exact physics it interpolates, about twice its 99th percentile (70,000 bin means
#: with more than 10 counts at 500 mW/sr, 24 atmospheres drawn over the prior box, V >= 5 km:
#: 0.01 % median, 0.11 % at the 90th percentile, 0.52 % at the 99th, 4.6 % at most, in hazy air).
CONTINUOUS_PRECISION = 0.01


@cache
def unit_deviance_bounds() -> tuple[float, float]:
    """The largest mean and variance of a Poisson unit deviance 2 (Z ln(Z / mu) - Z + mu) over mu
    (exact sums over Z on a fine grid of mu: 1.160 at mu = 1.33 and 2.406 at mu = 3.0; both tend
    to 1 and 2 beyond, to 0 below)."""
    mu = np.geomspace(1e-2, 1e2, 801)[:, None]
    k = np.arange(0, 200)[None, :]
    pmf = np.exp(xlogy(k, mu) - mu - gammaln(k + 1))
    d = 2.0 * (xlogy(k, k / mu) - (k - mu))
    mean = (pmf * d).sum(axis=1)
    var = (pmf * (d - mean[:, None]) ** 2).sum(axis=1)
    return float(mean.max()), float(var.max())


def fit_p_value(deviance: float, counts, n_fitted: int, precision: float) -> float:
    """P(a deviance >= deviance) if the counts came from the fitted model (n_fitted parameters),
    its means trusted to the relative precision given."""
    if math.isnan(deviance):
        return math.nan
    n = np.asarray(counts, dtype=np.float64).ravel()
    large = n[n >= COUNT_LARGE]
    spread = 1.0 + precision**2 * large  # each bright cell's (1 + eps^2 mu)
    mean_bound, var_bound = unit_deviance_bounds()
    dim = n.size - large.size
    mean = float(np.sum(spread + 1.0 / (6.0 * large))) + dim * mean_bound - n_fitted
    var = float(np.sum(2.0 * spread**2 + 2.0 / (3.0 * large))) + dim * var_bound - 2.0 * n_fitted
    if mean <= 0 or var <= 0:
        return 1.0  # no cells beyond the parameters: nothing to test
    return float(gammaincc(mean * mean / var, max(deviance, 0.0) * mean / var))


def check_fit(estimate: Estimate, counts, n_fitted: int, precision: float) -> Estimate:
    """estimate, or the same one with status MISFIT (not valid) when its fit_cost, the deviance of
    counts at its best fit with n_fitted parameters, fails the goodness-of-fit test (p < MISFIT_P)
    for a model of that relative precision. Estimates without a value pass through."""
    if estimate.status not in (Status.OK, Status.AT_BOUND, Status.STREAM_FAULT):
        return estimate
    p = fit_p_value(estimate.fit_cost, counts, n_fitted, precision)
    if not p < MISFIT_P:
        return estimate
    return replace(estimate, status=Status.MISFIT,
                   message=f"the data do not fit the model: deviance {estimate.fit_cost:.4g} over "
                           f"{np.size(counts)} cells, p = {p:.2g} < {MISFIT_P:g} (no source in the prior gives them)"
                           + (f"; {estimate.message}" if estimate.message else ""))
