"""The joint ring-and-window estimator ("joint/poisson"): one likelihood over both streams.

Overlap. Both streams come from the same pixels and frames: ring 1 [0, 2.5) deg lies inside
the rho window [0, 10), which lies inside rings 1 + 2. With the disjoint annuli
A = [0, 2.5), B = [2.5, 10), C = [10, 14), D = [14, 45) deg (model.py) the data of a bin are
  A = ring 1,  B = window_bin - ring 1,  C = ring 2 + ring 1 - window_bin,  D = ring 3,
exact integer identities when the node centres every sum on the same AOA per frame, and
A, B, C, D are independent Poisson (A given A + B is binomial: the sampler's law). Negative B or
C means the streams do not describe the same pixels: STREAM_FAULT, rings alone.

Within-bin timing. The window's 100 Hz frames also say how its counts fall inside each 10 Hz
bin. That multinomial term is dropped: for a smooth growth its Fisher information on TTI is of
order (bin / window)^2 = 1/400 of the between-bin information; the bound without it is 0.03 to
0.18 % above the bound with it on the thesis cells (bench/bench_joint_tracker.py).

Likelihood. The means are J h_i(atm, T, v) with h from the time-warped annulus tables. Profiled
in J > 0 this leaves the multinomial log-likelihood sum_i n_i ln p_i, p = h / sum h, over the 80
cells (20 bins x 4 annuli). J is held to param_match/poisson's prior range
(likelihood.INTENSITY_PRIOR_MW_SR, 1 to 5000 mW/sr) by the same term b of the total (its docstring): far
aliases in clearer, high-ozone air that match the shapes but need a source of several W/sr lose
their mass. A total that no J in the range explains drops b (AT_BOUND, said in the message).

Atmosphere: marginalized over the 27 thesis atmospheres (uniform prior), not interpolated
between them: the data pin the template shape, not ozone, visibility and arena apart, and the
mixture carries that uncertainty into the interval, like param_match/poisson's canonical set.
Off the preset grid this is overconfident (docs/joint_tracker.md: coverage 0.59 on the
off-grid set); any Atmosphere list can be the prior (model.atmosphere_tables).

Prior and posterior. Uniform in (range at the window's end, velocity) over the canonical box
[100, 4500] m x [200, 1100] m/s (as param_match/poisson), i.e. density T v^2 in (ln T, ln v), the
coordinates of the quadrature (posterior.py): a coarse lattice scored by one GEMV, then
Newton-placed local lattices scored exactly where it does not resolve the posterior. Each
lattice point stands for its cell, uniform in ln T: the TTI posterior mean, standard error,
90 % equal-tailed interval and confidence P(|TTI - tti_s| <= 0.2 tti_s) (POSTERIOR_20PCT)
follow from that piecewise density exactly.
"""
from __future__ import annotations

import math
import time
from dataclasses import replace

import numpy as np
from scipy.special import xlogy

from tti_core.estimate import CONFIDENCE_FRACTION, INTERVAL_LEVEL, ConfidenceKind, Estimate, Status, invalid
from tti_core.estimators.likelihood import INTENSITY_PRIOR_MW_SR, P_FLOOR, PRESET_PRECISION, check_fit, window_counts

from .model import JointModel, default_model
from .posterior import Cells, posterior_cells, tti_summary

METHOD = "joint/poisson"


def summarize(model: JointModel, mode: str, counts: np.ndarray, cells: Cells, scored: int,
              intensity: bool = True) -> Estimate:
    """The Estimate of a scored posterior.

    tti_s, standard_error_s, interval, confidence: of the TTI posterior (atmosphere marginalized).
    range_m, velocity_mps: at the posterior's best cell (means would average the modes of
    atmospheres that share a TTI but not a range). intensity_mw_sr: N / sum h there (ML).
    atmosphere_index: the most probable atmosphere. fit_cost: the multinomial deviance
    2 sum n ln(n / N p) at the best-likelihood cell (about chi-square with cells - 4 dof when the
    model fits). AT_BOUND: the best cell lies within a cell of the prior box's edge, or the
    intensity prior was dropped (intensity False: no intensity in its range explains the total).
    """
    mean, sd, lower, upper, confidence = tti_summary(cells, INTERVAL_LEVEL, CONFIDENCE_FRACTION)
    top, best = int(np.argmax(cells.log_post)), int(np.argmax(cells.log_like))
    pick = np.array([top, best])
    h_top, h_best = model.templates(mode, cells.atm[pick], cells.x[pick], cells.y[pick])
    n = counts.sum()
    deviance = 2.0 * float(np.sum(xlogy(counts, counts / n) - counts * np.log(np.maximum(h_best / h_best.sum(),
                                                                                        P_FLOOR))))
    atm_mass = np.bincount(cells.atm, weights=cells.weights, minlength=model.tables.n_atmospheres)
    x, y, hx, hy = cells.x[top], cells.y[top], cells.hx[top], cells.hy[top]
    at_edge = (min(abs(x + y - b) for b in model.log_range_bounds) <= hx + hy
               or min(abs(y - b) for b in model.log_velocity_bounds) <= hy)
    return Estimate(
        method=METHOD, status=Status.AT_BOUND if at_edge or not intensity else Status.OK,
        message=(f"the total needs an intensity outside the prior {INTENSITY_PRIOR_MW_SR} mW/sr: matched on the "
                 "shapes alone" if not intensity else "posterior truncated by the edge of the prior box" if at_edge
                 else ""),
        tti_s=mean, range_m=math.exp(x + y), velocity_mps=math.exp(y), intensity_mw_sr=float(n / h_top.sum()),
        atmosphere_index=int(model.tables.labels[int(np.argmax(atm_mass))]), iterations=int(scored),
        standard_error_s=sd, interval_lower_s=lower, interval_upper_s=upper, interval_level=INTERVAL_LEVEL,
        confidence=confidence, confidence_kind=ConfidenceKind.POSTERIOR_20PCT, fit_cost=deviance)


