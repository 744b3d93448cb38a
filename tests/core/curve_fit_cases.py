"""Synthetic windows of the eq. 4.12 form and bad windows, shared by the curve-fit tests."""
from __future__ import annotations

import warnings
from collections.abc import Callable, Iterator
from dataclasses import dataclass

import numpy as np
import pytest

from tti_core.estimate import Estimate, Status
from tti_core.estimators.curve_fit.window import model_counts, model_times_s

FRAME_PERIOD_S = 0.01
N_FRAMES = 200
#: End-of-integration stamps of a 2 s window at 100 Hz, starting at an arbitrary clock.
STAMPS_S = 37.0 + FRAME_PERIOD_S * np.arange(1, N_FRAMES + 1)


@dataclass(frozen=True)
class GrowthCase:
    """An eq. 4.12 window: TTI from the end of the last frame, c2 = -k v, counts in the last frame."""

    tti_s: float
    c2_per_s: float
    end_counts: float

    def means(self, t_s: np.ndarray = STAMPS_S) -> np.ndarray:
        """Expected counts per frame at the frames' mid-integration times."""
        t_model_s = model_times_s(t_s, FRAME_PERIOD_S)
        c1 = self.end_counts / model_counts(1.0, self.c2_per_s, self.tti_s, t_model_s[-1:])[0]
        return model_counts(c1, self.c2_per_s, self.tti_s, t_model_s)


#: Noise-free cases over the realistic range: k 1.5e-3 to 3e-3 /m, v 250 to 750 m/s, 10 to 1000 counts.
NOISE_FREE_CASES = [GrowthCase(tti, -k * v, end) for tti in (0.5, 2.0, 4.0, 6.0)
                    for k, v, end in ((1.5e-3, 250.0, 10.0), (2e-3, 500.0, 100.0), (3e-3, 750.0, 1000.0))]


def draw_case(rng: np.random.Generator) -> GrowthCase:
    """Realistic parameters: TTI 2 to 6 s, k 1.5e-3 to 3e-3 /m, v 250 to 750 m/s, 10 to 1000 counts."""
    k_per_m, v_mps = rng.uniform(1.5e-3, 3e-3), rng.uniform(250.0, 750.0)
    return GrowthCase(rng.uniform(2.0, 6.0), -k_per_m * v_mps, 10 ** rng.uniform(1.0, 3.0))


def fit_quietly(fitter: Callable[..., Estimate], counts, t_s, **kwargs) -> Estimate:
    """fitter(counts, t_s, **kwargs) with every warning raised as an error."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        return fitter(counts, t_s, **kwargs)


def seeded_fits(fitter: Callable[..., Estimate], runs: int, seed: int,
                **kwargs) -> Iterator[tuple[GrowthCase, Estimate]]:
    """(case, estimate) of `runs` seeded Poisson windows of draw_case, warnings as errors."""
    rng = np.random.default_rng(seed)
    for _ in range(runs):
        case = draw_case(rng)
        yield case, fit_quietly(fitter, rng.poisson(case.means()), STAMPS_S, **kwargs)


def bad_windows() -> list[tuple[str, object, object, Status]]:
    """(name, counts, t_s, expected status) for every kind of bad data the fitters must refuse."""
    good = GrowthCase(2.0, -1.0, 100.0).means()
    with_nan, negative, backwards = good.copy(), good.copy(), STAMPS_S.copy()
    with_nan[50] = np.nan
    negative[7] = -1.0
    backwards[[10, 11]] = backwards[[11, 10]]
    return [
        ("two-dimensional counts", good.reshape(20, 10), STAMPS_S.reshape(20, 10), Status.BAD_INPUT),
        ("shapes differ", good, STAMPS_S[:-1], Status.BAD_INPUT),
        ("not numbers", ["a"] * N_FRAMES, STAMPS_S, Status.BAD_INPUT),
        ("NaN count", with_nan, STAMPS_S, Status.BAD_INPUT),
        ("infinite stamp", good, np.where(np.arange(N_FRAMES) == 3, np.inf, STAMPS_S), Status.BAD_INPUT),
        ("negative count", negative, STAMPS_S, Status.BAD_INPUT),
        ("stamps not increasing", good, backwards, Status.BAD_INPUT),
        ("too few frames", good[:9], STAMPS_S[:9], Status.INSUFFICIENT_DATA),
        ("empty", [], [], Status.INSUFFICIENT_DATA),
        ("all zero", np.zeros(N_FRAMES), STAMPS_S, Status.NO_SIGNAL),
        ("flat", np.full(N_FRAMES, 40.0), STAMPS_S, Status.NO_SIGNAL),
    ]


#: Parametrizes a test over bad_windows() as (name, counts, t_s, status).
bad_window_cases = pytest.mark.parametrize("name, counts, t_s, status", bad_windows(),
                                           ids=[bad[0] for bad in bad_windows()])


def check_bad_window(fitter: Callable[..., Estimate], counts, t_s, status: Status):
    """The fitter returns an invalid estimate with `status` and a message: no raise, no warning."""
    est = fit_quietly(fitter, counts, t_s)
    assert est.status is status and not est.valid and est.message
