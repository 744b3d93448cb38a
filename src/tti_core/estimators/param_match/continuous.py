"""The ring-only estimator with the atmosphere continuous ("param_match/continuous"), in real time.

The improved parameter matcher of chapter 3's data (the three ring sums of 20 bins of 10 frames)
without the canonical set's 27 atmospheres: the Poisson likelihood of the ring shapes (the
intensity profiled, as param_match/poisson) with ozone, visibility and arena a continuous
nuisance marginalized over the world's prior (estimators/atmosphere_marginal.py), on the
interpolated physics of streams/continuous_model.py. param_match/poisson (the canonical set's
posterior) and the thesis's searches stay beside it.
"""
from __future__ import annotations

from tti_core.estimate import Estimate
from tti_core.estimators import atmosphere_marginal
from tti_core.estimators.likelihood import window_counts
from tti_core.streams.continuous_model import ContinuousStreamModel

METHOD = "param_match/continuous"


def estimate_continuous(z, model: ContinuousStreamModel | None = None) -> Estimate:
    """TTI (s from the window's end) from one window of ring sums (20, 3); bad or empty sums give
    the invalid estimate that says why (BAD_INPUT, NO_SIGNAL)."""
    counts = window_counts(METHOD, z, 3 * atmosphere_marginal.N_BINS)
    if isinstance(counts, Estimate):
        return counts
    return atmosphere_marginal.estimate(METHOD, "rings", counts, model)
