"""The result every TTI estimator returns: value, uncertainty, status (docs/design.md 5.4, 6).

Status codes and confidence kinds mirror the constants of tti_msgs/TtiEstimate and
tti_msgs/TtiConfidence one for one (a test checks it), so nodes copy them without a table.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, replace
from enum import IntEnum

import numpy as np
from scipy.special import erf, ndtri

NAN = math.nan
#: The interval every estimator reports, and the band of its confidence (thesis 5.2.3: 20 %).
INTERVAL_LEVEL = 0.90
CONFIDENCE_FRACTION = 0.2
#: The half-width of a Gaussian's INTERVAL_LEVEL interval in sds (1.645).
GAUSSIAN_HALF_WIDTH_SD = float(ndtri(0.5 + INTERVAL_LEVEL / 2))


class Status(IntEnum):
    """Why an estimate is, or is not, usable (tti_msgs TtiEstimate.STATUS_*)."""

    OK = 0
    DIVERGED = 1  # Newton-Raphson steps grew (thesis 4.3.4.2)
    SINGULAR = 2  # Newton-Raphson Hessian singular (thesis 4.3.4.2)
    MAX_ITERATIONS = 3  # iteration limit before tolerance (thesis 4.3.4.3)
    INSUFFICIENT_DATA = 4  # fewer frames or bins than the method needs
    BAD_INPUT = 5  # wrong shape, NaN or negative counts
    NO_SIGNAL = 6  # all zero or flat: nothing to fit
    SATURATED = 7  # saturated pixels in the window
    AT_BOUND = 8  # the optimum lies on the edge of the searchable range
    STREAM_FAULT = 9  # a stream stalled or the streams' stamps disagree
    TRACK_RESET = 10  # a track was (re)initialised
    MISFIT = 11  # the data do not fit the model: no source in the prior gives them (likelihood.check_fit)


#: Statuses whose tti_s is an estimate a user may act on. AT_BOUND is one: the thesis's own
#: grid search returns its edge entry as the estimate (3.6.2), and the improved methods flag it.
VALID_STATUSES = frozenset({Status.OK, Status.AT_BOUND, Status.TRACK_RESET})


class ConfidenceKind(IntEnum):
    """What the scalar confidence means (TtiConfidence.CONFIDENCE_*)."""

    NONE = 0
    POSTERIOR_20PCT = 1  # P(|TTI - tti_s| <= 0.2 tti_s | data), thesis 5.2.3 rule of thumb
    EMPIRICAL_20PCT = 2  # fraction of similar simulated runs within 20 % (thesis 4.6)


@dataclass(frozen=True)
class Estimate:
    """One window's TTI estimate with its uncertainty.

    tti_s is the time to intercept from the end of the window's last frame. Fields a method
    does not estimate stay NaN (range, velocity, intensity) or -1 (atmosphere_index).
    """

    method: str
    status: Status
    message: str = ""
    tti_s: float = NAN
    range_m: float = NAN
    velocity_mps: float = NAN
    intensity_mw_sr: float = NAN
    atmosphere_index: int = -1
    iterations: int = 0
    standard_error_s: float = NAN
    interval_lower_s: float = NAN
    interval_upper_s: float = NAN
    interval_level: float = INTERVAL_LEVEL
    confidence: float = NAN
    confidence_kind: ConfidenceKind = ConfidenceKind.NONE
    fit_cost: float = NAN
    compute_time_s: float = NAN  # CPU seconds of this process (time.process_time), as the message defines it

    @property
    def valid(self) -> bool:
        """True when tti_s may be used: a valid status and a finite value."""
        return self.status in VALID_STATUSES and math.isfinite(self.tti_s)

    def with_compute_time(self, seconds: float) -> "Estimate":
        """The same estimate with compute_time_s set."""
        return replace(self, compute_time_s=float(seconds))


def invalid(method: str, status: Status, message: str, **fields) -> Estimate:
    """An estimate that carries no value, only why (docs/design.md 9: never a crash)."""
    if status in VALID_STATUSES:
        raise ValueError(f"status {status.name} is a valid status; an invalid estimate needs another")
    return Estimate(method=method, status=status, message=message, **fields)


def gaussian_summary(tti_s: float, sd_s: float) -> tuple[float, float, float]:
    """(lower, upper) TTI of the equal-tailed interval and P(|T - tti_s| <= CONFIDENCE_FRACTION |tti_s|)
    when T is Gaussian with mean tti_s and sd sd_s (the confidence is NaN unless sd_s > 0)."""
    half_width = GAUSSIAN_HALF_WIDTH_SD * sd_s
    confidence = float(erf(CONFIDENCE_FRACTION * abs(tti_s) / (sd_s * math.sqrt(2.0)))) if sd_s > 0 else NAN
    return tti_s - half_width, tti_s + half_width, confidence


def interval_and_band(knots: np.ndarray, cdf: np.ndarray, mean: float, interval_level: float = INTERVAL_LEVEL,
                      band: float = CONFIDENCE_FRACTION) -> tuple[float, float, float]:
    """(lower, upper) TTI of the equal-tailed interval and P(|TTI - mean| <= band mean), from the
    CDF of ln T, linear between the knots."""
    tail = (1 - interval_level) / 2
    lower, upper = np.exp(np.interp([tail, 1 - tail], cdf, knots))
    inside = np.interp(np.log([(1 - band) * mean, (1 + band) * mean]), knots, cdf)
    return float(lower), float(upper), float(np.clip(inside[1] - inside[0], 0, 1))


def log_tti_summary(grid: np.ndarray, cdf: np.ndarray) -> tuple[float, float, float, float, float]:
    """(mean, sd, interval lower, upper, P(|T - mean| <= CONFIDENCE_FRACTION mean)) of T when ln T
    has the CDF cdf on grid (linear between the points: uniform in ln T on each piece, whose mean of
    e^u is e^mid sinh(h) / h with h its half-width)."""
    mass = np.diff(cdf)
    mid = 0.5 * (grid[1:] + grid[:-1])
    half = 0.5 * np.diff(grid)

    def sinhc(a):  # sinh(a) / a, 1 at 0
        return np.where(a > 0, np.sinh(a) / np.where(a > 0, a, 1.0), 1.0)

    mean = float(mass @ (np.exp(mid) * sinhc(half)))
    second = float(mass @ (np.exp(2 * mid) * sinhc(2 * half)))
    return (mean, math.sqrt(max(second - mean**2, 0.0))) + interval_and_band(grid, cdf, mean)
