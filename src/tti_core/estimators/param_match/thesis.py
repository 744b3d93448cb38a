"""The thesis's parameter-matching estimator (chapter 3): normalized dot product, two searches.

Cost (eqs. 3.6 to 3.8): with every canonical entry h normalized to unit length, minimizing the
angle omega = acos(h.z / |h||z|) between the window z and h is maximizing h.z, which is also
minimizing the squared error to the ray s h, s > 0 (eqs. 3.3 to 3.5).

- "param_match/thesis_exhaustive": the sequential search of 3.4 as one GEMV over the set.
- "param_match/thesis": the coarse-to-fine search (3.4.1) with its abort rule (3.4.2), the
  thesis's final form. Our reading of how the sweeps nest:
  * the atmosphere axis is searched in the order ozone, visibility, arena (arena fastest), not
    in table 3.1's numbering (ozone fastest). 3.4.1 rests on adjacent entries being similar;
    ozone sets the absorption (0.27 / 1.09 / 2.71 per km in our physics), so in the table's
    order every third atmosphere would be a low-ozone one and the fine boxes could not reach the
    range and velocity at which a nominal- or high-ozone truth sits. In this order adjacent
    atmospheres differ in arena or visibility, which change the ring shapes only a little;
  * coarse pass over every n-th atmosphere (in that order), velocity and range (positions 0, n,
    2n, ...); atmospheres outermost and all visited (a categorical axis, not a sweep with a
    minimum), velocity sweeps inside them, range sweeps innermost, both in increasing order;
  * a range sweep aborts after `abort_after` successive increases of omega (the entry that
    makes the last increase is scored, the rest of the sweep is not); a velocity sweep aborts
    likewise on the minima of its range sweeps (the V-shaped cross-sections of figure 3.7);
  * the m best coarse entries scored are kept; around each, a fine search scores every entry
    within n entries in all three dimensions (the "within n entries" of 3.4.1; with n = 3 and
    m = 5 a search scores under 5 % of the set, as 3.4.1 states). The abort rule is not applied
    inside these 7 x 7 x 7 boxes: it would save little there.
  The coarse pass is computed as one GEMV over the coarse sub-table and the abort rule is then
  applied to the scores in sweep order, which returns what the sequential search returns;
  `iterations` counts the entries that search scores.
"""
from __future__ import annotations

import time

import numpy as np

from tti_core.estimate import ConfidenceKind, Estimate, Status
from tti_core.estimators.param_match.canonical_set import CanonicalSet
from tti_core.estimators.param_match.window import prepare

METHOD = "param_match/thesis"
METHOD_EXHAUSTIVE = "param_match/thesis_exhaustive"
STRIDE = 3  # n of 3.4.1
KEEP = 5  # m of 3.4.1
ABORT_AFTER = 5  # successive increases that abort a sweep (3.4.2)
FLOAT32_SLACK = 1e-5  # entries within this (times |z|) of the float32 best are rescored in float64


def estimate_exhaustive(z, cset: CanonicalSet | None = None) -> Estimate:
    """Best entry of the whole set by eq. 3.8 (the sequential search of 3.4)."""
    start = time.process_time()
    prepared = prepare(METHOD_EXHAUSTIVE, z, cset)
    if isinstance(prepared, Estimate):
        return prepared
    counts, cset = prepared
    scores = cset.unit @ counts.astype(np.float32)  # eq. 3.8 for every entry
    near = np.flatnonzero(scores >= scores.max() - FLOAT32_SLACK * np.linalg.norm(counts))
    best, score = _best_of(cset, near, counts)
    return _estimate(METHOD_EXHAUSTIVE, cset, counts, best, score, cset.n_entries, start)


def estimate_coarse_to_fine(z, cset: CanonicalSet | None = None, stride: int = STRIDE, keep: int = KEEP,
                            abort_after: int = ABORT_AFTER) -> Estimate:
    """Best entry found by the coarse-to-fine search with abort conditions (3.4.1, 3.4.2)."""
    start = time.process_time()
    prepared = prepare(METHOD, z, cset)
    if isinstance(prepared, Estimate):
        return prepared
    counts, cset = prepared
    order = search_order(cset.atmospheres)
    coarse = cset.memo(("thesis_coarse", stride), lambda: _coarse_table(cset, order, stride))
    scores = coarse @ counts.astype(np.float32)  # eq. 3.8 on the coarse grid: (atm, velocity, range)
    visited = _sweep_visits(-scores, abort_after)
    candidates = np.flatnonzero(visited)
    kept = candidates[np.argsort(-scores.reshape(-1)[candidates], kind="stable")[:keep]]
    fine = _boxes_around(np.stack(np.unravel_index(kept, scores.shape), axis=1) * stride, stride,
                         cset.grid_shape, order)
    best, score = _best_of(cset, fine, counts)
    visited_cells = np.stack(np.nonzero(visited)) * stride
    visited_flat = np.ravel_multi_index((order[visited_cells[0]], *visited_cells[1:]), cset.grid_shape)
    return _estimate(METHOD, cset, counts, best, score, _sorted_unique(np.concatenate((visited_flat, fine))).size,
                     start)