def _window_frames(window, n_frames: int) -> np.ndarray | str:
    """The window stream as float frames, or why it cannot be used."""
    try:
        frames = np.asarray(window, dtype=float)
    except (TypeError, ValueError):
        return f"window counts are not numbers (got {type(window).__name__})"
    if frames.shape != (n_frames,):
        return f"window counts have shape {frames.shape}: expected ({n_frames},)"
    if not np.isfinite(frames).all():
        return "window counts contain NaN or infinite values"
    if (frames < 0).any():
        return "window counts contain negative counts"
    return frames


def stream_cells(rings, window, n_bins: int = 20, frames_per_bin: int = 10) -> tuple[str, np.ndarray, str]:
    """(mode, cell counts, fault message) of the usable streams; mode '' when neither is usable.

    Either stream may be None (missing). Both usable and consistent: mode 'joint', message ''.
    """
    ring_problem, window_problem = "missing", "missing"
    if rings is not None:
        z = window_counts(METHOD, rings, 3 * n_bins)
        ring_problem = z.message if isinstance(z, Estimate) else ""
    if window is not None:
        frames = _window_frames(window, n_bins * frames_per_bin)
        window_problem = frames if isinstance(frames, str) else ""
    if not ring_problem and not window_problem:
        z = z.reshape(n_bins, 3)
        w_bin = frames.reshape(n_bins, frames_per_bin).sum(axis=1)
        b = w_bin - z[:, 0]
        c = z[:, 1] - b
        if (b >= 0).all() and (c >= 0).all():
            return "joint", np.stack([z[:, 0], b, c, z[:, 2]], axis=1).ravel(), ""
        window_problem = ("window and ring sums are inconsistent (window below ring 1, or above rings 1 + 2): "
                          "not the same pixels or frames")
    if not ring_problem:
        return "rings", z.reshape(-1), f"window stream unusable ({window_problem}): rings alone"
    if not window_problem:
        return "window", frames.reshape(n_bins, frames_per_bin).sum(axis=1), \
            f"ring stream unusable ({ring_problem}): window alone"
    return "", np.zeros(0), f"ring stream: {ring_problem}; window stream: {window_problem}"


def estimate_joint(rings, window, model: JointModel | None = None) -> Estimate:
    """TTI (s from the end of the window) from the ring sums (n_bins, 3) and the window frames
    (n_bins * 10,) of the same frames; either may be None.

    Both usable: status OK or AT_BOUND. One unusable (None, bad, or the two inconsistent):
    STREAM_FAULT, with the estimate of the other stream alone in the value fields and the
    reason in the message. Neither: BAD_INPUT (or NO_SIGNAL when the data are all zero).
    """
    start = time.process_time()
    model = model or default_model()
    mode, counts, fault = stream_cells(rings, window, model.n_bins)
    if not mode:
        return invalid(METHOD, Status.BAD_INPUT, fault)
    if counts.sum() <= 0:
        return invalid(METHOD, Status.NO_SIGNAL, "no counts in the usable streams: nothing to estimate"
                       + (f" ({fault})" if fault else ""))
    cells, scored, intensity = posterior_cells(model, mode, counts)
    estimate = summarize(model, mode, counts, cells, scored, intensity)
    if fault:
        estimate = replace(estimate, status=Status.STREAM_FAULT, message=fault)
    return check_fit(estimate, counts, 4, PRESET_PRECISION).with_compute_time(time.process_time() - start)  # atm, T, v, J
