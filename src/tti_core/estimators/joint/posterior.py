"""Quadrature of the joint posterior over (atmosphere, ln T, ln v): coarse GEMV, then local lattices.

1. Coarse: the model's lattice is scored by one float32 GEMV against precomputed log p. Its
   scores are good to a slack: float32 rounding (1e-6 of sum |n_i log p_i|) plus resolution (a
   peak between nodes can be up to a quarter of the drop to the worse neighbour above the best
   node, per axis). Points within MASS_CUT + slack of the best carry all the mass.
2. If the coarse lattice resolves the posterior (slack <= SLACK_RESOLVED nats and a step within
   sd / RESOLVE on both axes: broad, low-SNR posteriors), its cells are the quadrature.
3. Otherwise, per atmosphere with mass: Newton steps on the log posterior from its best node,
   with the gradient and Hessian from a 9-point stencil scaled to the posterior's width; the
   Laplace evidence ln Z_k = f_k + ln det(2 pi Sigma_k) / 2 drops atmospheres more than MASS_CUT
   below the best concave peak (a peak on the prior box's edge has no concave Hessian and keeps
   its atmosphere); each kept one gets a lattice centred on its peak, sheared along its tilt, steps sd / RESOLVE,
   Mahalanobis radius sqrt(2 MASS_CUT) + 1 (widened while its rim still carries mass: skewed
   posteriors), scored exactly; an axis a lattice still does not resolve is refined (_resolve).
   The Laplace step only places and sizes the lattices; the quadrature is exact.

Every point stands for its cell (widths hx, hy): weights exp(log posterior) hx hy, and the ln T
marginal is the mixture of the cells' uniforms, whose CDF is exact and piecewise linear.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from tti_core.estimate import interval_and_band
from tti_core.estimators.likelihood import P_FLOOR, PRIOR_CONFLICT, intensity_term

from .model import JointModel

MASS_CUT = 12.0  # points below max log posterior - 12 carry < 1e-5 of the mode's mass
#: Lattice steps at most sd / RESOLVE: ln T finely (its marginal is read as a piecewise density,
#: which adds h^2 / 12 to the variance: 4 % of it at h = sd / 1.5), ln v coarser (integrated out
#: by the midpoint rule, whose error for a smooth integrand falls faster than any power of
#: step / sd).
RESOLVE = (1.5, 0.75)
SLACK_RESOLVED = 2.0  # nats of score slack a lattice may have and still be the quadrature
NEWTON_STEPS = 6
CONVERGED_SD = 0.05  # a Newton step below this many sds on both axes ends the search
HALF_WIDTH_SD = math.sqrt(2.0 * MASS_CUT)  # a Gaussian is MASS_CUT below its peak there
MAX_WIDENINGS = 3
MAX_REFINES = 4
#: Newton drops an atmosphere whose Laplace evidence, at a peak within reach, falls more than
#: MASS_CUT + this below the best (a margin: the peaks are not converged yet).
NEWTON_MARGIN = 5.0
#: Stencil offsets (in units of the stencil steps): centre first.
_STENCIL = np.array([(0, 0), (1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1)], float)


@dataclass(frozen=True)
class Cells:
    """Quadrature points with their cell widths and exact log-likelihoods."""

    atm: np.ndarray
    x: np.ndarray  # ln T
    y: np.ndarray  # ln v
    hx: np.ndarray
    hy: np.ndarray
    log_like: np.ndarray

    @cached_property
    def log_post(self) -> np.ndarray:
        """Log-likelihood plus the log prior density T v^2 (uniform in range and velocity)."""
        return self.log_like + self.x + 2.0 * self.y

    @cached_property
    def weights(self) -> np.ndarray:
        w = np.exp(self.log_post - self.log_post.max()) * self.hx * self.hy
        return w / w.sum()


def log_likelihood(counts: np.ndarray, h: np.ndarray, intensity: bool = True) -> np.ndarray:
    """sum n ln p per row, p = h / sum h floored: the multinomial log-likelihood (the profile in J),
    plus, with intensity, the term b of the total with J held to its prior's range
    (likelihood.intensity_term: 0 where a J inside the range explains the total)."""
    total = h.sum(axis=1)
    p = np.maximum(h / total[:, None], P_FLOOR)
    shape = np.log(p) @ counts
    return shape + intensity_term(float(counts.sum()), np.log(total)) if intensity else shape


def _score(model: JointModel, mode: str, counts, atm, x, y, intensity: bool) -> np.ndarray:
    """Exact log posterior at the points."""
    return log_likelihood(counts, model.templates(mode, atm, x, y), intensity) + x + 2.0 * y


def _axis_slacks(x, y, score, hx: float, hy: float) -> tuple[float, float]:
    """Per axis, a quarter of the drop from the best point to its worse neighbour on that axis (one
    lattice of steps hx, hy): how far below the peak between the points the best may lie."""
    best = int(np.argmax(score))
    out = []
    for dx, dy in ((hx, 0.0), (0.0, hy)):
        near = (np.abs(np.abs(x - x[best]) - dx) < 1e-9 * max(hx, hy)) & (np.abs(np.abs(y - y[best]) - dy)
                                                                         < 1e-9 * max(hx, hy))
        out.append(0.25 * float(np.max(score[best] - score[near], initial=0.0)))
    return out[0], out[1]


def _spread(cells: Cells) -> tuple[float, float]:
    """Posterior standard deviations of ln T and ln v."""
    w = cells.weights
    return tuple(math.sqrt(max(float(w @ (c - w @ c) ** 2), 0.0)) for c in (cells.x, cells.y))


def _newton_peaks(model: JointModel, mode: str, counts, atm, x, y, intensity: bool):
    """Per atmosphere: the log-posterior peak near (x, y), its covariance (inverse of -Hessian) and
    the Laplace evidence; atmospheres whose evidence falls below the best by more than
    MASS_CUT + NEWTON_MARGIN are dropped as the steps go (returned arrays: the survivors).

    Steps are limited to half a coarse step each; where the Hessian is not negative definite the
    step goes one stencil width uphill on each axis and the covariance is the coarse cell's.
    """
    step_x, step_y = model.steps
    a, b = np.full(atm.size, step_x / 4), np.full(atm.size, step_y / 4)
    for _ in range(NEWTON_STEPS):
        px = x[:, None] + a[:, None] * _STENCIL[:, 0]
        py = y[:, None] + b[:, None] * _STENCIL[:, 1]
        f = _score(model, mode, counts, np.repeat(atm, 9), px.ravel(), py.ravel(), intensity).reshape(-1, 9)
        gx, gy = (f[:, 1] - f[:, 2]) / (2 * a), (f[:, 3] - f[:, 4]) / (2 * b)
        hxx, hyy = (f[:, 1] - 2 * f[:, 0] + f[:, 2]) / a**2, (f[:, 3] - 2 * f[:, 0] + f[:, 4]) / b**2
        hxy = (f[:, 5] - f[:, 6] - f[:, 7] + f[:, 8]) / (4 * a * b)
        det = hxx * hyy - hxy**2
        concave = (hxx < 0) & (det > 0)
        safe = np.where(concave, det, 1.0)
        cov = np.empty((atm.size, 2, 2))
        # not concave (a peak beyond the prior box's edge): each axis's own curvature where it is
        # negative, else the coarse step, as that axis's width
        cov[:, 0, 0] = np.where(concave, -hyy / safe, np.minimum(step_x**2, 1.0 / np.maximum(-hxx, 1e-300)))
        cov[:, 1, 1] = np.where(concave, -hxx / safe, np.minimum(step_y**2, 1.0 / np.maximum(-hyy, 1e-300)))
        cov[:, 0, 1] = cov[:, 1, 0] = np.where(concave, hxy / safe, 0.0)
        dx = np.where(concave, -(hyy * gx - hxy * gy) / safe, np.sign(gx) * a)
        dy = np.where(concave, -(hxx * gy - hxy * gx) / safe, np.sign(gy) * b)
        reached = concave & (np.abs(dx) <= step_x / 2) & (np.abs(dy) <= step_y / 2)
        dx, dy = np.clip(dx, -step_x / 2, step_x / 2), np.clip(dy, -step_y / 2, step_y / 2)
        # evidence where the (clipped) step lands by the local quadratic model, so that a start
        # far from its peak is not dropped for being far; the first-order gain where not concave
        rise = gx * dx + gy * dy + np.where(concave, 0.5 * (hxx * dx * dx + 2 * hxy * dx * dy + hyy * dy * dy), 0.0)
        evidence = f[:, 0] + np.maximum(rise, 0.0) + 0.5 * np.log(np.linalg.det(2 * np.pi * cov))
        sd_x, sd_y = np.sqrt(cov[:, 0, 0]), np.sqrt(cov[:, 1, 1])
        result = (atm, (x, y), cov, evidence, concave, f[:, 0])
        if np.all(concave & (np.abs(dx) < CONVERGED_SD * sd_x) & (np.abs(dy) < CONVERGED_SD * sd_y)):
            break
        # drop only atmospheres whose model peak is within this step's reach (their evidence is
        # then the peak's); a far peak keeps its atmosphere alive
        # nor one whose peak score is near the best: a finite-difference Hessian across a kink of
        # the likelihood (the intensity prior's edge) can inflate another peak's evidence
        alive = (~reached | (evidence >= evidence.max() - MASS_CUT - NEWTON_MARGIN)
                 | (f[:, 0] >= f[:, 0].max() - MASS_CUT - NEWTON_MARGIN))
        x, y = model.clip_to_box(x[alive] + dx[alive], y[alive] + dy[alive])
        atm = atm[alive]
        a = np.clip(0.5 * sd_x[alive], 1e-7, step_x / 2)
        b = np.clip(0.5 * sd_y[alive], 1e-7, step_y / 2)
    return result


def _local_lattices(model: JointModel, mode: str, counts, atm, centre, cov, intensity: bool) -> Cells:
    """Lattices on each atmosphere's peak, sheared along the posterior's tilt: columns in ln T at
    marginal sd / RESOLVE[0]; in each column, ln v from the conditional mean in steps of the
    conditional sd / RESOLVE[1] (cells of one area, a regular ln T lattice, few points for a
    strongly correlated peak). The points within Mahalanobis radius HALF_WIDTH_SD + 1 (inside
    the prior box) are scored exactly; a lattice whose outer shell (radius above HALF_WIDTH_SD)
    still carries mass is widened twofold, and only the points it adds are scored."""
    sd_x = np.sqrt(cov[:, 0, 0])
    slope = cov[:, 0, 1] / cov[:, 0, 0]  # conditional mean of ln v per unit ln T
    sd_y_given_x = np.sqrt(np.maximum(cov[:, 1, 1] - cov[:, 0, 1] * slope, 1e-300))
    hx, hy = sd_x / RESOLVE[0], sd_y_given_x / RESOLVE[1]
    radius = np.full(atm.size, HALF_WIDTH_SD)
    reach2 = np.full(atm.size, -1.0)  # squared radius each lattice is scored to: its points are parts[k]
    parts = [(np.zeros(0),) * 4] * atm.size  # per lattice: Mahalanobis d^2, ln T, ln v, score
    grow = np.arange(atm.size)
    for _ in range(MAX_WIDENINGS + 1):
        new = []
        for k in grow:  # only the points a new or widened lattice adds are scored
            r = radius[k] + 1
            i, j = np.meshgrid(np.arange(-np.ceil(r * RESOLVE[0]), np.ceil(r * RESOLVE[0]) + 1),
                               np.arange(-np.ceil(r * RESOLVE[1]), np.ceil(r * RESOLVE[1]) + 1), indexing="ij")
            dx = hx[k] * i.ravel()
            dy = slope[k] * dx + hy[k] * j.ravel()
            d2 = (dx / sd_x[k]) ** 2 + ((dy - slope[k] * dx) / sd_y_given_x[k]) ** 2
            px, py = centre[0][k] + dx, centre[1][k] + dy
            keep = (d2 <= r**2) & (d2 > reach2[k]) & model.in_box(px, py)
            new.append((np.full(keep.sum(), k), d2[keep], px[keep], py[keep]))
            reach2[k] = r**2
        owner, d2, px, py = (np.concatenate(p) for p in zip(*new))
        score = _score(model, mode, counts, atm[owner], px, py, intensity)
        for k in grow:
            mine = owner == k
            parts[k] = tuple(np.concatenate([a, b[mine]]) for a, b in zip(parts[k], (d2, px, py, score)))
        best = max(float(p[3].max(initial=-np.inf)) for p in parts)
        grow = np.array([k for k, p in enumerate(parts) if np.any((p[0] > radius[k] ** 2) & (p[3] > best - MASS_CUT))],
                        dtype=np.int64)  # a shell (beyond the radius) that still carries mass
        if grow.size == 0:
            break
        radius[grow] *= 2
    owner = np.concatenate([np.full(p[1].size, k) for k, p in enumerate(parts)])
    px, py, score = (np.concatenate([p[i] for p in parts]) for i in (1, 2, 3))
    return Cells(atm[owner], px, py, hx[owner], hy[owner], score - px - 2.0 * py)


def _resolve(model: JointModel, mode: str, counts, cells: Cells, intensity: bool) -> tuple[Cells, int]:
    """Refine, per atmosphere, the axes its lattice does not resolve (axis slack above
    SLACK_RESOLVED / 2): 2, 4 or 8 times finer over the span of its points with mass, widened by
    one old step each side (a peak on the prior box's edge, where Newton's Hessian does not apply).
    Returns the cells and how many points were scored."""
    scored = 0
    for _ in range(MAX_REFINES):
        parts, changed = [], False
        floor = cells.log_post.max() - MASS_CUT
        for k in np.unique(cells.atm):
            mine = np.flatnonzero(cells.atm == k)
            x, y, hx, hy = cells.x[mine], cells.y[mine], cells.hx[mine[0]], cells.hy[mine[0]]
            slack = _axis_slacks(x, y, cells.log_post[mine], hx, hy)
            mass = cells.log_post[mine] >= floor
            if max(slack) <= SLACK_RESOLVED / 2 or not mass.any():
                parts.append(mine)
                continue
            # the drop to a neighbour scales as the step squared: the power of 2 that brings it under
            fx, fy = (min(8, 2 ** math.ceil(0.5 * math.log2(a / (SLACK_RESOLVED / 2)))) if a > SLACK_RESOLVED / 2
                      else 1 for a in slack)
            nx, ny = hx / fx, hy / fy
            gx = np.arange(x[mass].min() - hx, x[mass].max() + hx + nx / 2, nx)
            gy = np.arange(y[mass].min() - hy, y[mass].max() + hy + ny / 2, ny)
            px, py = (a.ravel() for a in np.meshgrid(gx, gy, indexing="ij"))
            inside = model.in_box(px, py)
            px, py = px[inside], py[inside]
            owner = np.full(px.size, k)
            like = _score(model, mode, counts, owner, px, py, intensity) - px - 2.0 * py
            parts.append(Cells(owner, px, py, np.full(px.size, nx), np.full(px.size, ny), like))
            scored += px.size
            changed = True
        if not changed:
            break
        cells = Cells(*(np.concatenate([getattr(cells, f)[p] if isinstance(p, np.ndarray) else getattr(p, f)
                                        for p in parts]) for f in ("atm", "x", "y", "hx", "hy", "log_like")))
    return cells, scored


def posterior_cells(model: JointModel, mode: str, counts: np.ndarray) -> tuple[Cells, int, bool]:
    """The quadrature cells of the posterior, how many points were scored (see the module
    docstring), and whether the intensity prior is in the likelihood.

    As in param_match/poisson (likelihood.py): when the best coarse score with the intensity term
    falls more than PRIOR_CONFLICT below the best without it (no intensity in the prior's range
    explains the total), the term is dropped and the data are matched on their shapes alone.
    """
    atm, x, y, log_p, abs_log_p, log_total = model.coarse(mode)
    shape = (log_p @ counts.astype(np.float32)).astype(float)
    with_b = shape + intensity_term(float(counts.sum()), log_total)
    intensity = bool(with_b.max() >= shape.max() - PRIOR_CONFLICT)
    log_post = (with_b if intensity else shape) + x + 2.0 * y
    best = atm == atm[int(np.argmax(log_post))]
    slack = 1e-6 * float(counts @ abs_log_p) + sum(_axis_slacks(x[best], y[best], log_post[best], *model.steps))
    kept = np.flatnonzero(log_post >= log_post.max() - MASS_CUT - slack)
    steps = np.broadcast_to(np.array(model.steps), (kept.size, 2))
    coarse = Cells(atm[kept], x[kept], y[kept], steps[:, 0], steps[:, 1], log_post[kept] - x[kept] - 2.0 * y[kept])
    sd_x, sd_y = _spread(coarse)
    if slack <= SLACK_RESOLVED and model.steps[0] <= sd_x / RESOLVE[0] and model.steps[1] <= sd_y / RESOLVE[1]:
        return coarse, atm.size, intensity
    starts = []
    for k in np.unique(coarse.atm):  # each atmosphere's best coarse node
        mine = np.flatnonzero(coarse.atm == k)
        starts.append(mine[np.argmax(coarse.log_post[mine])])
    starts = np.array(starts)
    peak_atm, centre, cov, evidence, concave, peak = _newton_peaks(model, mode, counts, coarse.atm[starts],
                                                                   coarse.x[starts], coarse.y[starts], intensity)
    # the Laplace evidence ranks concave peaks; a peak that is not (on the prior box's edge), or
    # whose exact score is within MASS_CUT of the best peak's, keeps its atmosphere, to be
    # weighed by its lattice
    top = evidence[concave].max() if concave.any() else -np.inf
    keep = ~concave | (evidence >= top - MASS_CUT) | (peak >= peak.max() - MASS_CUT)
    cells = _local_lattices(model, mode, counts, peak_atm[keep], (centre[0][keep], centre[1][keep]), cov[keep],
                            intensity)
    cells, refined = _resolve(model, mode, counts, cells, intensity)
    scored = atm.size + 9 * NEWTON_STEPS * starts.size + cells.atm.size + refined  # Newton points: at most
    return cells, scored, intensity


def marginal_cdf(w, x, hx) -> tuple[np.ndarray, np.ndarray]:
    """Knots and CDF (linear between knots) of the mixture of uniforms on [x - hx/2, x + hx/2].

    Cells of one width on one lattice (the coarse quadrature) sum into a histogram; others are
    merged by sorting their ends and accumulating the piecewise-constant density.
    """
    step = hx[0]
    index = np.rint((x - x.min()) / step)
    if np.all(hx == step) and np.abs(x - x.min() - index * step).max() < 1e-6 * step:
        mass = np.bincount(index.astype(np.int64), weights=w)
        knots = x.min() - step / 2 + step * np.arange(mass.size + 1)
        cdf = np.concatenate([[0.0], np.cumsum(mass)])
    else:
        knots = np.concatenate([x - hx / 2, x + hx / 2])
        slope = np.concatenate([w / hx, -w / hx])
        order = np.argsort(knots, kind="stable")
        knots, density = knots[order], np.cumsum(slope[order])
        cdf = np.concatenate([[0.0], np.cumsum(density[:-1] * np.diff(knots))])
    return knots, cdf / cdf[-1]


def tti_summary(cells: Cells, interval_level: float, band: float) -> tuple[float, float, float, float, float]:
    """Posterior mean and sd of TTI (s), the equal-tailed interval ends and P(|TTI - mean| <= band mean).

    The ln T marginal is the mixture of uniforms on [x - hx/2, x + hx/2] with the cells' weights:
    E[T] = sum w e^x sinh(hx/2) / (hx/2), E[T^2] = sum w e^{2x} sinh(hx) / hx; its CDF is linear
    between the sorted cell ends, so quantiles invert it exactly.
    """
    w, x, hx = cells.weights, cells.x, cells.hx
    half = hx / 2
    mean = float(w @ (np.exp(x) * np.sinh(half) / half))
    second = float(w @ (np.exp(2 * x) * np.sinh(hx) / hx))
    knots, cdf = marginal_cdf(w, x, hx)
    return (mean, math.sqrt(max(second - mean**2, 0.0))) + interval_and_band(knots, cdf, mean, interval_level, band)
