"""The profile-likelihood curve fit: inner GLM, profile derivatives, recovery, intervals, MC."""
from __future__ import annotations

import math

import numpy as np
import pytest
from curve_fit_cases import (FRAME_PERIOD_S, NOISE_FREE_CASES, STAMPS_S, GrowthCase, bad_window_cases,
                             check_bad_window, draw_case, fit_quietly, seeded_fits)
from scipy.optimize import minimize
from scipy.stats import binom

from tti_core.estimate import ConfidenceKind, Status
from tti_core.estimators.curve_fit.glm import PoissonGrowthGlm
from tti_core.estimators.curve_fit.profile import fit_profile
from tti_core.estimators.curve_fit.window import model_times_s

T_MODEL_S = model_times_s(STAMPS_S, FRAME_PERIOD_S)
LEVEL = 0.90


def poisson_window(case: GrowthCase, seed: int, background: float = 0.0) -> np.ndarray:
    return np.random.default_rng(seed).poisson(case.means() + background).astype(float)


@pytest.mark.parametrize("background", [0.0, 4.0])
def test_inner_fit_matches_a_general_minimiser(background):
    counts = poisson_window(GrowthCase(3.0, -1.0, 60.0), seed=4, background=background)
    glm = PoissonGrowthGlm(counts, T_MODEL_S, background)
    tti = np.array([2.0, 3.0, 4.5])
    fit = glm.fit(tti)
    for row, t in enumerate(tti):
        def nll(beta):
            tau = t - T_MODEL_S
            mu = np.exp(beta[0] + beta[1] * tau - 2 * np.log(tau)) + background
            return mu.sum() - counts @ np.log(mu)
        best = minimize(nll, [fit.ln_c1[row] + 0.3, fit.c2_per_s[row] - 0.2], method="Nelder-Mead",
                        options={"xatol": 1e-10, "fatol": 1e-12, "maxiter": 20000})
        assert fit.nll[row] <= best.fun + 1e-9
        np.testing.assert_allclose([fit.ln_c1[row], fit.c2_per_s[row]], best.x, atol=1e-5)


@pytest.mark.parametrize("c2_held", [False, True])
def test_profile_score_and_information_match_finite_differences(c2_held):
    counts = poisson_window(GrowthCase(3.0, -1.0, 200.0), seed=5)
    glm = PoissonGrowthGlm(counts, T_MODEL_S)
    tti, h = 3.1, 3e-3  # second differences of an nll of 4e4 need h >> sqrt(1e-16 * 4e4)
    base = glm.fit(np.array([tti]))
    fixed = np.array([c2_held])

    def nll(t):
        return glm.fit(np.array([t]), base.ln_c1, base.c2_per_s, c2_fixed=fixed if c2_held else None).nll[0]

    fit = glm.fit(np.array([tti]), base.ln_c1, base.c2_per_s, c2_fixed=fixed if c2_held else None)
    assert glm.score(fit)[0] == pytest.approx((nll(tti + 1e-4) - nll(tti - 1e-4)) / 2e-4, rel=1e-5)
    assert glm.information(fit, c2_free=not c2_held)[0] == pytest.approx(
        (nll(tti + h) - 2 * nll(tti) + nll(tti - h)) / h**2, rel=1e-4)


@pytest.mark.parametrize("case", NOISE_FREE_CASES, ids=str)
def test_noise_free_recovery(case):
    est = fit_profile(case.means(), STAMPS_S)
    assert est.status is Status.OK
    assert abs(est.tti_s / case.tti_s - 1) < 1e-6
    assert est.fit_cost < 1e-8


def test_noise_free_worst_case():
    worst = max(abs(fit_profile(case.means(), STAMPS_S).tti_s / case.tti_s - 1) for case in NOISE_FREE_CASES)
    print(f"\nprofile fitter, noise-free: max relative error of c3 over {len(NOISE_FREE_CASES)} cases {worst:.1e}")
    assert worst < 1e-6


def test_noise_free_recovery_with_background():
    case = GrowthCase(2.0, -1.0, 50.0)
    est = fit_profile(case.means() + 3.0, STAMPS_S, background_per_frame=3.0)
    assert abs(est.tti_s / case.tti_s - 1) < 1e-6


