"""curve_fit/continuous: the window alone on the continuous physics model, calibrated over the
world's prior; its bins are the window's last 200 frames aligned on its end; bad input gets a
status, never an exception or a warning."""
import numpy as np
import pytest
from curve_fit_cases import STAMPS_S, bad_window_cases, check_bad_window, fit_quietly
from test_atmosphere_marginal import world_windows

from tti_core.estimate import Status
from tti_core.estimators import atmosphere_marginal
from tti_core.estimators.curve_fit.continuous import N_FRAMES, fit_continuous, window_bins
from tti_core.streams.continuous_model import continuous_stream_model


@pytest.fixture(scope="module")
def model():
    return continuous_stream_model()


def test_intervals_cover_the_truth_over_the_world(model):
    """40 world windows (the exact physics, atmospheres and geometries from the world's prior):
    the 90 % intervals cover at least 31 (the binomial 99 % lower bound of a calibrated 90 % is
    31 of 40) and at most 40, and the errors are their stated size (mean squared z under 2.5)."""
    covered, z2 = 0, []
    for tti_s, _, window in world_windows(40, seed=9):
        e = fit_quietly(fit_continuous, window, STAMPS_S, model=model)
        assert e.valid, e.message
        covered += e.interval_lower_s <= tti_s <= e.interval_upper_s
        z2.append(((e.tti_s - tti_s) / e.standard_error_s) ** 2)
    print(f"\ncurve_fit/continuous over 40 world windows: {covered} covered, mean z^2 {np.mean(z2):.2f}")
    assert covered >= 31 and np.mean(z2) < 2.5, (covered, np.mean(z2))


def test_bins_are_the_last_200_frames_aligned_on_the_end(model):
    _, _, window = next(world_windows(1, seed=4))
    longer = np.concatenate([np.full(7, 3.0), window])
    stamps = STAMPS_S[0] - 0.01 * np.arange(7, 0, -1)
    assert window_bins(longer).tolist() == window.reshape(20, 10).sum(axis=1).tolist()
    direct = atmosphere_marginal.estimate("curve_fit/continuous", "window", window.reshape(20, 10).sum(axis=1), model)
    e = fit_continuous(longer, np.concatenate([stamps, STAMPS_S]), model=model)
    assert e.tti_s == direct.tti_s and e.interval_upper_s == direct.interval_upper_s and e.method == direct.method
    assert N_FRAMES == 200


@bad_window_cases
def test_bad_data_gives_an_invalid_estimate_without_warnings(name, counts, t_s, status, model):
    check_bad_window(lambda c, t: fit_continuous(c, t, model=model), counts, t_s, status)


def test_frames_the_model_does_not_describe_are_refused(model):
    _, _, window = next(world_windows(1, seed=4))
    short = fit_quietly(fit_continuous, window[:150], STAMPS_S[:150], model=model)
    assert short.status is Status.INSUFFICIENT_DATA and "200" in short.message
    slow = fit_quietly(fit_continuous, window, 2 * STAMPS_S, frame_period_s=0.02, model=model)
    assert slow.status is Status.BAD_INPUT and "10 ms" in slow.message
    gap = STAMPS_S + np.where(np.arange(200) >= 120, 0.05, 0.0)  # 5 frames missing inside the window
    assert fit_quietly(fit_continuous, window, gap, model=model).status is Status.BAD_INPUT


def _thesis_estimates(model, name: str, reps: int):
    """A thesis-set case and curve_fit/continuous on its campaign's first reps draws."""
    from tti_core.evaluation.cases import thesis_set
    from tti_core.evaluation.runner import case_draws, case_means

    case = next(c for c in thesis_set() if c.case == name)
    draws = case_draws(case, case_means(case), reps)
    return case, [fit_quietly(fit_continuous, w, draws.t_s, model=model) for w in draws.window]


def test_a_bright_near_window_of_the_thesis_set_is_estimated(model):
    """ATM 5, 500 mW/sr, 250 m/s at 1000 m (TTI 4 s), the campaign's first 20 draws: each gives an
    estimate (one of them once revisited a ridge point and raised)."""
    _, estimates = _thesis_estimates(model, "A05-v250-J500-R1000", 20)
    assert all(e.valid for e in estimates), [e.message for e in estimates if not e.valid]


def test_a_bright_near_window_of_the_thesis_set_is_calibrated(model):
    """The same 20 draws, each within 4 of its own standard errors of the truth (max |z| 3.6, 2.3
    before the peak fits' damped steps; mean z^2 2.7 over the 20, 1.5 before: a bright near window
    is hard for the ridge quadrature, and the better peaks moved it). When arenas were pruned by their Laplace evidence at the peak, rounding flipped
    which were kept, and on Ubuntu 24.04's numpy draw 7 kept only two confidently wrong ones: 0.9 s
    off with a standard error of 0.062 s (z 14)."""
    case, estimates = _thesis_estimates(model, "A05-v250-J500-R1000", 20)
    z = [(e.tti_s - case.tti_s) / e.standard_error_s for e in estimates]
    assert max(abs(x) for x in z) < 4, np.round(z, 2)


def test_a_window_ending_at_the_range_prior_edge_is_fitted(model):
    """ATM 19, 15 mW/sr, 1000 m/s, the last frame at 100 m (TTI 0.1 s, the range prior's edge), the
    campaign's first 5 draws: each a valid estimate within 4 of its standard errors of the truth.
    The window alone hardly sees velocity, ozone or visibility, so the Fisher step was all along
    those directions; cut to its largest move it left ln T where the lattice's seed put it (0.11 s),
    no halving went uphill, and all 5 ended MISFIT (deviance 690 to 830 on 20 bins) at 0.1085 s.
    Damped (Levenberg-Marquardt) steps where the halvings fail reach the peak (measured: deviances
    8 to 34, |z| up to 3.3)."""
    case, estimates = _thesis_estimates(model, "A19-v1000-J15-R100", 5)
    assert all(e.valid and e.status is not Status.MISFIT for e in estimates), [e.message for e in estimates]
    z = [(e.tti_s - case.tti_s) / e.standard_error_s for e in estimates]
    assert max(abs(x) for x in z) < 4, np.round(z, 2)
