"""The thesis's curve-fitting estimator (Richards 1996, chapter 4), reimplemented faithfully.

Least squares on log data, eps = sum_i (j_i - w_i)^2 (eqs. 4.15, 4.16), with the log model
j(t) = ln c1 + c2 (c3 - t) - 2 ln(c3 - t) (eq. 4.14), minimised by Newton-Raphson on the
gradient (eqs. 4.23 to 4.26) with the analytic Hessian, from the closed-form two-parameter fit
at a guessed c3 (4.3.4.6), with the abort conditions of 4.3.4.2 and the tolerance of 4.3.4.3.

Parameters are p = (ln c1, c2, c3). That is the parametrization the printed Hessian eq. 4.28
implies: its (1,1) entry is n, with no 1/c1^2, and "c1" enters it linearly where ln c1 does.
Derived here (tau_i = c3 - t_i, r_i = j_i - w_i, dr_i = (1, tau_i, c2 - 2/tau_i)):

    grad eps = 2 sum_i r_i dr_i
    H        = 2 sum_i dr_i dr_i^T + 2 sum_i r_i d2r_i,  d2r_i[c2,c3] = 1, d2r_i[c3,c3] = 2/tau_i^2

Compared with the print, eq. 4.28 (docs/curve_fit.md has the term-by-term table):
- it is half this Hessian: right for g = grad(eps)/2, but eq. 4.23 defines g = grad(eps), and
  with that g the printed Dg doubles every Newton step (on a quadratic the iterate is
  reflected through the minimum and never converges);
- its signs of the (1,2) entry, the n c2 term of (1,3), the whole (2,3) entry and the c2/tau
  term of (3,3) are those of the model with exponent -c2 (c3 - t), i.e. c2 = +k v, against
  eq. 4.11 (c2 = -k v) and eqs. 4.12, 4.14;
- even so read, its (2,3) entry has "+ n" where the derivative gives "+ 2n" (a typo);
- its j[i] (as in eq. 4.16) is the observed log data w[i], not the model.

Data handling the thesis leaves open, and our choices:
- Local averaging (4.3.4.7): a frame whose centred 11-frame mean is below `local_average_below`
  counts is replaced by that mean (and its time by the mean time). 11 frames (0.11 s, 5.5 % of
  a 200-frame window) turn the 30 to 40 counts/frame at which the thesis saw Newton-Raphson
  diverge into >= 330 counts per point (log noise 0.055 instead of 0.17), while the curvature
  bias of a centred mean, (W d ln U/dt)^2 / 24, stays below 5e-3 of U for |d ln U/dt| <= 3 /s
  (on noise-free windows it still moves c3 by up to 2 %: a bias the trend's curvature turns
  into TTI). Near the ends the window shrinks symmetrically so it stays centred.
- Abort rule (4.3.4.2): both |c_i+1 - c_i| (Euclidean, over p) and |eps_i+1 - eps_i| "generally
  (though not necessarily monotonically) decrease", so one growth is tolerated and the second
  in a row aborts; c3 behind the last frame is DIVERGED too.
- Initial guess: c3_guess_s, default 2 s (one window length; the thesis's guess is "arbitrary").
- Zeros: log(0) is undefined, so a (possibly averaged) value of 0 is replaced by half a count
  over its averaging window, 0.5 / m counts/frame, before the log.
- The thesis's wavelength correction zeta (4.3.4.5) divides the estimate (default 1.0: none).
- The uncertainty is the Gauss approximation: cov = 2 s^2 H^-1, with s^2 the residual variance
  of the unaveraged log data (averaged residuals are correlated and would understate it); the
  interval is the Wald one at 90 %; confidence is P(|TTI - tti_s| <= 0.2 tti_s) under that
  normal law (ConfidenceKind.POSTERIOR_20PCT).
"""
from __future__ import annotations

import math

import numpy as np

from tti_core.estimate import INTERVAL_LEVEL, ConfidenceKind, Estimate, Status, gaussian_summary, invalid
from tti_core.validation import check_int, check_positive, check_range

from .window import FitWindow, prepare_window