def test_ignoring_a_background_biases_and_modelling_it_does_not():
    case, background = GrowthCase(3.0, -1.0, 30.0), 10.0
    means = case.means() + background
    assert abs(fit_profile(means, STAMPS_S).tti_s / case.tti_s - 1) > 0.05
    assert abs(fit_profile(means, STAMPS_S, background_per_frame=background).tti_s / case.tti_s - 1) < 1e-6


def test_estimate_fields():
    est = fit_profile(poisson_window(GrowthCase(2.0, -1.0, 300.0), seed=6), STAMPS_S)
    assert est.valid and est.method == "curve_fit/profile" and est.interval_level == LEVEL
    assert est.interval_lower_s < est.tti_s < est.interval_upper_s
    assert 0 < est.standard_error_s < est.interval_upper_s - est.interval_lower_s
    assert 0.0 <= est.confidence <= 1.0 and est.confidence_kind is ConfidenceKind.POSTERIOR_20PCT
    assert est.fit_cost > 0 and est.iterations > 50


def test_interval_ends_are_where_the_deviance_reaches_the_critical_value():
    """The Hermite-interpolated ends against exact profile fits there, over seeded windows."""
    rng, errors = np.random.default_rng(23), []
    for _ in range(100):
        counts = rng.poisson(draw_case(rng).means())
        est = fit_profile(counts, STAMPS_S)
        ends = [end for end in (est.interval_lower_s, est.interval_upper_s) if 0 < end < math.inf]
        glm = PoissonGrowthGlm(counts.astype(float), T_MODEL_S)
        deviance = 2 * (glm.fit(np.array(ends)).nll - glm.fit(np.array([est.tti_s])).nll[0])
        errors.extend(np.abs(deviance - 2.705543))  # chi2_1 at 0.90
    print(f"\nLR interval ends of 100 windows: |deviance - 2.7055| at most {max(errors):.4f}")
    assert max(errors) < 0.02


def test_a_wider_level_gives_a_wider_interval():
    counts = poisson_window(GrowthCase(2.0, -1.0, 300.0), seed=8)
    narrow, wide = fit_profile(counts, STAMPS_S, level=0.5), fit_profile(counts, STAMPS_S, level=0.99)
    assert wide.interval_lower_s < narrow.interval_lower_s < narrow.interval_upper_s < wide.interval_upper_s


def test_flat_noisy_data_gives_a_bounded_estimate_and_a_one_sided_interval():
    counts = np.random.default_rng(9).poisson(np.full(200, 20.0))
    est = fit_profile(counts, STAMPS_S, tti_bounds_s=(0.05, 30.0))
    assert est.valid and est.status in (Status.OK, Status.AT_BOUND)
    assert math.isinf(est.interval_upper_s) and est.confidence < 0.5


def test_growth_faster_than_the_search_allows_ends_on_the_lower_bound():
    est = fit_profile(GrowthCase(0.5, -1.0, 100.0).means(), STAMPS_S, tti_bounds_s=(1.0, 20.0))
    assert est.status is Status.AT_BOUND and est.tti_s == 1.0 and est.valid
    assert est.interval_lower_s == 0.0 and est.message == "optimum on a search bound"


def test_background_above_every_count_gives_a_flat_profile_and_misfit():
    """Counts of about 55 a frame under a declared background of 200: no source gives them (the
    means cannot fall below the background), so the flat profile's estimate is MISFIT, not valid."""
    counts = np.random.default_rng(10).poisson(GrowthCase(4.0, -1.0, 5.0).means() + 50.0)
    est = fit_quietly(fit_profile, counts, STAMPS_S, background_per_frame=200.0)
    assert est.status is Status.MISFIT and not est.valid
    assert (est.interval_lower_s, est.interval_upper_s) == (0.0, math.inf) and est.confidence < 0.1


