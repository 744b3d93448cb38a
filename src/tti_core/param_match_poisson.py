"""Poisson-optimal parameter matching ("param_match/poisson"; estimation-notes 3.1, DESIGN 5.2).

Likelihood. The window's counts z_i are Poisson with means s h_i (s the intensity in mW/sr, h an
entry per mW/sr). Maximizing over s gives s = N / sum h (N = sum z) and leaves, up to terms free
of the entry, the multinomial log-likelihood L = sum_i z_i log p_i with p = h / sum h: one GEMV
over the set's log_p view. A scale prior 1/s marginalizes s to Gamma(N) / prod z_i! * prod p_i^z_i:
the same shape, so L is both the profile and the marginal log-likelihood.

Prior. Uniform over the grid's box: the 27 atmospheres equally likely, range at the window's end
uniform on [100, 4500] m and closing velocity uniform on [200, 1100] m/s, independent.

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
probable atmosphere; intensity = the ML N / sum h at the best quadrature point; fit_cost = the
multinomial deviance 2 sum z log(z / N p) there (about chi-square with 59 dof when the model
fits); AT_BOUND when the best entry lies on the edge of the range or velocity grid (the clipping
of thesis 3.6.2), since the posterior is then truncated by the grid.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
from scipy.special import xlogy

from tti_core.canonical_set import CanonicalSet
from tti_core.estimate import ConfidenceKind, Status, TtiEstimate
from tti_core.param_match_window import prepare

METHOD = "param_match/poisson"
INTERVAL_LEVEL = 0.90
CONFIDENCE_FRACTION = 0.2  # thesis 5.2.3 rule of thumb: error under 20 % of TTI
MASS_CUT = 20.0  # entries below max log-likelihood - MASS_CUT carry < 2e-9 of the mode's mass
RESOLVE = 1.5  # quadrature step at most (posterior TTI sd) / RESOLVE
MAX_UPSAMPLE = 16  # at most 16 quadrature steps per grid step
POINT_BUDGET = 2000  # at most this many refined quadrature points a window
PCA_RANK = 16  # rank of the projection that bounds L to skip entries without mass


@dataclass(frozen=True)
class Quadrature:
    """Posterior quadrature points: log-likelihood, TTI, range, velocity, atmosphere position."""

    log_like: np.ndarray
    tti_s: np.ndarray
    range_m: np.ndarray
    velocity_mps: np.ndarray
    atmosphere: np.ndarray
    log_total_per_mw_sr: np.ndarray
    log_p_best: np.ndarray  # the template shape at the best point (for the deviance)


def estimate_poisson(z, cset: CanonicalSet | None = None) -> TtiEstimate:
    """Posterior-mean TTI with interval and confidence from the multinomial likelihood."""
    start = time.perf_counter()
    prepared = prepare(METHOD, z, cset)
    if isinstance(prepared, TtiEstimate):
        return prepared
    counts, cset = prepared
    keep, scores = _entries_with_mass(cset, counts)
    best = int(keep[np.argmax(scores)])
    upsample = _upsample_factor(cset, scores, keep, best)
    quad = _refined(cset, counts, keep, upsample) if upsample > 1 else _grid(cset, scores, keep, best)
    scored = cset.n_entries + (quad.tti_s.size if upsample > 1 else 0)
    return _summary(cset, counts, quad, best, _half_cell_s(cset, best) / upsample, scored, start)


def _entries_with_mass(cset: CanonicalSet, counts) -> tuple[np.ndarray, np.ndarray]:
    """Entries with L >= max L - MASS_CUT and their exact L, without a GEMV over the whole set.

    L_k = z . log p_k is bounded through a rank-PCA_RANK projection of the log_p rows,
    log p_k = c + B a_k + r_k with r_k orthogonal to B: |L_k - z.c - (B^T z).a_k| <= |z - B B^T z| |r_k|
    (Cauchy-Schwarz), plus float32 rounding (a per-entry slope times |B^T z|, and a relative
    margin on the bound arithmetic). Only entries whose upper bound reaches a lower bound of
    max L minus MASS_CUT are scored exactly: the result is that of scoring every entry.
    """
    center, basis, coeffs, slack_per_count = cset.memo(("poisson_pca", PCA_RANK), lambda: _projection(cset))
    q = basis.T @ counts
    approx = coeffs @ q.astype(np.float32)  # L_k - z.c, approximately
    slack = slack_per_count * np.float32(max(np.linalg.norm(counts - basis @ q), np.linalg.norm(q)))
    top = int(np.argmax(approx))
    floor = float(approx[top]) - float(slack[top]) - MASS_CUT
    floor -= 1.0 + 1e-5 * (abs(floor) + float(np.abs(approx).max()))  # float32 arithmetic of the bounds
    candidates = np.flatnonzero(approx + slack >= floor)
    if candidates.size > cset.n_entries // 4:  # a flat likelihood: one GEMV is cheaper than a gather
        candidates = np.arange(cset.n_entries)
    scores = cset.log_p[candidates] @ counts
    mass = scores >= scores.max() - MASS_CUT
    return candidates[mass], scores[mass]


def _projection(cset: CanonicalSet):
    """Centre and basis of the log_p rows, float32 coefficients, and per-entry bound slopes.

    A slope is |r_k| + (PCA_RANK + 2) eps |a_k|: the residual norm plus float32 rounding of the
    coefficients and of their product with B^T z; the slack of entry k is its slope times
    max(|z - B B^T z|, |B^T z|).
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