METHOD = "curve_fit/thesis"
#: Half-width of the local-averaging window in frames (window = 2 * 5 + 1 = 11 frames).
AVERAGE_HALF_WIDTH = 5
#: Default c3 guess, TTI from the end of the window (s): the thesis's guess is "arbitrary" (4.3.4.6).
DEFAULT_C3_GUESS_S = 2.0
#: Condition number above which the Hessian counts as singular (4.3.4.2).
SINGULAR_CONDITION = 1e12
#: Successive growths of the step (or of the error change) that abort (4.3.4.2): the thesis says
#: both "generally (though not necessarily monotonically) decrease", so one growth is tolerated.
ABORT_AFTER_GROWTHS = 2


def local_average(counts: np.ndarray, t_model_s: np.ndarray, below: float,
                  half_width: int = AVERAGE_HALF_WIDTH) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Local averaging (4.3.4.7): (values, times, frames averaged) with low frames smoothed."""
    n = counts.size
    idx = np.arange(n)
    h = np.minimum(half_width, np.minimum(idx, n - 1 - idx))
    lo, hi, frames = idx - h, idx + h + 1, 2 * h + 1
    sum_counts = np.concatenate(([0.0], np.cumsum(counts)))
    sum_t = np.concatenate(([0.0], np.cumsum(t_model_s)))
    mean_counts = (sum_counts[hi] - sum_counts[lo]) / frames
    low = mean_counts < below
    values = np.where(low, mean_counts, counts)
    times = np.where(low, (sum_t[hi] - sum_t[lo]) / frames, t_model_s)
    return values, times, np.where(low, frames, 1)


def log_data(values: np.ndarray, frames_averaged: np.ndarray | int = 1) -> np.ndarray:
    """w = ln(values), a zero replaced by half a count over its averaging window."""
    return np.log(np.where(values > 0, values, 0.5 / np.asarray(frames_averaged, dtype=float)))


def two_parameter_fit(c3: float, t_model_s: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Closed-form (ln c1, c2) for fixed c3 (4.3.4.6): OLS of w + 2 ln tau on [1, tau]."""
    tau = c3 - t_model_s
    z = w + 2.0 * np.log(tau)
    dtau = tau - tau.mean()
    c2 = dtau @ (z - z.mean()) / (dtau @ dtau)
    return np.array([z.mean() - c2 * tau.mean(), c2, c3])


def log_fit_cost(params: np.ndarray, t_model_s: np.ndarray, w: np.ndarray) -> float:
    """eps of eq. 4.15 at params = (ln c1, c2, c3)."""
    ln_c1, c2, c3 = params
    tau = c3 - t_model_s
    r = ln_c1 + c2 * tau - 2.0 * np.log(tau) - w  # eq. 4.14 minus data
    return float(r @ r)


