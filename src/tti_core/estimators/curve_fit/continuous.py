"""The window-only estimator on the physics ("curve_fit/continuous"), in real time.

The curve-fit node's data (the rho-window counts of 200 frames of 10 ms) without eq. 4.12's
single-extinction growth model: the window's frames are summed into the 20 bins of 10 frames
that end with the window (the ring bins' alignment), and their Poisson likelihood on the
continuous stream model (streams/continuous_model.py: the exact physics, direct and scattered
light, interpolated) is marginalized over ozone, visibility and arena and the box prior on range
and velocity (estimators/atmosphere_marginal.py, the window mode: the annuli A + B). So the
scattered light in the 10 deg window and the band effect that bias eq. 4.12 (docs/curve_fit.md)
are in the model, and the interval is the posterior's. curve_fit/profile and the thesis's
Newton-Raphson (curve_fit/thesis) stay beside it.
"""
from __future__ import annotations

import numpy as np

from tti_core.estimate import Estimate, Status, invalid
from tti_core.estimators import atmosphere_marginal
from tti_core.streams.continuous_model import ContinuousStreamModel

from .window import prepare_window

METHOD = "curve_fit/continuous"
FRAMES_PER_BIN = 10
N_FRAMES = atmosphere_marginal.N_BINS * FRAMES_PER_BIN
#: The model's frame period (s): its bins are 10 frames of BIN_S / 10.
FRAME_PERIOD_S = atmosphere_marginal.BIN_S / FRAMES_PER_BIN
#: Largest relative departure of the frame period, and of the stamps' spacing, from the model's.
PERIOD_TOLERANCE = 0.01


def window_bins(counts: np.ndarray) -> np.ndarray:
    """The last N_FRAMES frames summed into bins of FRAMES_PER_BIN, aligned on the window's end."""
    return counts[-N_FRAMES:].reshape(-1, FRAMES_PER_BIN).sum(axis=1)


def fit_continuous(counts, t_s, *, frame_period_s: float = FRAME_PERIOD_S,
                   model: ContinuousStreamModel | None = None) -> Estimate:
    """TTI (s from the end of the last frame) from the window's frames (the last N_FRAMES of
    them; stamps t_s, end of integration) on the continuous model of the source's AOA cell
    (boresight if None).

    Bad data returns an invalid estimate (BAD_INPUT, INSUFFICIENT_DATA, NO_SIGNAL), as the other
    fitters do; frames that are not the model's (another period, or not consecutive) are BAD_INPUT.
    """
    window = prepare_window(METHOD, counts, t_s, frame_period_s)
    if isinstance(window, Estimate):
        return window
    if window.counts.size < N_FRAMES:
        return invalid(METHOD, Status.INSUFFICIENT_DATA,
                       f"{window.counts.size} frames; the continuous model needs the last {N_FRAMES} "
                       f"({atmosphere_marginal.N_BINS} bins of {FRAMES_PER_BIN})")
    spacing = np.diff(np.asarray(t_s, dtype=float)[-N_FRAMES:])
    worst = max(abs(frame_period_s / FRAME_PERIOD_S - 1), float(np.max(np.abs(spacing / FRAME_PERIOD_S - 1))))
    if worst > PERIOD_TOLERANCE:
        return invalid(METHOD, Status.BAD_INPUT,
                       f"frames of {frame_period_s * 1e3:g} ms stamped {spacing.min() * 1e3:g} to "
                       f"{spacing.max() * 1e3:g} ms apart: the continuous model is for consecutive "
                       f"{FRAME_PERIOD_S * 1e3:g} ms frames")
    return atmosphere_marginal.estimate(METHOD, "window", window_bins(window.counts), model)
