"""The data both curve fitters take: checked rho-window counts on a model time axis.

A window is `counts` (n,) per frame and `t_s` (n,), the END-of-integration stamps. The model
(eq. 4.12) is evaluated at each frame's mid-integration time, and every fitter works on the
time axis whose origin is the end of the last frame, so its c3 is directly the reported TTI:

    t_model_s = t_s - t_s[-1] - frame_period_s / 2      (all <= -frame_period_s / 2)

Bad data never raises (docs/design.md 9): `prepare_window` returns an invalid `Estimate` saying why.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tti_core.estimate import Estimate, Status, invalid

#: Fewest frames a fit accepts: 3 parameters plus at least 7 residual degrees of freedom.
MIN_FRAMES = 10


@dataclass(frozen=True)
class FitWindow:
    """A checked window: float counts and model times (s, origin at the end of the last frame)."""

    counts: np.ndarray
    t_model_s: np.ndarray


def model_counts(c1: float, c2_per_s: float, tti_s: float, t_model_s) -> np.ndarray:
    """Expected counts per frame, eq. 4.12: U(t) = c1 exp(c2 (c3 - t)) / (c3 - t)^2, c3 = tti_s."""
    tau_s = tti_s - np.asarray(t_model_s, dtype=float)
    return c1 * np.exp(c2_per_s * tau_s) / tau_s**2


def model_times_s(t_s, frame_period_s: float) -> np.ndarray:
    """Mid-integration times of frames stamped at t_s, with the end of the last frame as origin."""
    t_s = np.asarray(t_s, dtype=float)
    return t_s - t_s[-1] - 0.5 * frame_period_s


def prepare_window(method: str, counts, t_s, frame_period_s: float) -> FitWindow | Estimate:
    """Check a window; return it as a FitWindow, or an invalid estimate saying what is wrong."""
    try:
        counts = np.asarray(counts, dtype=float)
        t_s = np.asarray(t_s, dtype=float)
    except (TypeError, ValueError) as err:
        return invalid(method, Status.BAD_INPUT, f"counts and t_s must be numeric arrays: {err}")
    if counts.ndim != 1 or t_s.shape != counts.shape:
        return invalid(method, Status.BAD_INPUT,
                       f"counts {counts.shape} and t_s {t_s.shape} must both have shape (n,)")
    if not (np.all(np.isfinite(counts)) and np.all(np.isfinite(t_s))):
        return invalid(method, Status.BAD_INPUT, "counts and t_s must be finite (no NaN or inf)")
    if np.any(counts < 0):
        return invalid(method, Status.BAD_INPUT, f"counts must be >= 0; min is {counts.min():g}")
    if counts.size < MIN_FRAMES:
        return invalid(method, Status.INSUFFICIENT_DATA,
                       f"{counts.size} frames; a fit needs at least {MIN_FRAMES}")
    if np.any(np.diff(t_s) <= 0):
        return invalid(method, Status.BAD_INPUT, "t_s must be strictly increasing")
    if np.ptp(counts) == 0:
        return invalid(method, Status.NO_SIGNAL,
                       f"counts are flat ({counts[0]:g} in every frame): no growth to fit")
    return FitWindow(counts=counts, t_model_s=model_times_s(t_s, frame_period_s))