def search_order(atmospheres) -> np.ndarray:
    """Positions of the atmospheres sorted by (ozone, visibility, arena) of table 3.1."""
    n = np.asarray(atmospheres, dtype=np.int64) - 1  # ATM n: ozone (n-1) % 3, visibility, arena (n-1) // 9
    return np.lexsort((n // 9, (n // 3) % 3, n % 3))


def _best_of(cset: CanonicalSet, entries: np.ndarray, counts: np.ndarray) -> tuple[int, float]:
    """The best of a few entries by eq. 3.7 in float64 (ties closer than float32 resolves)."""
    rows = cset.means[entries].astype(np.float64)
    scores = rows @ counts / np.linalg.norm(rows, axis=1)
    i = int(np.argmax(scores))
    return int(entries[i]), float(scores[i])


def _coarse_table(cset: CanonicalSet, order: np.ndarray, stride: int) -> np.ndarray:
    """Unit vectors of every stride-th atmosphere (in search order), velocity and range, for BLAS."""
    grid = cset.unit.reshape(cset.grid_shape + (cset.n_elements,))[order]
    return np.ascontiguousarray(grid[::stride, ::stride, ::stride])


def _sweep_visits(errors: np.ndarray, abort_after: int) -> np.ndarray:
    """Mask of the coarse entries the nested sweeps score (errors: (atm, velocity, range))."""
    in_range = _until_abort(errors, abort_after)
    sweep_minima = np.where(in_range, errors, np.inf).min(axis=-1)
    in_velocity = _until_abort(sweep_minima, abort_after)
    return in_range & in_velocity[..., None]


def _until_abort(errors: np.ndarray, abort_after: int) -> np.ndarray:
    """Along the last axis: True up to and including the abort_after-th successive increase."""
    rising = errors[..., 1:] > errors[..., :-1]
    count = np.cumsum(rising, axis=-1)
    run = count - np.maximum.accumulate(np.where(rising, 0, count), axis=-1)
    hit = run >= abort_after
    last = np.where(hit.any(axis=-1), hit.argmax(axis=-1) + 1, errors.shape[-1] - 1)
    return np.arange(errors.shape[-1]) <= last[..., None]


def _boxes_around(cells: np.ndarray, half_width: int, shape: tuple[int, ...], order: np.ndarray) -> np.ndarray:
    """Sorted flat indices of all entries within half_width of any cell (atmosphere in search order)."""
    offsets = np.arange(-half_width, half_width + 1)
    deltas = np.stack(np.meshgrid(offsets, offsets, offsets, indexing="ij"), axis=-1).reshape(-1, 3)
    points = np.clip(cells[:, None, :] + deltas[None, :, :], 0, np.array(shape) - 1).reshape(-1, 3)
    return _sorted_unique(np.ravel_multi_index((order[points[:, 0]], points[:, 1], points[:, 2]), shape))


def _sorted_unique(flat: np.ndarray) -> np.ndarray:
    """np.unique of a few thousand indices by one sort: 11 us, not its hash table's 112 us (numpy 2.4)."""
    flat = np.sort(flat)
    return flat[np.concatenate(([True], flat[1:] != flat[:-1]))]


def _estimate(method: str, cset: CanonicalSet, counts: np.ndarray, best: int, score: float, scored: int,
              start: float) -> Estimate:
    """The estimate of entry `best`: range and velocity read off the grid (3.2.2), TTI = R / v."""
    a, v, r = (int(i) for i in cset.grid_index(best))
    norm_z = float(np.linalg.norm(counts))
    norm_h = float(np.linalg.norm(cset.means[best].astype(np.float64)))
    cosine = min(1.0, max(-1.0, score / norm_z))
    at_edge = r in (0, cset.grid_shape[2] - 1) or v in (0, cset.grid_shape[1] - 1)
    return Estimate(
        method=method,
        status=Status.AT_BOUND if at_edge else Status.OK,
        message="best entry on the edge of the range or velocity grid" if at_edge else "",
        tti_s=float(cset.tti_s[best]),
        range_m=float(cset.ranges_m[r]),
        velocity_mps=float(cset.velocities_mps[v]),
        intensity_mw_sr=score / norm_h,  # the projection of z onto the ray of h (3.3, figure 3.5)
        atmosphere_index=int(cset.atmospheres[a]),
        iterations=int(scored),
        confidence_kind=ConfidenceKind.NONE,
        fit_cost=float(np.arccos(cosine)),  # omega of eq. 3.6, radians
        compute_time_s=time.process_time() - start,
    )