def test_c2_clipping_holds_c2_on_its_bound():
    case = GrowthCase(3.0, -1.0, 100.0)
    means = case.means()
    assert fit_profile(means, STAMPS_S, c2_bounds_per_s=(-2.0, -0.5)).tti_s == pytest.approx(3.0, rel=1e-6)
    clipped = fit_profile(means, STAMPS_S, c2_bounds_per_s=(-0.5, -0.1))
    glm = PoissonGrowthGlm(means, T_MODEL_S)
    held = glm.fit(np.array([clipped.tti_s]), np.array([0.0]), np.array([-0.5]), c2_fixed=np.array([True]))
    assert glm.score(held)[0] == pytest.approx(0.0, abs=1e-6)  # optimum of the held profile
    assert abs(clipped.tti_s / 3.0 - 1) > 0.01


@bad_window_cases
def test_bad_data_gives_an_invalid_estimate_without_warnings(name, counts, t_s, status):
    check_bad_window(fit_profile, counts, t_s, status)


@pytest.mark.parametrize("kwargs, message", [
    ({"level": 1.0}, "level = 1 is out of range: accepted 0 < level < 1"),
    ({"background_per_frame": -1.0}, "background_per_frame = -1 is out of range: accepted 0 <= background"),
    ({"tti_bounds_s": (5.0, 1.0)}, r"tti_bounds_s\[1\] = 1 is out of range: accepted 5 < tti_bounds_s\[1\]"),
    ({"tti_bounds_s": (0.0, 60.0)}, r"tti_bounds_s\[0\] = 0 is out of range: accepted 0.001 <= tti_bounds_s\[0\]"),
    ({"c2_bounds_per_s": (-1.0, 0.5)}, r"c2_bounds_per_s\[1\] = 0.5 is out of range"),
    ({"frame_period_s": -0.01}, "frame_period_s = -0.01 is out of range: accepted 0 < frame_period_s"),
])
def test_bad_parameters_raise_with_exact_messages(kwargs, message):
    with pytest.raises(ValueError, match=message):
        fit_profile(GrowthCase(2.0, -1.0, 100.0).means(), STAMPS_S, **kwargs)


def monte_carlo(runs: int, seed: int) -> dict[str, np.ndarray]:
    """Per run: estimate given, interval covers, interval two-sided, confidence, within 20 %."""
    rows = [(est.valid, est.interval_lower_s <= case.tti_s <= est.interval_upper_s,
             math.isfinite(est.interval_upper_s), est.confidence,
             abs(case.tti_s - est.tti_s) <= 0.2 * est.tti_s)
            for case, est in seeded_fits(fit_profile, runs, seed, level=LEVEL)]
    names = ("valid", "covered", "two_sided", "confidence", "within_20pct")
    return dict(zip(names, map(np.array, zip(*rows))))


def check_monte_carlo(runs: int, seed: int):
    """Every run an estimate; coverage consistent (exact binomial, 99 %) with a true coverage in
    85 to 95 %; the confidence does not over-promise: runs within 20 % are not fewer than the
    sum of the confidences less 3 sd (it is a posterior under a flat prior in ln T over the
    search range, not a calibrated frequency: the sizes are printed)."""
    mc = monte_carlo(runs, seed)
    covered, hits, p = int(mc["covered"].sum()), int(mc["within_20pct"].sum()), mc["confidence"]
    two_sided = mc["two_sided"]
    print(f"\nprofile fitter, {runs} runs: estimates {mc['valid'].mean():.3f}, 90 % interval coverage "
          f"{covered / runs:.3f} ({mc['covered'][two_sided].mean():.3f} of {two_sided.sum()} two-sided, "
          f"{mc['covered'][~two_sided].mean():.3f} of {(~two_sided).sum()} with upper = inf), "
          f"within 20 % {hits / runs:.3f} against mean confidence {p.mean():.3f}")
    assert mc["valid"].all()
    assert binom.ppf(0.005, runs, 0.85) <= covered <= binom.ppf(0.995, runs, 0.95)
    assert hits >= p.sum() - 3 * math.sqrt(np.sum(p * (1 - p)))


def test_monte_carlo_small():
    check_monte_carlo(runs=150, seed=21)


@pytest.mark.slow
def test_monte_carlo():
    check_monte_carlo(runs=2000, seed=22)