def log_fit_derivatives(params: np.ndarray, t_model_s: np.ndarray,
                        w: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Analytic gradient (eq. 4.23, g = grad eps) and Hessian (eq. 4.27, Dg) of eps at params."""
    ln_c1, c2, c3 = params
    tau = c3 - t_model_s
    r = ln_c1 + c2 * tau - 2.0 * np.log(tau) - w
    jac = np.stack([np.ones_like(tau), tau, c2 - 2.0 / tau], axis=1)  # d r / d p
    gradient = 2.0 * jac.T @ r
    hessian = 2.0 * jac.T @ jac
    hessian[1, 2] += 2.0 * r.sum()  # d2 r / d c2 d c3 = 1
    hessian[2, 1] = hessian[1, 2]
    hessian[2, 2] += 4.0 * (r @ tau**-2)  # d2 r / d c3^2 = 2 / tau^2
    return gradient, hessian


def _singular(hessian: np.ndarray) -> bool:
    """Dg not finite, or its condition number above SINGULAR_CONDITION (4.3.4.2)."""
    return not np.all(np.isfinite(hessian)) or np.linalg.cond(hessian) > SINGULAR_CONDITION


def _newton_raphson(p: np.ndarray, t: np.ndarray, w: np.ndarray, tolerance: float,
                    max_iterations: int) -> tuple[Status, np.ndarray, float, int, str]:
    """Iterate eqs. 4.25, 4.26 from p; return (status, params, eps, iterations, message)."""
    eps = log_fit_cost(p, t, w)
    last_step, last_change = math.inf, math.inf
    step_growths = change_growths = 0
    for iteration in range(1, max_iterations + 1):
        gradient, hessian = log_fit_derivatives(p, t, w)
        if _singular(hessian):
            return Status.SINGULAR, p, eps, iteration, "Hessian Dg is singular (4.3.4.2)"
        step = np.linalg.solve(hessian, gradient)
        p_next = p - step  # eq. 4.25
        if not np.all(np.isfinite(p_next)) or p_next[2] <= t.max():
            return Status.DIVERGED, p, eps, iteration, "c3 stepped behind the last frame"
        eps_next = log_fit_cost(p_next, t, w)  # eq. 4.26 (d_i+1 is evaluated on the next pass)
        step_size, change = float(np.linalg.norm(step)), abs(eps_next - eps)
        if change < tolerance:  # 4.3.4.3
            return Status.OK, p_next, eps_next, iteration, "converged"
        step_growths = step_growths + 1 if step_size > last_step else 0
        change_growths = change_growths + 1 if change > last_change else 0
        if step_growths >= ABORT_AFTER_GROWTHS:  # 4.3.4.2: |c_i+1 - c_i| keeps growing
            return Status.DIVERGED, p_next, eps_next, iteration, "step |c_i+1 - c_i| grew (4.3.4.2)"
        if change_growths >= ABORT_AFTER_GROWTHS:  # 4.3.4.2: |eps_i+1 - eps_i| keeps growing
            return Status.DIVERGED, p_next, eps_next, iteration, "error change grew (4.3.4.2)"
        p, eps, last_step, last_change = p_next, eps_next, step_size, change
    return Status.MAX_ITERATIONS, p, eps, max_iterations, f"no convergence in {max_iterations} iterations"


def _uncertainty(p: np.ndarray, window: FitWindow, t: np.ndarray, w: np.ndarray) -> float:
    """Standard error of c3 (s): cov = 2 s^2 H^-1, s^2 from the unaveraged log residuals."""
    raw_w = log_data(window.counts)
    ln_c1, c2, c3 = p
    tau = c3 - window.t_model_s
    r = ln_c1 + c2 * tau - 2.0 * np.log(tau) - raw_w
    variance = (r @ r) / (r.size - p.size)
    _, hessian = log_fit_derivatives(p, t, w)
    if _singular(hessian):
        return math.nan
    var_c3 = 2.0 * variance * np.linalg.inv(hessian)[2, 2]
    return math.sqrt(var_c3) if var_c3 > 0 else math.nan


def fit_thesis(counts, t_s, *, frame_period_s: float = 0.01, zeta: float = 1.0,
               tolerance: float = 1e-5, max_iterations: int = 50, c3_guess_s: float | None = None,
               local_average_below: float = 50.0) -> Estimate:
    """TTI (s, from the end of the last frame) by the thesis's Newton-Raphson log fit.

    Bad parameters raise ValueError; bad data returns an invalid estimate (BAD_INPUT,
    INSUFFICIENT_DATA, NO_SIGNAL); a failed iteration returns DIVERGED, SINGULAR or
    MAX_ITERATIONS with the last iterate's cost, as the thesis would abort.
    """
    check_positive("frame_period_s", frame_period_s, "s")
    check_positive("zeta", zeta)
    check_positive("tolerance", tolerance)
    check_int("max_iterations", max_iterations, 1)
    check_range("local_average_below", local_average_below, 0.0, unit="counts")  # 0: never average
    c3_guess = DEFAULT_C3_GUESS_S if c3_guess_s is None else check_positive("c3_guess_s", c3_guess_s, "s")
    window = prepare_window(METHOD, counts, t_s, frame_period_s)
    if isinstance(window, Estimate):
        return window
    with np.errstate(all="ignore"):
        values, t, frames = local_average(window.counts, window.t_model_s, local_average_below)
        w = log_data(values, frames)
        p0 = two_parameter_fit(c3_guess, t, w)  # 4.3.4.6
        status, p, eps, iterations, message = _newton_raphson(p0, t, w, tolerance, max_iterations)
        if status is not Status.OK:
            return invalid(METHOD, status, message, iterations=iterations, fit_cost=eps)
        tti_s = p[2] / zeta  # eq. 4.29
        se_s = _uncertainty(p, window, t, w) / zeta
    lower, upper, confidence = gaussian_summary(float(tti_s), float(se_s))
    return Estimate(method=METHOD, status=Status.OK, message=message, tti_s=float(tti_s),
                       iterations=iterations, standard_error_s=se_s,
                       interval_lower_s=max(lower, 0.0), interval_upper_s=upper,
                       interval_level=INTERVAL_LEVEL, confidence=confidence,
                       confidence_kind=ConfidenceKind.POSTERIOR_20PCT, fit_cost=eps)
