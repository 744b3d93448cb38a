"""The real-time continuous-atmosphere estimators (param_match/continuous, joint/continuous): calibrated
over the world's prior, and bad input answered with a status, never an exception."""
import math

import numpy as np
import pytest

from tti_core.estimate import Status
from tti_core.estimators.joint.continuous import estimate_joint_continuous
from tti_core.estimators.param_match.continuous import estimate_continuous
from tti_core.evaluation.sampling import draw_fast
from tti_core.evaluation.signals import StreamMeans, signal_model, stream_means
from tti_core.physics.atmosphere import Atmosphere
from tti_core.streams.continuous_model import ARENAS, continuous_stream_model


@pytest.fixture(scope="module")
def model():
    return continuous_stream_model()


def world_windows(n: int, seed: int):
    """n windows of both streams drawn from the exact physics at atmospheres and geometries drawn
    from the world's distributions (the prior the estimators assume, in range, velocity and air)."""
    rng = np.random.default_rng(seed)
    for k in range(n):
        atmosphere = Atmosphere(rng.uniform(0, 150), math.exp(rng.uniform(math.log(3), math.log(100))),
                                ARENAS[rng.integers(4)])
        range_m, velocity = rng.uniform(300, 4500), rng.uniform(200, 1100)
        intensity = math.exp(rng.uniform(math.log(5), math.log(500)))
        means = stream_means(signal_model(atmosphere), [intensity], [velocity], [range_m])
        draws = draw_fast(StreamMeans(rings=means.rings[0], window=means.window[0]), 1, seed * 1000 + k)
        yield range_m / velocity, draws.rings[0], draws.window[0]


@pytest.mark.parametrize("stream", ["joint", "rings"])
def test_intervals_cover_the_truth_over_the_world(model, stream):
    """40 windows of the world: 90 % intervals cover at least 31 (the binomial 99 % lower bound for a
    calibrated 90 % is 31 of 40; measured 36 and 37), and the errors are their stated size (mean
    squared z under 2.5; measured 1.49 and 0.87)."""
    covered, z2 = 0, []
    for tti_s, rings, window in world_windows(40, seed=7 if stream == "joint" else 8):
        e = (estimate_joint_continuous(rings, window, model) if stream == "joint" else estimate_continuous(rings, model))
        assert e.valid, e.message
        covered += e.interval_lower_s <= tti_s <= e.interval_upper_s
        z2.append(((e.tti_s - tti_s) / e.standard_error_s) ** 2)
    assert covered >= 31 and np.mean(z2) < 2.5, (covered, np.mean(z2))


def test_bad_input_gets_a_status_not_an_exception(model):
    _, rings, window = next(world_windows(1, seed=3))
    assert estimate_continuous(np.full((20, 3), np.nan), model).status is Status.BAD_INPUT
    assert estimate_continuous(-rings, model).status is Status.BAD_INPUT
    assert estimate_continuous(rings[:10], model).status is Status.BAD_INPUT
    assert estimate_continuous(np.zeros((20, 3)), model).status is Status.NO_SIGNAL
    fault = estimate_joint_continuous(rings, np.full(200, np.nan), model)
    assert fault.status is Status.STREAM_FAULT and fault.valid is False and "window" in fault.message
    assert estimate_joint_continuous(None, None, model).status is Status.BAD_INPUT
    assert estimate_joint_continuous(np.zeros((20, 3)), np.zeros(200), model).status is Status.NO_SIGNAL


def test_rings_alone_when_the_window_is_missing_equal_the_ring_estimator(model):
    _, rings, _ = next(world_windows(1, seed=5))
    alone = estimate_joint_continuous(rings, None, model)
    assert alone.status is Status.STREAM_FAULT
    assert alone.tti_s == pytest.approx(estimate_continuous(rings, model).tti_s, rel=1e-12)


def test_ridge_points_at_one_ln_tti_merge_into_the_highest():
    """A ridge can revisit a ln T (a bright window's repeated refinement): the points are merged,
    keeping the higher log density, so the interpolation sees x strictly increasing."""
    from tti_core.estimators.atmosphere_marginal import _distinct

    x, f = _distinct(np.array([1.0, 0.5, 1.0, 1.0 + 1e-12, 2.0]), np.array([-3.0, -1.0, -2.0, -5.0, -4.0]))
    assert x.tolist() == [0.5, 1.0, 2.0] and f.tolist() == [-1.0, -2.0, -4.0]
    assert _distinct(np.zeros(0), np.zeros(0))[0].size == 0
