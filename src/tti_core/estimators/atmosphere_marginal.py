"""The TTI posterior with the atmosphere a continuous nuisance, marginalized, at the stream rate.

Shared by the real-time continuous estimators of every data mode: the rings alone
(param_match/continuous), rings and window together (joint/continuous) and the window alone.
The data of a window are Poisson counts n_c in the mode's cells (20 bins of 10 frames x the
annuli of joint/model.py's MODES) with means J h_c(ln T, ln v, ozone, ln V; arena), h from the
continuous stream model (streams/continuous_model.py: the exact physics interpolated).

Prior: range at the window's end and velocity uniform over the canonical box, as joint/poisson;
ozone uniform over OZONE_PRIOR_PPB, ln visibility uniform over VISIBILITY_PRIOR_KM, the four
arenas equally likely; no extra mass on the 27 presets. J is profiled (the multinomial
likelihood sum n_c ln p_c, p = h / sum h) and held to its prior's range by likelihood's
intensity term, as joint/poisson.

Per window:
1. Seeds: a coarse lattice (CoarseLattice: 9 atmospheres an arena on the model's nodes,
   ln T and ln v in steps COARSE_STEPS) scored by one float64 GEMV; each arena's best point
   seeds a fit.
2. Fits: Fisher scoring with a backtracking line search in (ln T, ln v, ozone, ln V), all seeds
   at once, inside the box; where no halving goes uphill, Levenberg-Marquardt steps (DAMPINGS).
   Every arena's peak goes on to its ridge: the Laplace evidence at a
   peak is no guide to an arena's mass where the information is near singular (a bright window:
   the same peak's evidence 7 nats apart under numpy 1.26 and 2.x, and an arena it put 7 nats
   below the best held the most ridge mass; cut at 6 nats, the rest gave 4.9 s, standard error
   0.06 s, for a TTI of 4.0 s).
3. Ridge: each kept peak's ln T marginal on RIDGE_POINTS points over RIDGE_HALF_WIDTH_SD of its sd
   a side (widened where the density has not fallen RIDGE_DROP nats inside the box), cut to the box:
   at each point the log posterior maximized over
   (ln v, ozone, ln V), plus its Laplace term there, truncated by the box (each coordinate's
   Gaussian mass inside its bounds), as joint/continuous_exact.py's ridge; PCHIP in log density
   between the points.
4. The TTI posterior is the arenas' ridge densities, weighed by their integrals: mean, sd, 90 %
   equal-tailed interval, P(|TTI - tti| <= 0.2 tti).
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace
from functools import lru_cache

import numpy as np
from scipy.interpolate import PchipInterpolator
from scipy.special import log_ndtr, xlogy

from tti_core.estimate import INTERVAL_LEVEL, ConfidenceKind, Estimate, Status, invalid, log_tti_summary
from tti_core.estimators.likelihood import CONTINUOUS_PRECISION, INTENSITY_PRIOR_MW_SR, P_FLOOR, PRIOR_CONFLICT, \
    check_fit, intensity_term
from tti_core.streams.annuli import MODES, mode_cells
from tti_core.streams.continuous_model import (ARENAS, OZONE_PRIOR_PPB, VISIBILITY_PRIOR_KM,
                                               ContinuousStreamModel, continuous_stream_model)

RANGE_BOUNDS_M, VELOCITY_BOUNDS_MPS = (100.0, 4500.0), (200.0, 1100.0)
N_BINS, BIN_S = 20, 0.1
#: Coarse lattice: ozone and visibility nodes (ppb, km, the model's nearest), ln T and ln v steps.
COARSE_OZONE_PPB = (0.0, 25.0, 50.0, 75.0, 100.0, 125.0, 150.0)
COARSE_VISIBILITY_KM = tuple(float(v) for v in np.exp(np.linspace(math.log(3.0), math.log(100.0), 7)))
COARSE_STEPS = (0.1, 0.2)
#: The coarse lattice is the quadrature where the posterior's sds are at least RESOLVE of its
#: steps on every axis (a dim window's broad posterior); else the peaks are fitted. ln T and ln v
#: sum cells (midpoint rule: a step of one sd adds 1/12 to the variance); ozone and ln V are
#: trapezoid rules, whose error on a Gaussian of sd sigma falls as exp(-2 pi^2 sigma^2 / h^2)
#: (1.4 % at sigma = h / 2).
RESOLVE = np.array([1.0, 1.0, 0.5, 0.5])
FIT_STEPS, HALVINGS, CONVERGED_SD = 10, 3, 0.02
#: Levenberg-Marquardt dampings (of the information's diagonal) tried, in turn, where no halving of
#: the Fisher step goes uphill: where the information is near singular in some coordinates (the
#: window alone hardly sees velocity, ozone or visibility) the full step is all along those
#: directions, and once cut to MAX_STEP it leaves the well-determined ln T where it was.
DAMPINGS = (1e-2, 1.0, 1e2)
#: Largest step per coordinate (ln T, ln v, ppb, ln V): keeps Fisher scoring in its basin.
MAX_STEP = np.array([0.3, 0.3, 30.0, 0.5])
RIDGE_HALF_WIDTH_SD, RIDGE_DROP, RIDGE_POINTS, RIDGE_FITS = 4.0, 8.0, 9, 3
OZONE_HALF_WIDTH_SD, OZONE_POINTS, LATTICE_OZONE_SD_PPB = 4.0, 5, 3.0
RIDGE_ROUNDS, RIDGE_RESOLVE = 4, 2.0
LAPLACE_FLOOR = 1e-2
#: A ridge point whose ln v or ln V peak lies within EDGE_SD of its sds of the box's edge is
#: integrated by a product rule of EDGE_NODES a coordinate over EDGE_SPAN_SD sds, cut to the box.
EDGE_SD, EDGE_NODES, EDGE_SPAN_SD = 1.5, 4, 3.5
PROFILE_DROP = 15.0  # nats: the coarse profile's span that a ridge must cover
GRID_POINTS = 2001
X_DISTINCT = 1e-9  # ln T: ridge points closer than this are one point
ARENA_CUT = 6.0  # nats: an arena whose ridge top is this far below the best's carries < 0.25 % of the mass
#: Ozone values every ridge point also tries (ppb): the branches of the ozone-range trade.
SCAN_OZONE_PPB = np.array([2.0, 12.0, 30.0, 55.0, 85.0, 115.0, 145.0])
PRIOR_GRADIENT = np.array([1.0, 2.0, 0.0, 0.0])  # density T v^2 in (ln T, ln v): uniform in (R, v)
LOG_BOUNDS = np.array([[math.log(RANGE_BOUNDS_M[0] / VELOCITY_BOUNDS_MPS[1]), math.log(RANGE_BOUNDS_M[1] / VELOCITY_BOUNDS_MPS[0])],
                       [math.log(VELOCITY_BOUNDS_MPS[0]), math.log(VELOCITY_BOUNDS_MPS[1])],
                       list(OZONE_PRIOR_PPB), [math.log(VISIBILITY_PRIOR_KM[0]), math.log(VISIBILITY_PRIOR_KM[1])]])
LOG_RANGE_BOUNDS = (math.log(RANGE_BOUNDS_M[0]), math.log(RANGE_BOUNDS_M[1]))


def velocity_bounds(log_tti):
    """(low, high) ln v inside the range-velocity box at ln T (empty where low > high)."""
    return (np.maximum(LOG_BOUNDS[1, 0], LOG_RANGE_BOUNDS[0] - log_tti),
            np.minimum(LOG_BOUNDS[1, 1], LOG_RANGE_BOUNDS[1] - log_tti))


def clip_to_box(theta: np.ndarray, hold_tti: bool = False) -> np.ndarray:
    """theta (points, 4) moved into the prior box; ln T moves with ln v along the range bound
    unless hold_tti (then ln v alone moves into the velocities allowed at that ln T)."""
    out = theta.copy()
    out[:, 2:] = np.clip(out[:, 2:], LOG_BOUNDS[2:, 0], LOG_BOUNDS[2:, 1])
    if hold_tti:
        out[:, 1] = np.clip(out[:, 1], *velocity_bounds(out[:, 0]))
    else:
        out[:, 1] = np.clip(out[:, 1], *LOG_BOUNDS[1])
        out[:, 0] = np.clip(out[:, 0] + out[:, 1], *LOG_RANGE_BOUNDS) - out[:, 1]
    return out


class CoarseLattice:
    """The coarse lattice of one model and data mode: points (arena, theta) on COARSE_OZONE_PPB x
    COARSE_VISIBILITY_KM x ln T and ln v steps COARSE_STEPS inside the box, their log p
    and ln sum h, and each point's prior weight as a quadrature cell (trapezoid in ozone and
    ln visibility, the step in ln T and ln v, the arenas alike)."""

    def __init__(self, model: ContinuousStreamModel, mode: str):
        ozone, log_vis = np.asarray(COARSE_OZONE_PPB), np.log(COARSE_VISIBILITY_KM)
        x = np.arange(LOG_BOUNDS[0, 0], LOG_BOUNDS[0, 1] + 1e-9, COARSE_STEPS[0])
        y = np.arange(LOG_BOUNDS[1, 0], LOG_BOUNDS[1, 1] + 1e-9, COARSE_STEPS[1])
        xx, yy = (a.ravel() for a in np.meshgrid(x, y, indexing="ij"))
        inside = (xx + yy >= LOG_RANGE_BOUNDS[0] - 1e-9) & (xx + yy <= LOG_RANGE_BOUNDS[1] + 1e-9)
        xx, yy = xx[inside], yy[inside]
        grid = [(a, i, j) for a in range(len(ARENAS)) for i in range(ozone.size) for j in range(log_vis.size)]
        n = xx.size
        self.arena = np.repeat([a for a, _, _ in grid], n)
        self.ozone_level = np.repeat([i for _, i, _ in grid], n)
        self.theta = np.column_stack([np.tile(xx, len(grid)), np.tile(yy, len(grid)),
                                      np.repeat([ozone[i] for _, i, _ in grid], n),
                                      np.repeat([log_vis[j] for _, _, j in grid], n)])
        cells = np.concatenate([mode_cells(model.bin_means(self.arena[i:i + 2048], *self.theta[i:i + 2048, 2:].T,
                                                      *self.theta[i:i + 2048, :2].T, EDGES_S).h, mode)
                                for i in range(0, self.arena.size, 2048)])
        total = cells.sum(axis=1)
        self.log_p = np.log(np.maximum(cells / total[:, None], P_FLOOR))  # float64: see scores
        self.log_total = np.log(total)
        trapezoid_o, trapezoid_s = _trapezoid(ozone), _trapezoid(log_vis)
        self.log_prior = self.theta[:, 0] + 2.0 * self.theta[:, 1] + np.log(
            np.repeat([trapezoid_o[i] * trapezoid_s[j] for _, i, j in grid], n))
        self.x_index = np.rint((self.theta[:, 0] - LOG_BOUNDS[0, 0]) / COARSE_STEPS[0]).astype(np.int64)
        # the quadrature's moments: theta centred on the box's middle (so that E[c^2] - E[c]^2 keeps
        # the digits of a narrow posterior) and its squares, and the sds it needs to resolve
        centred = self.theta - 0.5 * (self.theta.min(axis=0) + self.theta.max(axis=0))
        self._moments = np.ascontiguousarray(np.column_stack([centred, centred ** 2]))
        self._resolve = RESOLVE * np.array([COARSE_STEPS[0], COARSE_STEPS[1], np.diff(COARSE_OZONE_PPB).max(),
                                            np.diff(np.log(COARSE_VISIBILITY_KM)).max()])
        # the seeds' groups (arena and ozone third) and each arena's points by ln T, found once
        group = self.arena * 3 + np.minimum((3 * self.ozone_level) // len(COARSE_OZONE_PPB), 2)
        self._groups = [np.flatnonzero(group == g) for g in np.unique(group)]
        self._profiles = [_ProfileIndex(self.x_index, self.theta[:, 0], np.flatnonzero(self.arena == a))
                          for a in range(len(ARENAS))]

    def quadrature(self, score: np.ndarray) -> tuple[np.ndarray, np.ndarray, int] | None:
        """(ln T knots, CDF, best point) of the lattice's posterior where it resolves it (a broad
        posterior: sds of ln T, ln v, ozone and ln V each at least RESOLVE of the lattice's steps),
        else None."""
        w = score - score.max()
        np.exp(w, out=w)
        total = w.sum()
        moments = (w @ self._moments) / total  # E[c], E[c^2] of theta centred on the box (one product)
        sd = np.sqrt(np.maximum(moments[4:] - moments[:4] ** 2, 0.0))
        if np.any(sd < self._resolve):
            return None
        mass = np.bincount(self.x_index, weights=w) / total
        knots = LOG_BOUNDS[0, 0] - COARSE_STEPS[0] / 2 + COARSE_STEPS[0] * np.arange(mass.size + 1)
        return knots, np.concatenate([[0.0], np.cumsum(mass)]), int(np.argmax(score))

    def scores(self, counts: np.ndarray) -> tuple[np.ndarray, bool]:
        """The log posterior of every lattice point, and whether the intensity prior applies (as
        joint/poisson: not where no intensity in its range explains the total)."""
        # in float64: a bright window's score is about 1e6 nats, which float32 holds to 0.1 nat, so
        # the lattice's weights and its resolve-or-fit decision changed with the BLAS kernel and
        # the numpy version (the compat lane's replay: standard errors up to 19 % apart)
        shape = self.log_p @ counts
        with_b = shape + intensity_term(float(counts.sum()), self.log_total)
        intensity = bool(with_b.max() >= shape.max() - PRIOR_CONFLICT)
        return (with_b if intensity else shape) + self.log_prior, intensity

    def seeds(self, score: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(arena, theta) of the best point of each arena and ozone third of the prior. No seed is
        cut by its score: on a bright window the lattice is far coarser than the posterior, and its
        scores rank the arenas by how near a node lies."""
        best = np.array([members[np.argmax(score[members])] for members in self._groups])
        return self.arena[best], self.theta[best]

    def profile(self, score: np.ndarray, arena: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """An arena's coarse ln T profile: the lattice's ln T values, the best score at each, and
        the point (theta) that has it."""
        index = self._profiles[arena]
        ordered = score[index.members]
        best = np.maximum.reduceat(ordered, index.starts)
        # of the points that have the best score at a ln T, the last (as the lattice orders them)
        last = np.maximum.reduceat(np.where(ordered == np.repeat(best, index.counts), np.arange(ordered.size), -1),
                                   index.starts)
        return index.values, best, self.theta[index.members[last]]


class _ProfileIndex:
    """An arena's lattice points grouped by their ln T step (CoarseLattice.x_index): members (the
    points, ln T ascending, the lattice's order within a step), each step's ln T value, and where
    each step's run starts and its length."""

    def __init__(self, x_index: np.ndarray, log_tti: np.ndarray, members: np.ndarray):
        self.members = members[np.argsort(x_index[members], kind="stable")]
        steps = x_index[self.members]
        self.starts = np.flatnonzero(np.diff(steps, prepend=-1))
        self.counts = np.diff(np.append(self.starts, steps.size))
        self.values = log_tti[self.members[self.starts]]


EDGES_S = BIN_S * np.arange(N_BINS, -1, -1, dtype=float)


@dataclass(frozen=True)
class Evaluation:
    """Log posterior, gradient and Fisher information in (ln T, ln v, ozone, ln V) at points, and
    the means per mW/sr of the cells."""

    log_post: np.ndarray
    gradient: np.ndarray
    information: np.ndarray
    cells: np.ndarray


class Window:
    """One window's counts in a mode, and its posterior's pieces on the continuous model."""

    def __init__(self, model: ContinuousStreamModel, mode: str, counts: np.ndarray, intensity: bool):
        self.model, self.mode, self.counts, self.intensity = model, mode, counts, intensity
        self.n = float(counts.sum())
        self.evaluations = 0
        self.profiles: dict = {}  # arena -> the coarse lattice's ln T profile (CoarseLattice.profile)

    def evaluate(self, arena: np.ndarray, theta: np.ndarray) -> Evaluation:
        """The log posterior and its derivatives at (arena, theta) points (theta inside the box)."""
        self.evaluations += arena.size
        bm = self.model.bin_means(arena, theta[:, 2], theta[:, 3], theta[:, 0], theta[:, 1], EDGES_S, jacobian=True)
        if self.mode == "joint":
            h, d = bm.h.reshape(arena.size, -1), bm.d_log_h.reshape(arena.size, -1, 4)
        else:
            matrix = MODES[self.mode]
            h3 = bm.h @ matrix  # (points, bins, cells)
            dh = np.einsum("pba,pbak,ac->pbck", bm.h, bm.d_log_h, matrix)
            h, d = h3.reshape(arena.size, -1), (dh / np.maximum(h3, 1e-300)[..., None]).reshape(arena.size, -1, 4)
        total = h.sum(axis=1)
        p = np.maximum(h / total[:, None], P_FLOOR)
        d_total = np.einsum("pc,pck->pk", p, d)  # d ln sum h
        log_like = np.log(p) @ self.counts
        gradient = np.einsum("c,pck->pk", self.counts, d) - self.n * d_total
        centred = d - d_total[:, None, :]
        information = self.n * np.einsum("pc,pck,pcl->pkl", p, centred, centred)
        if self.intensity:
            log_total = np.log(total)
            log_x = np.clip(math.log(self.n) - log_total, *np.log(INTENSITY_PRIOR_MW_SR)) + log_total - math.log(self.n)
            x = np.exp(log_x)
            log_like = log_like + self.n * (log_x - np.expm1(log_x))
            clipped = np.abs(log_x) > 0
            gradient = gradient + (self.n * (1.0 - x) * clipped)[:, None] * d_total
            information = information + (self.n * x * clipped)[:, None, None] * np.einsum("pk,pl->pkl", d_total, d_total)
        log_post = log_like + theta[:, 0] + 2.0 * theta[:, 1]
        return Evaluation(log_post, gradient + PRIOR_GRADIENT, information, h)

    def best_ozone(self, arena: np.ndarray, theta: np.ndarray) -> np.ndarray:
        """theta with each point's ozone replaced by the best of its own and SCAN_OZONE_PPB (the others
        held): the conditional posterior in ozone can have two branches (more ozone and a farther
        source against less and nearer), and the ridge must not follow the wrong one."""
        candidates = np.concatenate([theta[:, 2:3], np.broadcast_to(SCAN_OZONE_PPB, (theta.shape[0], SCAN_OZONE_PPB.size))],
                                    axis=1)
        trial = np.repeat(theta, candidates.shape[1], axis=0)
        trial[:, 2] = candidates.ravel()
        score = self.log_posterior(np.repeat(arena, candidates.shape[1]), trial).reshape(candidates.shape)
        out = theta.copy()
        out[:, 2] = candidates[np.arange(theta.shape[0]), np.argmax(score, axis=1)]
        return out

    def better_start(self, arena: np.ndarray, theta: np.ndarray, free: np.ndarray) -> np.ndarray:
        """theta, or where it scores higher, the coarse profile's best point at the nearest lattice
        ln T (its free coordinates; the held ones kept): a start far along a curved ridge."""
        other = theta.copy()
        for a in np.unique(arena):
            mine = np.flatnonzero(arena == a)
            x, _, best_theta = self.profiles[int(a)]
            nearest = np.clip(np.searchsorted(x, theta[mine, 0]), 1, x.size - 1)
            nearest -= (theta[mine, 0] - x[nearest - 1]) < (x[nearest] - theta[mine, 0])
            other[mine] = np.where(free[mine], best_theta[nearest], theta[mine])
        other = clip_to_box(other, hold_tti=True)
        better = self.log_posterior(arena, other) > self.log_posterior(arena, theta)
        return np.where(better[:, None], other, theta)

    def log_posterior(self, arena: np.ndarray, theta: np.ndarray) -> np.ndarray:
        """The log posterior alone at (arena, theta) points."""
        self.evaluations += arena.size
        h = mode_cells(self.model.bin_means(arena, theta[:, 2], theta[:, 3], theta[:, 0], theta[:, 1], EDGES_S).h, self.mode)
        total = h.sum(axis=1)
        log_like = np.log(np.maximum(h / total[:, None], P_FLOOR)) @ self.counts
        if self.intensity:
            log_like = log_like + intensity_term(self.n, np.log(total))
        return log_like + theta[:, 0] + 2.0 * theta[:, 1]

    def ascend(self, arena: np.ndarray, theta: np.ndarray, free: np.ndarray, steps: int = FIT_STEPS,
               dampings: tuple[float, ...] = ()):
        """Fisher scoring with backtracking over each point's free coordinates (free: (points, 4)
        bool; the others held, and where ln T is held ln v stays in the box at that ln T), all points
        at once: (theta, evaluation, converged)."""
        hold_tti = not free[:, 0].any()
        ev = self.evaluate(arena, theta)
        done = np.zeros(arena.size, bool)
        for _ in range(steps):
            # a coordinate on the box's edge whose gradient points out of the box is held for this
            # step (projected Newton): else its clipped step blocks the others'
            low, high = _box(theta)
            pinned = ((theta <= low + 1e-9) & (ev.gradient < 0)) | ((theta >= high - 1e-9) & (ev.gradient > 0))
            if hold_tti:
                pinned[:, 0] = False
            moving_free = free & ~pinned
            cov = masked_inverse(ev.information, moving_free)
            step = np.einsum("pkl,pl->pk", cov, ev.gradient * moving_free)
            sd = np.sqrt(np.maximum(np.diagonal(cov, axis1=1, axis2=2), 1e-300))
            done |= np.all((np.abs(step) < CONVERGED_SD * sd) | ~moving_free, axis=1)
            if done.all():
                break
            step = _capped(step)
            moving = ~done
            for attempt in range(HALVINGS + len(dampings)):
                idx = np.flatnonzero(moving)
                if idx.size == 0:
                    break
                if attempt >= HALVINGS:
                    step[idx] = _capped(damped_step(ev.information[idx], ev.gradient[idx], moving_free[idx],
                                                    dampings[attempt - HALVINGS]))
                trial = clip_to_box(theta[idx] + step[idx], hold_tti)
                tev = self.evaluate(arena[idx], trial)
                better = tev.log_post >= ev.log_post[idx]
                accepted = idx[better]
                theta[accepted] = trial[better]
                for name in ("log_post", "gradient", "information", "cells"):
                    getattr(ev, name)[accepted] = getattr(tev, name)[better]
                moving[accepted] = False
                step[moving] /= 2
            done |= moving  # no step uphill, halved or damped: at the peak to the line search's resolution
        return theta, ev, done


def _capped(step: np.ndarray) -> np.ndarray:
    """Each point's step scaled down, if need be, so that no coordinate moves more than MAX_STEP."""
    return step * np.minimum(1.0, np.min(MAX_STEP / np.maximum(np.abs(step), 1e-300), axis=1))[:, None]


def damped_step(information: np.ndarray, gradient: np.ndarray, free: np.ndarray, damping: float) -> np.ndarray:
    """The Levenberg-Marquardt step over each point's free coordinates: (I + damping diag I)^-1 g."""
    diagonal = np.einsum("pkk->pk", information)[:, :, None] * np.eye(information.shape[-1])
    return np.einsum("pkl,pl->pk", masked_inverse(information + damping * diagonal, free), gradient * free)


def masked_inverse(information: np.ndarray, free: np.ndarray) -> np.ndarray:
    """The inverse of each point's information over its free coordinates, zero elsewhere."""
    m = free.astype(float)
    eye = np.eye(information.shape[-1])
    inner = information * m[:, :, None] * m[:, None, :] + eye * (1.0 - m)[:, None, :] + 1e-12 * eye
    return np.linalg.inv(inner) * m[:, :, None] * m[:, None, :]


def _log_diff_ndtr(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """ln(Phi(b) - Phi(a)) for a <= b, stable in both tails."""
    upper = b > 0  # both far right: use the upper tails
    lo, hi = np.where(upper, -b, a), np.where(upper, -a, b)
    log_hi, log_lo = log_ndtr(hi), log_ndtr(lo)
    gap = np.minimum(log_lo - log_hi, -1e-300)  # < 0; a zero-width interval has no mass
    return np.where(b > a, log_hi + np.log(-np.expm1(gap)), -np.inf)


def _trapezoid(nodes: np.ndarray) -> np.ndarray:
    """Trapezoid weights of nodes over [nodes[0], nodes[-1]], normalized to sum 1 (a uniform prior)."""
    h = np.diff(nodes)
    w = np.zeros(nodes.size)
    w[:-1] += h / 2
    w[1:] += h / 2
    return w / w.sum()


def _box(theta: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(low, high) (points, 4) of the prior box at each point: ln v's bounds move with ln T."""
    low_v, high_v = velocity_bounds(theta[:, 0])
    low = np.column_stack([np.full_like(low_v, LOG_BOUNDS[0, 0]), low_v,
                           np.full_like(low_v, LOG_BOUNDS[2, 0]), np.full_like(low_v, LOG_BOUNDS[3, 0])])
    high = np.column_stack([np.full_like(high_v, LOG_BOUNDS[0, 1]), np.maximum(high_v, low_v),
                            np.full_like(high_v, LOG_BOUNDS[2, 1]), np.full_like(high_v, LOG_BOUNDS[3, 1])])
    return low, high


def laplace_mass(ev: Evaluation, theta: np.ndarray, free: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(ln of the posterior mass over each point's free coordinates by Laplace's method at theta,
    each coordinate's Gaussian cut by the box independently; the sds (points, 4), 0 where held).
    A flat coordinate gets a curvature of LAPLACE_FLOOR / width^2 (a sd of 10 box widths)."""
    m = free.astype(float)
    floor = LAPLACE_FLOOR / (LOG_BOUNDS[:, 1] - LOG_BOUNDS[:, 0]) ** 2
    eye = np.eye(4)
    inner = (ev.information + np.diag(floor)) * m[:, :, None] * m[:, None, :] + eye * (1.0 - m)[:, None, :]
    _, log_det = np.linalg.slogdet(inner)
    sd = np.sqrt(np.maximum(np.diagonal(np.linalg.inv(inner), axis1=1, axis2=2), 1e-300)) * m
    low, high = _box(theta)
    scale = np.where(free, sd, 1.0)
    cut = np.where(free, _log_diff_ndtr((low - theta) / scale, (high - theta) / scale), 0.0)
    return ev.log_post + 0.5 * (m.sum(axis=1) * math.log(2 * math.pi) - log_det) + cut.sum(axis=1), sd


def edge_mass(window: "Window", arena: np.ndarray, theta: np.ndarray, sd: np.ndarray,
              coords: tuple[int, ...]) -> np.ndarray:
    """ln of the posterior mass over coords (the others held at theta) by a Gauss-Legendre product
    of EDGE_NODES nodes a coordinate over [z - EDGE_SPAN_SD sd, z + EDGE_SPAN_SD sd] cut to the box:
    where a coordinate's peak leans on the box's edge Laplace's Gaussian is not the posterior."""
    nodes, weights = np.polynomial.legendre.leggauss(EDGE_NODES)
    low, high = _box(theta)
    a = np.maximum(low[:, coords], theta[:, coords] - EDGE_SPAN_SD * sd[:, coords])
    b = np.minimum(high[:, coords], theta[:, coords] + EDGE_SPAN_SD * sd[:, coords])
    grids = np.meshgrid(*[np.arange(EDGE_NODES)] * len(coords), indexing="ij")
    index = np.stack([g.ravel() for g in grids], axis=1)  # (combinations, coords)
    points = np.repeat(theta, index.shape[0], axis=0)
    half = 0.5 * (b - a)
    for j, k in enumerate(coords):
        points[:, k] = (0.5 * (a[:, j] + b[:, j]))[:, None].repeat(index.shape[0], 1).ravel() \
            + (half[:, j][:, None] * nodes[index[:, j]][None, :]).ravel()
    log_w = np.log(np.maximum(np.prod(half[:, None, :] * weights[index][None, :, :], axis=2), 1e-300))  # (points, comb)
    lp = window.log_posterior(np.repeat(arena, index.shape[0]), points).reshape(theta.shape[0], -1) + log_w
    top = lp.max(axis=1)
    return top + np.log(np.exp(lp - top[:, None]).sum(axis=1))


@dataclass(frozen=True)
class Peak:
    arena: int
    theta: np.ndarray
    cov: np.ndarray
    log_post: float
    log_evidence: float
    cells: np.ndarray


def _peaks(window: Window, arena: np.ndarray, theta: np.ndarray) -> list[Peak]:
    """Each arena's peak: its seeds fitted, the highest kept, with its Laplace evidence (truncated
    by the box)."""
    free = np.ones((arena.size, 4), bool)
    theta, ev, _ = window.ascend(arena, theta.copy(), free, dampings=DAMPINGS)
    evidence, _ = laplace_mass(ev, theta, free)
    peaks = []
    for k in range(arena.size):
        cov = masked_inverse(ev.information[k:k + 1], free[k:k + 1])[0]
        if np.all(np.isfinite(cov)) and np.all(np.diag(cov) > 0):
            peaks.append(Peak(int(arena[k]), theta[k], cov, float(ev.log_post[k]), float(evidence[k]), ev.cells[k]))
    # one peak an arena, its seeds' highest: the quadrature about it spans the ozone branches
    return [max((p for p in peaks if p.arena == a), key=lambda p: p.log_post) for a in sorted({p.arena for p in peaks})]


def _ridge_x(peak: Peak, half_width_sd: float, profile=None) -> np.ndarray:
    """RIDGE_POINTS ln T values over x* -/+ half_width_sd of the peak's sds, cut to the box, and x*;
    widened to the span of the coarse lattice's ln T profile within PROFILE_DROP nats of its best
    (the Fisher sd at a peak is no guide where the posterior is far from Gaussian)."""
    sd_x, x0 = math.sqrt(peak.cov[0, 0]), float(peak.theta[0])
    low, high = x0 - half_width_sd * sd_x, x0 + half_width_sd * sd_x
    # the coarse profile is a guide only where the peak's information is singular in the atmosphere
    # (a dim window); on a bright one its coarse atmospheres' misfit, not the posterior, sets its width
    singular = np.any(np.sqrt(np.diag(peak.cov))[2:] >= (LOG_BOUNDS[2:, 1] - LOG_BOUNDS[2:, 0]) / 4)
    if profile is not None and singular:
        x, best, _ = profile
        near = x[best >= best.max() - PROFILE_DROP]
        low, high = min(low, float(near.min())), max(high, float(near.max()))
    low, high = max(LOG_BOUNDS[0, 0], low), min(LOG_BOUNDS[0, 1], high)
    return np.union1d(np.linspace(low, high, RIDGE_POINTS), [x0])


def _lattice(peak: Peak, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, bool]:
    """A peak's (ln T, ozone) lattice at ln T values x: points theta, their ozone weights, their ln T
    index, and whether ozone is integrated on the lattice. At each x, OZONE_POINTS ozone values over
    the conditional mean -/+ OZONE_HALF_WIDTH_SD conditional sds of the peak's Gaussian (cut to the
    prior), trapezoid weights in ppb; where that sd is below LATTICE_OZONE_SD_PPB (a bright window
    pins ozone: one Gaussian branch), one ozone value, weight 1, and ozone joins the Laplace
    coordinates. (ln v, ln V) start at their conditional means given (ln T, ozone)."""
    cov, centre = peak.cov, peak.theta
    x0 = float(centre[0])
    o_mean = centre[2] + cov[2, 0] / cov[0, 0] * (x - x0)
    o_sd = math.sqrt(max(cov[2, 2] - cov[2, 0] ** 2 / cov[0, 0], 1e-12))
    lattice = o_sd >= LATTICE_OZONE_SD_PPB
    n_o = OZONE_POINTS if lattice else 1
    if lattice:  # the span 2 OZONE_HALF_WIDTH_SD sds wide (all of the prior if wider), moved into the prior
        span = min(2 * OZONE_HALF_WIDTH_SD * o_sd, LOG_BOUNDS[2, 1] - LOG_BOUNDS[2, 0])
        o_low = np.clip(o_mean - span / 2, LOG_BOUNDS[2, 0], LOG_BOUNDS[2, 1] - span)
        o_high = o_low + span
        o = o_low[:, None] + (o_high - o_low)[:, None] * np.linspace(0.0, 1.0, n_o)[None, :]  # (x, ozone)
        trapezoid = np.full(n_o, 1.0 / (n_o - 1))
        trapezoid[[0, -1]] /= 2
        weights = (o_high - o_low)[:, None] * trapezoid[None, :]
    else:
        o, weights = np.clip(o_mean, *LOG_BOUNDS[2])[:, None], np.ones((x.size, 1))
    xo = np.column_stack([np.repeat(x, n_o), o.ravel()]) - np.array([x0, centre[2]])
    given = np.ix_([0, 2], [0, 2])
    slope = np.linalg.solve(cov[given], cov[np.ix_([0, 2], [1, 3])]).T  # (ln v, ln V) per unit (ln T, o)
    rest = centre[[1, 3]] + xo @ slope.T
    theta = np.column_stack([xo[:, 0] + x0, rest[:, 0], xo[:, 1] + centre[2], rest[:, 1]])
    return clip_to_box(theta, hold_tti=True), weights.ravel(), np.repeat(np.arange(x.size), n_o), lattice


def _ridges(window: Window, peaks: list[Peak]) -> list[tuple[np.ndarray, np.ndarray, bool]]:
    """Per peak: (ln T points, log density, whether the box cuts it where it still has mass) of its
    ln T marginal: on each peak's (ln T, ozone) lattice (_lattice) the log posterior maximized over
    (ln v, ln V), plus its Laplace term there, truncated by the box, summed over ozone (trapezoid);
    all peaks' points at once. Rounds (at most RIDGE_ROUNDS) add points where the ridge is not yet
    resolved: beyond an end still above RIDGE_DROP below the top, inside the box (twice as wide),
    and between neighbours whose log densities differ by more than RIDGE_RESOLVE nats with mass."""
    x_new = {k: _ridge_x(peak, RIDGE_HALF_WIDTH_SD, window.profiles.get(peak.arena)) for k, peak in enumerate(peaks)}
    widths = {k: RIDGE_HALF_WIDTH_SD for k in x_new}
    known = {k: (np.zeros(0), np.zeros(0)) for k in x_new}
    for _ in range(RIDGE_ROUNDS):
        todo = [k for k, x in x_new.items() if x.size]
        if not todo:
            break
        lattices = {k: _lattice(peaks[k], x_new[k]) for k in todo}
        theta = np.concatenate([lattices[k][0] for k in todo])
        arena = np.concatenate([np.full(lattices[k][0].shape[0], peaks[k].arena) for k in todo])
        free = np.concatenate([np.tile([False, True, not lattices[k][3], True], (lattices[k][0].shape[0], 1))
                               for k in todo])
        theta = window.better_start(arena, theta, free)
        theta, ev, _ = window.ascend(arena, theta, free, RIDGE_FITS)
        density, sd = laplace_mass(ev, theta, free)
        low, high = _box(theta)
        leaning = np.any(free[:, [1, 3]] & ((theta[:, [1, 3]] - low[:, [1, 3]] < EDGE_SD * sd[:, [1, 3]])
                                             | (high[:, [1, 3]] - theta[:, [1, 3]] < EDGE_SD * sd[:, [1, 3]])), axis=1)
        owner = np.concatenate([np.full(lattices[k][0].shape[0], k) for k in todo])
        tops = {k: float(density[owner == k].max()) for k in todo}
        matters = density >= np.array([tops[k] for k in owner]) - RIDGE_DROP - 3.0  # the tails carry no mass
        for on_lattice in (True, False):  # quadrature over (ln v, ln V), and ozone too where it is a Laplace coordinate
            pick = np.flatnonzero(leaning & matters & (free[:, 2] != on_lattice))
            if pick.size:
                density[pick] = edge_mass(window, arena[pick], theta[pick], sd[pick], (1, 3) if on_lattice else (1, 2, 3))
        start = 0
        for k in todo:
            _, weights, index, _ = lattices[k]
            part = density[start:start + weights.size] + np.log(np.maximum(weights, 1e-300))
            start += weights.size
            f = np.full(x_new[k].size, -np.inf)
            np.logaddexp.at(f, index, part)
            x_all, f_all = np.concatenate([known[k][0], x_new[k]]), np.concatenate([known[k][1], f])
            keep = np.isfinite(f_all)  # a point where the box holds no velocity carries no mass
            known[k] = _distinct(x_all[keep], f_all[keep])
        for k in todo:
            x, f = known[k]
            if x.size < 2:
                x_new[k] = np.zeros(0)
                continue
            top = float(f.max())
            grow = []
            if f[0] > top - RIDGE_DROP and x[0] > LOG_BOUNDS[0, 0] + 1e-9 or \
                    f[-1] > top - RIDGE_DROP and x[-1] < LOG_BOUNDS[0, 1] - 1e-9:
                widths[k] *= 2
                wider = _ridge_x(peaks[k], widths[k], window.profiles.get(peaks[k].arena))
                grow.append(wider[(wider < x[0] - 1e-9) | (wider > x[-1] + 1e-9)])
            coarse = (np.abs(np.diff(f)) > RIDGE_RESOLVE) & (np.maximum(f[1:], f[:-1]) > top - RIDGE_DROP)
            grow.append(0.5 * (x[1:] + x[:-1])[coarse])
            x_new[k] = np.concatenate(grow)
    out = []
    for k in range(len(peaks)):
        x, f = known[k]
        top = float(f.max(initial=-np.inf))
        out.append((x, f, bool(f[0] > top - RIDGE_DROP and x[0] <= LOG_BOUNDS[0, 0] + 1e-9
                               or f[-1] > top - RIDGE_DROP and x[-1] >= LOG_BOUNDS[0, 1] - 1e-9)))
    return out


def _distinct(x: np.ndarray, f: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Ridge points (x, log density) sorted by x, points within X_DISTINCT of each other merged into
    the one of highest density: each is a maximum over the other coordinates, so the higher is the
    better one, and the interpolation between them needs x strictly increasing."""
    if x.size == 0:
        return x, f
    order = np.argsort(x, kind="stable")
    x, f = x[order], f[order]
    starts = np.flatnonzero(np.r_[True, np.diff(x) > X_DISTINCT])
    return x[starts], np.maximum.reduceat(f, starts)


@lru_cache(maxsize=12)
def coarse_lattice(model: ContinuousStreamModel, mode: str) -> CoarseLattice:
    """The seeds' lattice of a model and mode, built once (a fraction of a second)."""
    return CoarseLattice(model, mode)


def estimate(method: str, mode: str, counts: np.ndarray, model: ContinuousStreamModel | None = None,
             fault: str = "") -> Estimate:
    """TTI (s from the window's end) from the mode's cell counts (n_bins x cells, flattened), with
    the atmosphere marginalized (module docstring). fault: a stream fault to carry (STREAM_FAULT)."""
    start = time.process_time()
    model = model or continuous_stream_model()
    counts = np.asarray(counts, dtype=float)
    if counts.sum() <= 0:
        return invalid(method, Status.NO_SIGNAL, "no counts in the usable streams: nothing to estimate"
                       + (f" ({fault})" if fault else ""))
    lattice = coarse_lattice(model, mode)
    score, intensity = lattice.scores(counts)
    coarse = lattice.quadrature(score)
    if coarse is not None:
        knots, cdf, top = coarse
        return _finish(method, counts, knots, cdf, int(lattice.arena[top]), lattice.theta[top],
                       np.exp(lattice.log_p[top].astype(float)), float(np.exp(lattice.log_total[top])), intensity,
                       False, 1, 0, fault, start)
    arena, theta = lattice.seeds(score)
    window = Window(model, mode, counts, intensity)
    window.profiles = {a: lattice.profile(score, a) for a in range(len(ARENAS))}
    peaks = _peaks(window, arena, theta)
    if not peaks:
        return invalid(method, Status.SINGULAR, "the information is singular at every arena's peak")
    best = max(peaks, key=lambda p: p.log_evidence)
    ridges = [r for r in _ridges(window, peaks) if r[0].size >= 2]
    if not ridges:
        return invalid(method, Status.SINGULAR, "no ridge holds posterior mass inside the box")
    grid = np.linspace(min(x[0] for x, _, _ in ridges), max(x[-1] for x, _, _ in ridges), GRID_POINTS)
    top = max(float(f.max()) for _, f, _ in ridges)
    density = np.zeros_like(grid)
    for x, f, _ in ridges:
        inside = (grid >= x[0]) & (grid <= x[-1])
        density[inside] += np.exp(PchipInterpolator(x, f - top)(grid[inside]))
    cdf = np.concatenate([[0.0], np.cumsum(0.5 * (density[1:] + density[:-1]) * np.diff(grid))])
    if not cdf[-1] > 0:
        return invalid(method, Status.SINGULAR, "the ridge holds no posterior mass")
    h = best.cells
    weighty = [cut for _, f, cut in ridges if f.max() >= top - ARENA_CUT]  # arenas with mass: the bound, the count
    at_bound = any(weighty) or not intensity
    return _finish(method, counts, grid, cdf / cdf[-1], best.arena, best.theta, h / h.sum(), float(h.sum()), intensity,
                   at_bound, len(weighty), window.evaluations, fault, start)


def _finish(method: str, counts: np.ndarray, knots: np.ndarray, cdf: np.ndarray, arena: int, theta: np.ndarray,
            p: np.ndarray, total: float, intensity: bool, at_bound: bool, n_peaks: int, evaluations: int, fault: str,
            start: float) -> Estimate:
    """The Estimate of a ln T posterior (knots, CDF) and its best point (arena, theta, the cells'
    probabilities p and sum of means per mW/sr there)."""
    mean, sd, lower, upper, confidence = log_tti_summary(knots, cdf)
    x, y, o, s = theta
    n = float(counts.sum())
    deviance = 2.0 * float(np.sum(xlogy(counts, counts / n) - counts * np.log(np.maximum(p, P_FLOOR))))
    message = (f"continuous atmosphere: O3 {o:.1f} ppb, V {math.exp(s):.1f} km, {ARENAS[arena]}"
               + (f" ({n_peaks} arena peaks)" if n_peaks > 1 else ""))
    if not intensity:
        message += f"; the total needs an intensity outside the prior {INTENSITY_PRIOR_MW_SR} mW/sr"
    estimate = Estimate(
        method=method, status=Status.AT_BOUND if at_bound or not intensity else Status.OK, message=message,
        tti_s=mean, range_m=math.exp(x + y), velocity_mps=math.exp(y), intensity_mw_sr=n / total,
        atmosphere_index=-1, iterations=int(evaluations), standard_error_s=sd, interval_lower_s=lower,
        interval_upper_s=upper, interval_level=INTERVAL_LEVEL, confidence=confidence,
        confidence_kind=ConfidenceKind.POSTERIOR_20PCT, fit_cost=deviance)
    if fault:
        estimate = replace(estimate, status=Status.STREAM_FAULT, message=f"{fault}; {message}")
    # fitted: ln T, ln v, ozone, ln V, the arena and the intensity (the multinomial's total)
    return check_fit(estimate, counts, 6, CONTINUOUS_PRECISION).with_compute_time(time.process_time() - start)
