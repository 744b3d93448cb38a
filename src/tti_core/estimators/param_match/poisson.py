"""Poisson-optimal parameter matching ("param_match/poisson"; estimation-notes 3.1, docs/design.md 5.2).

Likelihood. The window's counts z_i are Poisson with means s h_i (s the intensity in mW/sr, h an
entry per mW/sr). Maximizing over s > 0 gives s = N / H (N = sum z, H = sum h) and leaves, up to
terms free of the entry, the multinomial log-likelihood L = sum_i z_i log p_i with p = h / H: one
GEMV over the set's log_p view. It uses the ring shapes only, as the thesis's cost does.
The intensity is held to its prior's range [s_lo, s_hi] = INTENSITY_PRIOR_MW_SR: profiled over
that range instead of s > 0, the log-likelihood is L + b with
  b = N (log x - x + 1),  x = s* H / N,  s* = clip(N / H, s_lo, s_hi),
which is 0 where an intensity inside the range explains the window's total and negative where the
entry is too dim (or too bright) to give N counts at any plausible intensity. This is what the
total count says about range and atmosphere: on the physics, a window from a mid-range source in
nominal air is matched almost as well by far entries in clearer air (ATM 5 at 250 m/s and 2000 m:
ATM 26, 18 and 9 near 4400 m held half the posterior), but those need a source several times
brighter. The range is the thesis's typical 5 to 500 mW/sr (3.2.2, 3.6.1), widened 5 times down
and 10 times up. A source outside it would be forced onto a wrong, brighter or dimmer, entry:
when the best L + b falls more than PRIOR_CONFLICT below the best L (the data reject every
intensity in the range), b is dropped and the window is matched on its ring shapes alone; the
estimate is then flagged AT_BOUND, as is one whose best point's intensity N / H lies outside.

Prior. Uniform over the grid's box: the 27 atmospheres equally likely, range at the window's end
uniform on [100, 4500] m and closing velocity uniform on [200, 1100] m/s, independent; the
intensity, independent of them, within INTENSITY_PRIOR_MW_SR (profiled, as above).

Posterior and refinement. The posterior over (atmosphere, range, velocity) is integrated by the
midpoint rule. Where the grid resolves it (its TTI standard deviation spans at least RESOLVE grid
cells) the nodes themselves are the quadrature. Otherwise the likelihood is evaluated exactly on a
finer grid, `u` points per grid step in range and velocity, inside the box of entries that carry
mass, with templates interpolated between entries: log p is bilinear in (velocity, range) and then
renormalized, i.e. log h is interpolated (exact for h ~ e^{-k r} at fixed velocity, smooth
otherwise). This removes the grid quantization of the estimate and of its interval. Each
quadrature point stands for its cell: in TTI a uniform of half-width delta_t / (2u), delta_t the
TTI span of a grid cell at the best entry (same variance as the cell's image).

Reported: tti_s = the posterior mean of TTI (atmosphere marginalized), with a 90 % equal-tailed
interval and the standard error of that posterior; range_m and velocity_mps at the best
quadrature point (posterior means of range and velocity would average modes of different
atmospheres, which share a TTI but not a range: the ring shapes pin TTI far better); confidence
P(|TTI - tti_s| <= 0.2 tti_s | z) (ConfidenceKind.POSTERIOR_20PCT); atmosphere_index = the most
probable atmosphere; intensity = N / H at the best quadrature point; fit_cost = the
multinomial deviance 2 sum z log(z / N p) there (about chi-square with 59 dof when the model
fits); AT_BOUND when the best entry lies on the edge of the range or velocity grid (the clipping
of thesis 3.6.2), since the posterior is then truncated by the grid, or when the intensity is.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
from scipy.special import xlogy

from tti_core.estimate import CONFIDENCE_FRACTION, INTERVAL_LEVEL, ConfidenceKind, Estimate, Status
from tti_core.estimators.likelihood import INTENSITY_PRIOR_MW_SR, PRESET_PRECISION, PRIOR_CONFLICT, check_fit, \
    intensity_term
from tti_core.estimators.param_match.canonical_set import CanonicalSet
from tti_core.estimators.param_match.window import prepare

METHOD = "param_match/poisson"
MASS_CUT = 20.0  # entries below max log-likelihood - MASS_CUT carry < 2e-9 of the mode's mass
RESOLVE = 1.5  # quadrature step at most (posterior TTI sd) / RESOLVE
MAX_UPSAMPLE = 16  # at most 16 quadrature steps per grid step
POINT_BUDGET = 2000  # at most this many refined quadrature points a window
PCA_RANK = 16  # rank of the projection that bounds L to skip entries without mass
UPCAST_ROWS = 4096  # rows of log_p upcast to float64 at a time on a flat likelihood (2 MB: in cache)
FLOAT32_EXACT_COUNTS = 2.0**24  # counts below this are exact in float32 (the batch's GEMM screening)
#: Relative error bound of a float32 dot product of 60 terms of one sign, gamma_60 = 60 u / (1 - 60 u)
#: (Higham, Accuracy and Stability of Numerical Algorithms, eq. 3.5, any summation order), doubled.
GEMM_ERROR = 2.0 * 60 * 2.0**-24 / (1.0 - 60 * 2.0**-24)  # 7.2e-6


@dataclass(frozen=True)
class Quadrature:
    """Posterior quadrature points: log-likelihood L + b, TTI, range, velocity, atmosphere position."""

    log_like: np.ndarray
    tti_s: np.ndarray
    range_m: np.ndarray
    velocity_mps: np.ndarray
    atmosphere: np.ndarray
    log_total_per_mw_sr: np.ndarray
    log_p_best: np.ndarray  # the template shape at the best point (for the deviance)
    best_entry: int  # the entry of highest likelihood L + b
    half_width_s: float  # TTI half-width of the cell each point stands for
    refined: int  # points evaluated between the grid's entries (0: the entries themselves are the points)
    with_intensity: bool  # b is in log_like (False: the window's total overruled the intensity prior)


def estimate_poisson(z, cset: CanonicalSet | None = None) -> Estimate:
    """Posterior-mean TTI with interval and confidence from the multinomial likelihood."""
    start = time.process_time()
    prepared = prepare(METHOD, z, cset)
    if isinstance(prepared, Estimate):
        return prepared
    counts, cset = prepared
    return _summary(cset, counts, posterior_quadrature(cset, counts), start)


def estimate_poisson_batch(windows, cset: CanonicalSet | None = None) -> list[Estimate]:
    """estimate_poisson of each window, the screening of all of them done as one float32 GEMM.

    For an evaluation campaign's repetitions of a case: one pass over the set's log_p view for
    all windows (matrix-matrix) instead of one per window. The exact scores of the entries with
    mass are float64 as in estimate_poisson, so the estimates agree with it to rounding (a flat
    likelihood's every-entry scores come from one float64 GEMM instead of a GEMV per window).
    compute_time_s is each window's share of the batch's screening plus its own work.
    """
    start = time.process_time()
    prepared = [prepare(METHOD, z, cset) for z in windows]
    valid = [i for i, p in enumerate(prepared) if not isinstance(p, Estimate)]
    if not valid:
        return prepared
    cset = prepared[valid[0]][1]
    counts = np.stack([prepared[i][0] for i in valid])
    exact32 = counts.max(axis=1) < FLOAT32_EXACT_COUNTS  # float32 holds these counts exactly
    screens = counts.astype(np.float32) @ cset.log_p.T  # (windows, entries): each window's row contiguous
    bounds = [_gemm_bounds(screens[k]) if exact32[k] else _pca_bounds(cset, c) for k, c in enumerate(counts)]
    del screens
    flat = [k for k, b in enumerate(bounds) if _candidates(b, b.level).size > cset.n_entries // 4]
    every = dict(zip(flat, _every_shape_score(cset, counts[flat].T).T)) if flat else {}
    shared_s = (time.process_time() - start) / len(valid)
    out = list(prepared)
    for k, i in enumerate(valid):
        begun = time.process_time() - shared_s
        quad = posterior_quadrature(cset, counts[k], bounds=bounds[k], every=every.get(k))
        out[i] = _summary(cset, counts[k], quad, begun)
    return out


def posterior_quadrature(cset: CanonicalSet, counts: np.ndarray, intensity_prior: bool = True,
                         bounds: ScreenBounds | None = None, every: np.ndarray | None = None) -> Quadrature:
    """The log-likelihood at the posterior's quadrature points: the entries with mass, or a finer grid.

    The finer grid has upsample points per grid step, lowered until it fits in POINT_BUDGET;
    when it comes down to one, the entries themselves are the points. intensity_prior=False
    leaves out b (the ring shapes alone, as before the intensity prior; for studies). bounds
    (default: the PCA bounds) bound every entry's L; every, if given, is L of every entry.
    """
    bounds = bounds or _pca_bounds(cset, counts)
    keep, scores, best_shape = _entries_with_mass(cset, counts, intensity_prior, bounds, every)
    with_intensity = intensity_prior and best_shape - float(scores.max()) <= PRIOR_CONFLICT
    if intensity_prior and not with_intensity:  # the total needs an intensity outside the prior: data overrule it
        keep, scores, _ = _entries_with_mass(cset, counts, False, bounds, every)
    best = int(keep[np.argmax(scores)])
    boxes = _windows(cset, keep)
    sizes = [(vs.stop - vs.start, rs.stop - rs.start) for _, vs, rs in boxes]
    upsample = _upsample_factor(cset, scores, keep, best)
    while upsample > 1 and _points(sizes, upsample) > POINT_BUDGET:
        upsample -= 1
    half_width = _half_cell_s(cset, best) / upsample
    if upsample == 1:
        return _grid(cset, scores, keep, best, half_width, with_intensity)
    return _refined(cset, counts, boxes, upsample, best, half_width, with_intensity)


@dataclass(frozen=True)
class ScreenBounds:
    """Upper bounds on L_k - offset for every entry (float32), a lower bound `level` on
    max L - offset - MASS_CUT, and the largest |value| of the bound arithmetic (its rounding)."""

    upper: np.ndarray
    level: float
    offset: float
    largest: float


def _pca_bounds(cset: CanonicalSet, counts: np.ndarray) -> ScreenBounds:
    """Bounds on L_k = z . log p_k through a rank-PCA_RANK projection of the log_p rows.

    log p_k = c + U a_k + r_k with r_k orthogonal to U: |L_k - z.c - (U^T z).a_k| <= |z - U U^T z| |r_k|
    (Cauchy-Schwarz), plus float32 rounding (a per-entry slope times |U^T z|).
    """
    center, basis, coeffs, slack_per_count = cset.memo(("poisson_pca", PCA_RANK), lambda: _projection(cset))
    q = basis.T @ counts
    approx = coeffs @ q.astype(np.float32)  # L_k - z.c, approximately
    scale = np.float32(max(np.linalg.norm(counts - basis @ q), np.linalg.norm(q)))
    top = int(np.argmax(approx))
    upper = np.multiply(slack_per_count, scale)
    upper += approx
    level = float(approx[top]) - float(slack_per_count[top] * scale) - MASS_CUT  # <= max L - MASS_CUT - z.c
    return ScreenBounds(upper, level, float(center @ counts), max(float(approx[top]), -float(approx.min())))


def _gemm_bounds(screen: np.ndarray) -> ScreenBounds:
    """Bounds on L_k from its float32 GEMM value S_k: every term of L is <= 0, so S_k <= 0 and
    |S_k - L_k| <= GEMM_ERROR |L_k|, i.e. S_k (1 + e) <= L_k <= S_k (1 - e) (to first order in e)."""
    upper = screen * np.float32(1.0 - GEMM_ERROR)
    level = float(screen.max()) * (1.0 + GEMM_ERROR) - MASS_CUT
    return ScreenBounds(upper, level, 0.0, abs(level))  # upper's own rounding is relative: ~|level| near it


def _candidates(bounds: ScreenBounds, level: float) -> np.ndarray:
    """Entries whose upper bound reaches level, less a margin for the float32 bound arithmetic."""
    floor = level - 1.0 - 1e-5 * (abs(level) + bounds.largest)
    return np.flatnonzero(bounds.upper >= floor)


def _entries_with_mass(cset: CanonicalSet, counts, with_intensity: bool, bounds: ScreenBounds | None = None,
                       every: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, float]:
    """Entries with L + b >= max (L + b) - MASS_CUT, their exact L + b, and max L; no GEMV over the set.

    Without the intensity term (b = 0), the entries with L >= max L - MASS_CUT and their L.
    b_k <= 0, so an entry with L_k + b_k at or above a level has L_k there too: the entries whose
    upper bound on L reaches the level are scored exactly, the level starting at the bounds'
    lower bound of max L minus MASS_CUT and lowered to the cut of max (L + b) if the intensity
    term pushed that below it. The result is that of scoring every entry. bounds defaults to the
    PCA bounds; every, if given, is the exact L of every entry (for a flat likelihood).
    """
    bounds = bounds or _pca_bounds(cset, counts)
    level = bounds.level
    n = float(counts.sum())
    while True:
        candidates = _candidates(bounds, level)
        if candidates.size > cset.n_entries // 4:  # a flat likelihood: every entry, without a gather
            candidates = np.arange(cset.n_entries)
            shape_scores = _every_shape_score(cset, counts) if every is None else every
        else:
            shape_scores = cset.log_p[candidates] @ counts
        scores = shape_scores + intensity_term(n, _log_totals(cset)[candidates]) if with_intensity \
            else shape_scores
        cut = float(scores.max()) - MASS_CUT
        if cut - bounds.offset >= level or candidates.size == cset.n_entries:
            break
        level = cut - bounds.offset
    mass = scores >= cut
    return candidates[mass], scores[mass], float(shape_scores.max())


def _every_shape_score(cset: CanonicalSet, counts: np.ndarray) -> np.ndarray:
    """log_p @ counts in float64 for every entry (counts (60,) or (60, m)), UPCAST_ROWS rows at a time.

    The same numbers as upcasting the whole float32 view at once, 2.5 to 3 times faster: the
    copy stays in cache instead of writing 85 MB.
    """
    out = np.empty((cset.n_entries,) + counts.shape[1:])
    for start in range(0, cset.n_entries, UPCAST_ROWS):
        rows = slice(start, start + UPCAST_ROWS)
        np.dot(cset.log_p[rows].astype(np.float64), counts, out=out[rows])
    return out


def _log_totals(cset: CanonicalSet) -> np.ndarray:
    """log sum h of every entry (per mW/sr), kept with the set."""
    return cset.memo("log_total", lambda: np.log(cset.total_per_mw_sr))


def _projection(cset: CanonicalSet):
    """Centre and basis of the log_p rows, float32 coefficients, and per-entry bound slopes.

    A slope is |r_k| + (PCA_RANK + 2) eps |a_k|: the residual norm plus float32 rounding of the
    coefficients and of their product with U^T z; the slack of entry k is its slope times
    max(|z - U U^T z|, |U^T z|).
    """
    center = cset.log_p.mean(axis=0, dtype=np.float64)
    chunks = np.array_split(np.arange(cset.n_entries), 16)
    scatter = sum((cset.log_p[c] - center).T @ (cset.log_p[c] - center) for c in chunks)
    basis = np.linalg.eigh(scatter)[1][:, ::-1][:, :PCA_RANK]
    coeffs = np.empty((cset.n_entries, PCA_RANK), dtype=np.float32)
    slope = np.empty(cset.n_entries, dtype=np.float32)
    eps = np.finfo(np.float32).eps
    for c in chunks:
        centred = cset.log_p[c] - center
        a = centred @ basis
        coeffs[c] = a
        residual = np.linalg.norm(centred - a @ basis.T, axis=1)
        slope[c] = (residual + (PCA_RANK + 2) * eps * np.linalg.norm(a, axis=1)) * (1 + 1e-5)
    return center, basis, coeffs, slope


def _half_cell_s(cset: CanonicalSet, entry: int) -> float:
    """Half the TTI span of one grid cell at entry: sqrt(3) times its TTI standard deviation."""
    _, v, r = cset.grid_index(entry)
    step_r, step_v = np.diff(cset.ranges_m[:2]).item(), np.diff(cset.velocities_mps[:2]).item()
    velocity, range_m = cset.velocities_mps[v], cset.ranges_m[r]
    return 0.5 * math.hypot(step_r / velocity, range_m * step_v / velocity**2)


def _upsample_factor(cset: CanonicalSet, scores, keep, best) -> int:
    """Quadrature steps per grid step so that a step is at most the posterior sd / RESOLVE."""
    weights = np.exp(scores - scores.max())
    tti = cset.tti_s[keep]
    mean = np.average(tti, weights=weights)
    sd = math.sqrt(max(np.average((tti - mean) ** 2, weights=weights), 0.0))
    wanted = math.ceil(RESOLVE * 2.0 * _half_cell_s(cset, best) / max(sd, 1e-12))
    return int(min(max(wanted, 1), MAX_UPSAMPLE))


def _grid(cset: CanonicalSet, scores, keep, best: int, half_width: float, with_intensity: bool) -> Quadrature:
    """The grid nodes themselves as quadrature points."""
    a, v, r = cset.grid_index(keep)
    return Quadrature(scores, cset.tti_s[keep], cset.ranges_m[r], cset.velocities_mps[v], a,
                      _log_totals(cset)[keep], cset.log_p[best].astype(np.float64), best, half_width, 0,
                      with_intensity)


def _windows(cset: CanonicalSet, keep) -> list[tuple[int, slice, slice]]:
    """Per atmosphere with mass: the box of its entries that carry mass, padded by one entry."""
    a, v, r = cset.grid_index(keep)
    boxes = []
    for atm in np.unique(a):
        mine = a == atm
        vs = slice(max(v[mine].min() - 1, 0), min(v[mine].max() + 2, cset.grid_shape[1]))
        rs = slice(max(r[mine].min() - 1, 0), min(r[mine].max() + 2, cset.grid_shape[2]))
        boxes.append((int(atm), vs, rs))
    return boxes


def _points(box_sizes, upsample: int) -> int:
    return sum(((nv - 1) * upsample + 1) * ((nr - 1) * upsample + 1) for nv, nr in box_sizes)


def _hat_matrix(n: int, upsample: int) -> np.ndarray:
    """Linear interpolation from n nodes to (n - 1) * upsample + 1 evenly spaced points."""
    x = np.arange((n - 1) * upsample + 1) / upsample
    return np.maximum(0.0, 1.0 - np.abs(x[:, None] - np.arange(n)[None, :]))


def _refined(cset: CanonicalSet, counts, boxes, upsample: int, best: int, half_width: float,
             with_intensity: bool) -> Quadrature:
    """Exact likelihood on an upsampled grid of interpolated templates inside the mass boxes.

    With g the interpolated log p (log h interpolated, up to its normalization) and
    c = log sum exp g, the likelihood is z . g - N c + B: only the best point's row is normalized.
    The shapes are floored at P_FLOOR, so g >= log P_FLOOR and exp(g) needs no shift.
    """
    grid = cset.log_p.reshape(cset.grid_shape + (cset.n_elements,))
    totals = cset.total_per_mw_sr.reshape(cset.grid_shape)
    ones = np.ones(cset.n_elements)
    n = float(counts.sum())
    parts = []
    for atm, vs, rs in boxes:
        wv, wr = _hat_matrix(vs.stop - vs.start, upsample), _hat_matrix(rs.stop - rs.start, upsample)
        g = np.matmul(wr, grid[atm, vs, rs])  # (velocities, ranges', elements)
        g = np.tensordot(wv, g, axes=(1, 0)).reshape(-1, cset.n_elements)
        norm = np.log(np.exp(g) @ ones)
        range_m, velocity = np.meshgrid(wr @ cset.ranges_m[rs], wv @ cset.velocities_mps[vs])
        log_h_total = (wv @ np.log(totals[atm, vs, rs]) @ wr.T).ravel() + norm
        log_like = g @ counts - n * norm + (intensity_term(n, log_h_total) if with_intensity else 0.0)
        parts.append((g, log_like, range_m.ravel(), velocity.ravel(), log_h_total, np.full(range_m.size, atm)))
    g, log_like, range_m, velocity, log_h_total, atmosphere = (np.concatenate(p) for p in zip(*parts))
    top = int(np.argmax(log_like))
    log_p_top = g[top] - np.log(np.exp(g[top]).sum())
    return Quadrature(log_like, range_m / velocity, range_m, velocity, atmosphere, log_h_total, log_p_top, best,
                      half_width, log_like.size, with_intensity)


def _smoothed_cdf(x, tti_sorted, weights_sorted, half_width: float):
    """CDF at x of the mixture of uniforms tti_k +- half_width with weights w_k (sum 1)."""
    cum_w = np.concatenate(([0.0], np.cumsum(weights_sorted)))
    cum_wt = np.concatenate(([0.0], np.cumsum(weights_sorted * tti_sorted)))

    def ramp_integral(y):  # sum_k w_k max(0, y - t_k)
        i = np.searchsorted(tti_sorted, y, side="right")
        return cum_w[i] * y - cum_wt[i]

    return (ramp_integral(x + half_width) - ramp_integral(x - half_width)) / (2.0 * half_width)


def _summary(cset: CanonicalSet, counts, quad: Quadrature, start: float) -> Estimate:
    """Posterior moments, interval and confidence from the quadrature; ML intensity and deviance."""
    weights = np.exp(quad.log_like - quad.log_like.max())
    weights /= weights.sum()
    order = np.argsort(quad.tti_s)
    tti, w = quad.tti_s[order], weights[order]
    mean, half_width = float(w @ tti), quad.half_width_s
    variance = float(w @ (tti - mean) ** 2) + half_width**2 / 3.0  # + each cell's own spread
    knots = np.sort(np.concatenate((tti - half_width, tti + half_width)))
    cdf = _smoothed_cdf(knots, tti, w, half_width)  # exact: the CDF is linear between knots
    tail = (1.0 - INTERVAL_LEVEL) / 2.0
    lower, upper = np.interp([tail, 1.0 - tail], cdf, knots)
    band = _smoothed_cdf(np.array([(1 - CONFIDENCE_FRACTION) * mean, (1 + CONFIDENCE_FRACTION) * mean]),
                         tti, w, half_width)
    atm_mass = np.bincount(quad.atmosphere, weights=weights, minlength=cset.grid_shape[0])
    top = int(np.argmax(quad.log_like))
    n = counts.sum()
    deviance = 2.0 * float(np.sum(xlogy(counts, counts / n) - counts * quad.log_p_best))
    _, v, r = cset.grid_index(quad.best_entry)
    intensity = float(n * math.exp(-quad.log_total_per_mw_sr[top]))  # N / H: the ML intensity of the best point
    bounds = [message for message, hit in (
        ("posterior truncated by the edge of the range or velocity grid",
         r in (0, cset.grid_shape[2] - 1) or v in (0, cset.grid_shape[1] - 1)),
        (f"source intensity {intensity:.3g} mW/sr outside the prior's {INTENSITY_PRIOR_MW_SR[0]:g} to "
         f"{INTENSITY_PRIOR_MW_SR[1]:g}" + ("" if quad.with_intensity else ": matched on the ring shapes alone"),
         not (quad.with_intensity and INTENSITY_PRIOR_MW_SR[0] <= intensity <= INTENSITY_PRIOR_MW_SR[1])),
    ) if hit]
    return check_fit(Estimate(  # 4 fitted: atmosphere, range, velocity, and the intensity (the multinomial's total)
        method=METHOD,
        status=Status.AT_BOUND if bounds else Status.OK,
        message="; ".join(bounds),
        tti_s=mean,
        range_m=float(quad.range_m[top]),
        velocity_mps=float(quad.velocity_mps[top]),
        intensity_mw_sr=intensity,
        atmosphere_index=int(cset.atmospheres[int(np.argmax(atm_mass))]),
        iterations=cset.n_entries + quad.refined,  # every entry is bounded or scored, then the finer points
        standard_error_s=math.sqrt(variance),
        interval_lower_s=float(lower),
        interval_upper_s=float(upper),
        interval_level=INTERVAL_LEVEL,
        confidence=float(np.clip(band[1] - band[0], 0.0, 1.0)),
        confidence_kind=ConfidenceKind.POSTERIOR_20PCT,
        fit_cost=deviance,
        compute_time_s=time.process_time() - start,
    ), counts, n_fitted=4, precision=PRESET_PRECISION)