def _grid(cset: CanonicalSet, scores, keep, best) -> Quadrature:
    """The grid nodes themselves as quadrature points."""
    a, v, r = cset.grid_index(keep)
    return Quadrature(scores, cset.tti_s[keep], cset.ranges_m[r], cset.velocities_mps[v], a,
                      np.log(cset.total_per_mw_sr[keep]), cset.log_p[best].astype(np.float64))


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


def _refined(cset: CanonicalSet, counts, keep, upsample: int) -> Quadrature:
    """Exact likelihood on an upsampled grid of interpolated templates inside the mass boxes."""
    boxes = _windows(cset, keep)
    sizes = [(vs.stop - vs.start, rs.stop - rs.start) for _, vs, rs in boxes]
    while upsample > 1 and _points(sizes, upsample) > POINT_BUDGET:
        upsample -= 1
    grid = cset.log_p.reshape(cset.grid_shape + (cset.n_elements,))
    log_total = np.log(cset.total_per_mw_sr).reshape(cset.grid_shape)
    parts = []
    for atm, vs, rs in boxes:
        wv, wr = _hat_matrix(vs.stop - vs.start, upsample), _hat_matrix(rs.stop - rs.start, upsample)
        log_p = np.matmul(wr, grid[atm, vs, rs])  # (velocities, ranges', elements)
        log_p = np.tensordot(wv, log_p, axes=(1, 0)).reshape(-1, cset.n_elements)
        top = log_p.max(axis=1, keepdims=True)
        norm = top + np.log(np.exp(log_p - top).sum(axis=1, keepdims=True))  # renormalize: log h interpolated
        log_p -= norm
        range_m, velocity = np.meshgrid(wr @ cset.ranges_m[rs], wv @ cset.velocities_mps[vs])
        log_h_total = (wv @ log_total[atm, vs, rs] @ wr.T).ravel() + norm[:, 0]
        parts.append((log_p, range_m.ravel(), velocity.ravel(), log_h_total, np.full(range_m.size, atm)))
    log_p_all = np.concatenate([p[0] for p in parts])
    log_like = log_p_all @ counts
    range_m, velocity = np.concatenate([p[1] for p in parts]), np.concatenate([p[2] for p in parts])
    return Quadrature(log_like, range_m / velocity, range_m, velocity, np.concatenate([p[4] for p in parts]),
                      np.concatenate([p[3] for p in parts]), log_p_all[np.argmax(log_like)])


def _smoothed_cdf(x, tti_sorted, weights_sorted, half_width: float):
    """CDF at x of the mixture of uniforms tti_k +- half_width with weights w_k (sum 1)."""
    cum_w = np.concatenate(([0.0], np.cumsum(weights_sorted)))
    cum_wt = np.concatenate(([0.0], np.cumsum(weights_sorted * tti_sorted)))

    def ramp_integral(y):  # sum_k w_k max(0, y - t_k)
        i = np.searchsorted(tti_sorted, y, side="right")
        return cum_w[i] * y - cum_wt[i]

    return (ramp_integral(x + half_width) - ramp_integral(x - half_width)) / (2.0 * half_width)


def _summary(cset: CanonicalSet, counts, quad: Quadrature, best: int, half_width: float, scored: int,
             start: float) -> TtiEstimate:
    """Posterior moments, interval and confidence from the quadrature; ML intensity and deviance."""
    weights = np.exp(quad.log_like - quad.log_like.max())
    weights /= weights.sum()
    order = np.argsort(quad.tti_s)
    tti, w = quad.tti_s[order], weights[order]
    mean = float(w @ tti)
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
    _, v, r = cset.grid_index(best)
    at_edge = r in (0, cset.grid_shape[2] - 1) or v in (0, cset.grid_shape[1] - 1)
    return TtiEstimate(
        method=METHOD,
        status=Status.AT_BOUND if at_edge else Status.OK,
        message="posterior truncated by the edge of the range or velocity grid" if at_edge else "",
        tti_s=mean,
        range_m=float(quad.range_m[top]),
        velocity_mps=float(quad.velocity_mps[top]),
        intensity_mw_sr=float(n * math.exp(-quad.log_total_per_mw_sr[top])),
        atmosphere_index=int(cset.atmospheres[int(np.argmax(atm_mass))]),
        iterations=int(scored),
        standard_error_s=math.sqrt(variance),
        interval_lower_s=float(lower),
        interval_upper_s=float(upper),
        interval_level=INTERVAL_LEVEL,
        confidence=float(np.clip(band[1] - band[0], 0.0, 1.0)),
        confidence_kind=ConfidenceKind.POSTERIOR_20PCT,
        fit_cost=deviance,
        compute_time_s=time.perf_counter() - start,
    )
