"""The goodness-of-fit check (estimators.likelihood.check_fit): its p-value is calibrated on Poisson
data, conservative on dim cells, tolerant of a template error within the model precision; every
improved estimator turns data no source gives into MISFIT (not valid, not fused by the tracker)
and leaves a clean window alone. bench/bench_misfit.py measures the rates over thousands of windows."""
import math

import numpy as np
import pytest

from tti_core.estimate import VALID_STATUSES, Estimate, Status
from tti_core.estimators.curve_fit.profile import fit_profile
from tti_core.estimators.joint.continuous import estimate_joint_continuous
from tti_core.estimators.joint.poisson import estimate_joint
from tti_core.estimators.likelihood import GROWTH_PRECISION, MISFIT_P, PRESET_PRECISION, check_fit, fit_p_value
from tti_core.estimators.param_match.canonical_set import load_canonical_set
from tti_core.estimators.param_match.poisson import estimate_poisson
from tti_core.evaluation.cases import make_case
from tti_core.evaluation.runner import case_draws, case_means
from tti_core.evaluation.signals import FRAME_PERIOD_S
from tti_core.tracking import USABLE

DRAWS = 20_000


def p_values(means: np.ndarray, seed: int, precision: float = 0.0) -> np.ndarray:
    """p of DRAWS Poisson windows of the given means, tested against those same means (nothing fitted)."""
    counts = np.random.default_rng(seed).poisson(means, size=(DRAWS, means.size)).astype(float)
    deviance = 2.0 * np.sum(np.where(counts > 0, counts * np.log(np.maximum(counts, 1) / means), 0.0)
                            - (counts - means), axis=1)
    return np.array([fit_p_value(d, c, 0, precision) for d, c in zip(deviance, counts)])


@pytest.mark.parametrize("level", [0.05, 0.01, 0.001])
def test_p_is_calibrated_on_bright_poisson_cells(level):
    """60 cells of 50 counts: P(p < level) = level, within 4 binomial sigmas."""
    rate = np.mean(p_values(np.full(60, 50.0), seed=1) < level)
    assert abs(rate - level) <= 4 * math.sqrt(level * (1 - level) / DRAWS) + 1e-4


def test_p_is_conservative_on_dim_cells():
    """200 cells of 0.2 to 3 counts (a dim curve-fit window): the cells' moments are bounded, so
    false alarms stay below the level."""
    means = np.geomspace(0.2, 3.0, 200)
    p = p_values(means, seed=2)
    assert np.mean(p < 0.05) <= 0.05 and np.mean(p < MISFIT_P) <= 2e-4


def test_a_template_error_within_the_model_precision_is_not_a_misfit():
    """Counts 0.5 % above and below the model in alternate cells at 1e6 counts a cell: Poisson
    noise alone would call that a misfit; within a model precision of 1 % it is not, nor a 4 %
    error within the presets' 5 %."""
    model = np.full(60, 1e6)
    counts = np.round(model * (1 + 0.005 * (-1) ** np.arange(60)))
    deviance = float(2 * np.sum(counts * np.log(counts / model) - (counts - model)))
    assert fit_p_value(deviance, counts, 3, precision=0.0) < MISFIT_P
    assert fit_p_value(deviance, counts, 3, GROWTH_PRECISION) > 0.01
    counts = np.round(model * (1 + 0.04 * (-1) ** np.arange(60)))
    deviance = float(2 * np.sum(counts * np.log(counts / model) - (counts - model)))
    assert fit_p_value(deviance, counts, 3, GROWTH_PRECISION) < MISFIT_P < fit_p_value(deviance, counts, 3,
                                                                                         PRESET_PRECISION)


def test_check_fit_keeps_the_fields_and_leaves_invalid_estimates_alone():
    good = Estimate(method="m", status=Status.AT_BOUND, tti_s=3.0, fit_cost=60.0)
    bad = Estimate(method="m", status=Status.OK, tti_s=3.0, fit_cost=1e6, message="edge")
    counts = np.full(60, 100.0)
    assert check_fit(good, counts, 4, PRESET_PRECISION) is good
    flagged = check_fit(bad, counts, 4, PRESET_PRECISION)
    assert flagged.status == Status.MISFIT and not flagged.valid and flagged.tti_s == 3.0
    assert flagged.message.startswith("the data do not fit the model") and flagged.message.endswith("; edge")
    assert Status.MISFIT not in VALID_STATUSES and Status.MISFIT not in USABLE  # the tracker never fuses one
    no_value = Estimate(method="m", status=Status.NO_SIGNAL, fit_cost=1e9)
    assert check_fit(no_value, counts, 4, PRESET_PRECISION) is no_value


@pytest.fixture(scope="module")
def clean():
    """Two repetitions of a bright thesis cell (ATM 5, 500 m/s, 1500 m, 150 mW/sr)."""
    case = make_case("bright", 1500.0, 500.0, 150.0, atmosphere=5, seed=3)
    return case_draws(case, case_means(case), 2)


def run_all(rings, window, t_s, continuous: bool = False) -> dict:
    out = {"param_match/poisson": estimate_poisson(rings, load_canonical_set()),
           "curve_fit/profile": fit_profile(window, t_s, frame_period_s=FRAME_PERIOD_S),
           "joint/poisson": estimate_joint(rings, window)}
    if continuous:
        out["joint/continuous"] = estimate_joint_continuous(rings, window)
    return out


def test_clean_windows_are_not_misfit(clean):
    for k in range(2):
        for method, est in run_all(clean.rings[k], clean.window[k], clean.t_s, continuous=k == 0).items():
            assert est.valid, f"{method}: {est.status.name} {est.message}"


def test_hostile_sums_are_misfit(clean):
    """Issue 25's probe: ring sums of 1e15, and random counts; a sensor stuck from mid-window."""
    rng = np.random.default_rng(4)
    stuck_rings, stuck_window = clean.rings[0].copy(), clean.window[0].copy()
    stuck_rings[10:], stuck_window[100:] = stuck_rings[9], stuck_window[99]
    windows = {"1e15": (np.full((20, 3), 1e15), np.full(200, 1e14)),
               "random": (rng.integers(0, 10_000, (20, 3)).astype(float), rng.integers(0, 1000, 200).astype(float)),
               "stuck": (stuck_rings, stuck_window)}
    for kind, (rings, window) in windows.items():
        for method, est in run_all(rings, window, clean.t_s, continuous=kind == "random").items():
            if method == "curve_fit/profile" and kind == "1e15":
                assert est.status == Status.NO_SIGNAL  # flat frames: nothing to fit, before any test
                continue
            assert est.status == Status.MISFIT and not est.valid, f"{kind}, {method}: {est.status.name}"
