"""The joint estimator with the atmosphere continuous ("joint/continuous"), in real time.

The joint likelihood of joint/poisson (the rings and the window of the same frames as four
disjoint annuli per 10 Hz bin) with the atmosphere (ozone, visibility, the four arenas) a
continuous nuisance marginalized over the world's prior (estimators/atmosphere_marginal.py), on
the interpolated physics of streams/continuous_model.py. joint/poisson (the 27 presets) and
joint/continuous_exact (the exact physics, about a second a window) stay beside it.
"""
from __future__ import annotations

from tti_core.estimate import Estimate, Status, invalid
from tti_core.estimators import atmosphere_marginal
from tti_core.streams.continuous_model import ContinuousStreamModel

from .poisson import stream_cells

METHOD = "joint/continuous"


def estimate_joint_continuous(rings, window, model: ContinuousStreamModel | None = None) -> Estimate:
    """TTI (s from the window's end) from the ring sums (20, 3) and the window frames (200,) of
    the same frames; either may be None. The statuses and stream faults of joint/poisson's
    estimate_joint: one stream unusable gives STREAM_FAULT with the other's estimate."""
    mode, counts, fault = stream_cells(rings, window, atmosphere_marginal.N_BINS)
    if not mode:
        return invalid(METHOD, Status.BAD_INPUT, fault)
    return atmosphere_marginal.estimate(METHOD, mode, counts, model, fault)
