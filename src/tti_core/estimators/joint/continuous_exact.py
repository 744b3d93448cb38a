"""The joint estimator with a continuous atmosphere ("joint/continuous_exact"), beside joint/poisson.

Why. joint/poisson marginalizes over the 27 preset atmospheres. Bright windows pin the
atmosphere far more finely than the presets' spacing (at 1.6 million counts the Fisher sd of
ozone is 0.4 ppb and of ln visibility 0.015, against preset steps of 30 ppb and a factor 2.2),
so off the presets its posterior sits on the nearest preset's TTI with a width that ignores the
misfit (docs/joint_tracker.md: off-grid 90 % coverage 0.60). A denser preset lattice does not
help (measured: 243 atmospheres, coverage 0.72 at 9x the cost).

Prior: two parts. With mass PRESET_PRIOR_MASS the atmosphere is one of the 27 presets (equally
likely): joint/poisson's model. Otherwise ozone is uniform over OZONE_PRIOR_PPB, ln visibility
uniform over VISIBILITY_PRIOR_KM, and the arena one of the four (urban too). Range and velocity:
uniform over the canonical box, as joint/poisson; ln J uniform (joint/poisson's intensity-range
term is not applied to the continuous part). The data choose between the parts by their
evidence: on a preset the continuous part pays an Occam factor (its prior volume over the
posterior's) and the preset part keeps joint/poisson's precision; off the presets the preset
part's misfit (tens of nats on bright windows) hands the posterior to the continuous part.

Continuous part. The same likelihood (four disjoint annuli per 10 Hz bin, poisson.py) with ozone o
(ppb) and ln visibility s as parameters per arena; the means J h(T, v; o, s, arena) come from
the exact physics (signal_model: the scattering table of that atmosphere, about 4 ms each) on a
linearization that is refreshed:

1. Seeds: joint/poisson's posterior. The SEEDS most probable presets with mass start a fit each
   at their best cell (T, v, the preset's o, s, its arena); every other arena (urban has no
   presets) starts at the overall best cell: the posterior can have peaks a few nats apart in
   different arenas, and the preset lattice may hold only one of them. Seeds that reach one peak
   count once; a fit within an sd of its peak and more than MASS_CUT + FLOOR_MARGIN below the
   best peak so far is dropped.
2. Outer step: the annulus tables of (o0, s0), (o0 + do, s0) and (o0, s0 + ds); ln h is taken
   linear in (o, s) about (o0, s0) (ozone acts through an exponential attenuation).
3. Inner: Fisher scoring with a backtracking line search on the log posterior in
   (ln J, ln T, ln v, o, s) of that model; the tables are rebuilt at the new (o, s) until the
   linearization point moves by less than SEARCH_TOLERANCE_SD posterior sds; the peaks with mass
   go on to OUTER_TOLERANCE_SD.
4. Ridge: each peak with mass is followed along ln T (steps of RIDGE_STEP_SD of its Laplace
   sd) until its density is RIDGE_DROP nats down or the box ends; at each point the log posterior
   is maximized over (ln J, ln v, o, s) and given its Laplace term in them and the box's cut in
   ln v, ozone and ln V (each a Gaussian's mass inside its bounds). The ln T density is
   interpolated between the points (PCHIP in log density) and integrated for the evidence.
   Against one Gaussian per peak (measured on every third case of thesis-small and offgrid,
   before the cut in ozone and ln V, bench/preset_prior_sweep.py): pooled rms 1.14 -> 0.96 s and
   1.22 -> 1.09 s, ZMS 0.77 -> 0.95 and 1.37 -> 1.28, coverage 92.7 -> 90.2 % and 88.0 -> 87.8 %,
   at about 2.2 times the table builds.

The TTI posterior is the mixture of the two parts' ln T marginals (mean, sd, 90 % equal-tailed
interval, P(|TTI - tti| <= 0.2 tti)); the message gives P(a preset atmosphere) and the fitted
atmosphere. Where no continuous peak is found (singular information) the preset part is used
alone, as the message says. Cost: about 200 table builds (at most about 510), 1.1 s a window at
the median (bench/bench_joint_exact.py); joint/poisson stays the real-time estimator.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, replace
from functools import lru_cache

import numpy as np
from scipy.interpolate import PchipInterpolator
from scipy.special import gammaln, ndtr

from tti_core.estimate import INTERVAL_LEVEL, ConfidenceKind, Estimate, Status, invalid, log_tti_summary
from tti_core.estimators.likelihood import PRESET_PRECISION, check_fit
from tti_core.physics import constants as c
from tti_core.physics.atmosphere import N_PRESETS, Atmosphere, preset
from tti_core.validation import check_range

from tti_core.streams.annuli import ANNULUS_RADII_DEG

from .model import JointModel, default_model, tables_from_models
from .poisson import stream_cells, summarize
from .posterior import MASS_CUT, Cells, marginal_cdf, posterior_cells

METHOD = "joint/continuous_exact"
#: Ozone prior [ppb]: the published boundary-layer range 5-150 ppb (physics-notes 1.2: smog
#: episodes reach 100-150) from 0.
OZONE_PRIOR_PPB = (0.0, 150.0)
#: Visibility prior [km]: the LOWTRAN haze levels 5-50 km (physics-notes) widened to 3 km (the
#: haziest air whose scattering table reaches the window's 6.7 km) and 100 km.
VISIBILITY_PRIOR_KM = (3.0, 100.0)
ARENAS = tuple(c.AEROSOL_MODELS)
PRESET_ARENAS = ("rural", "desert", "maritime")  # preset n is arena PRESET_ARENAS[(n - 1) // 9]
#: Annulus tables span (m): the window's ranges, 100 m at its end to 4500 + 1100 * 2 m at its start.
TABLE_SPAN_M = (50.0, 8000.0)
STEP_OZONE_PPB, STEP_LOG_VISIBILITY = 1.0, 0.01  # the linearization's finite differences
STEP_LOG_XY = 1e-4  # central differences in ln T and ln v
SEED_MASS = 1e-3  # a preset atmosphere with less posterior mass seeds no fit
SEEDS = 2  # at most this many presets seed fits (4 gave the same coverage on X1, 1.5x slower)
FLOOR_MARGIN = 10.0  # nats: a fit near its peak is dropped this far below the best peak minus MASS_CUT
OUTER_STEPS, INNER_STEPS, HALVINGS = 10, 25, 8
#: Linearization point within this many sds of the peak: SEARCH for every seed, OUTER for the
#: peaks with mass (at 0.1 sd a noiseless bright window kept a 0.4 sd bias; at 0.02 none).
SEARCH_TOLERANCE_SD, OUTER_TOLERANCE_SD, INNER_TOLERANCE_SD = 0.1, 0.02, 0.01
#: Largest inner step per coordinate (ln J, ln T, ln v, ppb, ln V): keeps the linearization honest.
MAX_STEP = np.array([1.0, 0.15, 0.3, 15.0, 0.3])
GRID_POINTS = 4001  # ln T grid of the mixture's marginal (14 sds: 0.0035 sd a step)
#: Prior mass on the 27 preset atmospheres (the rest: uniform over the continuous box, 4 arenas).
PRESET_PRIOR_MASS = 0.5
_PRIOR_GRADIENT = np.array([0.0, 1.0, 2.0, 0.0, 0.0])
ALL = np.arange(5)
AT_TTI = np.array([0, 2, 3, 4])  # the parameters a ridge point maximizes over at its ln T
#: Ridge points (ridge_marginal): ln T steps in Laplace sds, the drop in nats that ends the ridge,
#: points a side at most, and the (o, s) move in sds that rebuilds the linearization.
RIDGE_STEP_SD, RIDGE_DROP, RIDGE_POINTS, RIDGE_TOLERANCE_SD = 0.75, 9.0, 12, 0.5  # density T v^2 in (ln T, ln v)


@dataclass(frozen=True)
class Peak:
    """One arena's Laplace component: parameters (ln J, ln T, ln v, o ppb, ln V), covariance,
    log evidence, log posterior and deviance at the peak, and the linearization it was found on."""

    arena: str
    params: np.ndarray
    cov: np.ndarray
    log_evidence: float
    log_post: float
    deviance: float
    linearization: Linearization


@dataclass(frozen=True)
class Linearization:
    """Three atmospheres' tables about centre (ozone ppb, ln V), steps (do, ds) to the other two."""

    joint: JointModel
    centre: tuple[float, float]
    steps: tuple[float, float]


class ContinuousModel:
    """The physics of one AOA for any (ozone, visibility, arena), and the preset model that seeds it."""

    def __init__(self, azimuth_deg: float = 0.0, elevation_deg: float = 0.0, n_pixels: int = 128):
        from tti_core.physics.imager import Imager
        from tti_core.streams.signal_model import SignalModel

        self.presets: JointModel = default_model(azimuth_deg, elevation_deg)
        self.base = SignalModel(preset(5), math.radians(azimuth_deg), math.radians(elevation_deg),
                                ring_radii_deg=ANNULUS_RADII_DEG, imager=Imager(n_pixels=n_pixels, frame_period_s=0.01),
                                n_pixels=n_pixels)
        self.log_vis_box = (math.log(VISIBILITY_PRIOR_KM[0]), math.log(VISIBILITY_PRIOR_KM[1]))
        self.tables_built = 0  # annulus tables built so far (about 4 ms each, 5.8 with the fit around them)
        #: ln of the continuous prior's volume: ozone span x ln-visibility span x arenas
        self.log_atmosphere_volume = math.log((OZONE_PRIOR_PPB[1] - OZONE_PRIOR_PPB[0])
                                              * (self.log_vis_box[1] - self.log_vis_box[0]) * len(ARENAS))

    def linearization(self, phi: np.ndarray, arena: str) -> Linearization:
        """The tables of (o, s), (o + do, s) and (o, s + ds) at phi's atmosphere, steps inward."""
        ozone_ppb, log_vis = float(phi[3]), float(phi[4])
        do = STEP_OZONE_PPB if ozone_ppb + STEP_OZONE_PPB <= OZONE_PRIOR_PPB[1] else -STEP_OZONE_PPB
        ds = STEP_LOG_VISIBILITY if log_vis + STEP_LOG_VISIBILITY <= self.log_vis_box[1] else -STEP_LOG_VISIBILITY
        self.tables_built += 3
        models = [self.base.with_atmosphere(Atmosphere(o, math.exp(s), arena))
                  for o, s in ((ozone_ppb, log_vis), (ozone_ppb + do, log_vis), (ozone_ppb, log_vis + ds))]
        joint = JointModel(tables_from_models(models, (0, 1, 2), TABLE_SPAN_M), self.presets.n_bins,
                           self.presets.bin_s, self.presets.range_bounds_m, self.presets.velocity_bounds_mps)
        return Linearization(joint, (ozone_ppb, log_vis), (do, ds))


@lru_cache(maxsize=8)
def continuous_model(azimuth_deg: float = 0.0, elevation_deg: float = 0.0) -> ContinuousModel:
    """The ContinuousModel of one AOA (deg), built once (its preset model: a few seconds)."""
    return ContinuousModel(float(azimuth_deg), float(elevation_deg))


def _clip(model: ContinuousModel, phi: np.ndarray, hold_tti: bool = False) -> np.ndarray:
    """phi moved into the prior box (range and velocity, ozone, ln visibility); with hold_tti, ln v
    alone moves (into the velocities the box allows at phi's ln T)."""
    out = phi.copy()
    out[3] = np.clip(out[3], *OZONE_PRIOR_PPB)
    out[4] = np.clip(out[4], *model.log_vis_box)
    if hold_tti:
        out[2] = np.clip(out[2], *_velocity_bounds(model.presets, out[1]))
    else:
        x, y = model.presets.clip_to_box(np.array([out[1]]), np.array([out[2]]))
        out[1], out[2] = x[0], y[0]
    return out


def _velocity_bounds(box: JointModel, log_tti):
    """(low, high) ln v inside the range-velocity box at ln T (empty where low > high)."""
    (r0, r1), (v0, v1) = box.log_range_bounds, box.log_velocity_bounds
    return np.maximum(v0, r0 - log_tti), np.minimum(v1, r1 - log_tti)


def log_box_mass(model: ContinuousModel, phi: np.ndarray, sd: np.ndarray) -> float:
    """ln of the mass inside the prior box (ln v at phi's ln T, ozone, ln V) of independent
    Gaussians about phi's (ln v, o, s) with those sds: a ridge point's Laplace term, truncated
    (one coordinate at a time: their correlation is left out)."""
    low, high = np.array([_velocity_bounds(model.presets, phi[1]), OZONE_PRIOR_PPB, model.log_vis_box]).T
    inside = np.prod(ndtr((high - phi[2:]) / sd) - ndtr((low - phi[2:]) / sd))
    return math.log(max(float(inside), 1e-300))


def _evaluate(lin: Linearization, mode: str, counts, phi) -> tuple[float, np.ndarray, np.ndarray, np.ndarray]:
    """(log posterior, gradient, Fisher information, means) of the linearized model at phi."""
    log_j, x, y, o, s = phi
    e = STEP_LOG_XY
    xs = np.array([x, x + e, x - e, x, x])
    ys = np.array([y, y, y, y + e, y - e])
    (do, ds), (o0, s0) = lin.steps, lin.centre
    h = lin.joint.templates(mode, np.repeat(np.arange(3), 5), np.tile(xs, 3), np.tile(ys, 3)).reshape(3, 5, -1)
    log_h = np.log(np.maximum(h, 1e-300))
    slope_o, slope_s = (log_h[1] - log_h[0]) / do, (log_h[2] - log_h[0]) / ds
    log_mu = log_j + log_h[0] + (o - o0) * slope_o + (s - s0) * slope_s  # (5 points, cells)
    mu = np.exp(log_mu)
    jac = np.stack([mu[0], (mu[1] - mu[2]) / (2 * e), (mu[3] - mu[4]) / (2 * e), mu[0] * slope_o[0],
                    mu[0] * slope_s[0]], axis=1)
    m = np.maximum(mu[0], 1e-300)
    log_post = float(counts @ np.log(m) - mu[0].sum()) + x + 2.0 * y
    gradient = jac.T @ (counts / m - 1.0) + _PRIOR_GRADIENT
    information = jac.T @ (jac / m[:, None])
    return log_post, gradient, information, mu[0]


def _fit(model: ContinuousModel, mode: str, counts: np.ndarray, arena: str, phi: np.ndarray, tolerance_sd: float,
         floor: float | None = None, others: tuple = ()) -> Peak | None:
    """One arena's peak from phi, the linearization point within tolerance_sd sds of it (module
    docstring), or None: the information is singular, or near its peak the fit is below floor
    (another peak's log posterior minus MASS_CUT + FLOOR_MARGIN) or within an sd of one of others."""
    for _ in range(OUTER_STEPS):
        lin = model.linearization(phi, arena)
        ascent = _ascend(model, lin, mode, counts, phi, ALL)
        if ascent is None:
            return None
        phi, evaluation = ascent
        f, _, info, _ = evaluation
        sd = np.sqrt(np.diag(np.linalg.inv(info)))
        moved = np.abs(phi[3:] - np.array(lin.centre))
        if np.all(moved < tolerance_sd * sd[3:]):
            break  # the linearization point is the peak's: its information stands
        if np.all(moved < sd[3:]):  # near its peak
            if floor is not None and f < floor:
                return None  # far below another peak: carries no mass
            if any(q.arena == arena and _close(phi, q.params, sd, 1.0) for q in others):
                return None  # another seed's peak
    else:  # not converged in OUTER_STEPS: the information of a linearization at the last point
        lin = model.linearization(phi, arena)
        evaluation = _evaluate(lin, mode, counts, phi)
    f, _, info, mu = evaluation
    cov = np.linalg.inv(info)
    sign, log_det = np.linalg.slogdet(2 * np.pi * cov)
    if sign <= 0:
        return None
    deviance = 2.0 * float(np.sum(counts * np.log(np.maximum(counts, 1e-300) / np.maximum(mu, 1e-300)) - counts + mu))
    log_evidence = f + 0.5 * log_det  # the constant -sum ln n! is left out, as in preset_marginal
    return Peak(arena, phi, cov, log_evidence, f, deviance, lin)


def _ascend(model: ContinuousModel, lin: Linearization, mode: str, counts, phi: np.ndarray,
            free: np.ndarray) -> tuple[np.ndarray, tuple] | None:
    """Fisher scoring with backtracking on the linearized log posterior over the parameters free
    (the others held; ln T held: ln v kept in the box at that ln T): (phi, its evaluation), or
    None where the information is singular."""
    evaluation = _evaluate(lin, mode, counts, phi)
    hold_tti = 1 not in free
    for _ in range(INNER_STEPS):
        f, grad, info, _ = evaluation
        try:
            cov = np.linalg.inv(info[np.ix_(free, free)])
        except np.linalg.LinAlgError:
            return None
        step = np.zeros_like(phi)
        step[free] = cov @ grad[free]
        sd = np.sqrt(np.maximum(np.diag(cov), 1e-300))
        if np.all(np.abs(step[free]) < INNER_TOLERANCE_SD * sd):
            break
        step *= min(1.0, float(np.min(MAX_STEP / np.maximum(np.abs(step), 1e-300))))
        for _ in range(HALVINGS):
            trial = _clip(model, phi + step, hold_tti)
            g = _evaluate(lin, mode, counts, trial)
            if g[0] >= f:
                phi, evaluation = trial, g
                break
            step /= 2
        else:
            break
    return phi, evaluation


def _close(a: np.ndarray, b: np.ndarray, sd: np.ndarray, within: float) -> bool:
    """Whether parameters a and b are within `within` sds apart in ln T, ozone and ln V."""
    return bool(np.all(np.abs(a - b)[[1, 3, 4]] < within * sd[[1, 3, 4]]))


def _same(a: Peak, b: Peak) -> bool:
    """Whether two fits reached one peak: same arena, within half an sd in ln T, ozone and ln V."""
    return a.arena == b.arena and _close(a.params, b.params, np.sqrt(np.diag(a.cov)), 0.5)


def _seeds(model: ContinuousModel, mode: str, counts: np.ndarray):
    """(arena, phi) starts from joint/poisson's posterior, and its cells."""
    cells, _, _ = posterior_cells(model.presets, mode, counts)
    labels = model.presets.tables.labels[cells.atm]
    seeds = []

    def start(i: int, arena: str, ozone: float, visibility: float):
        h = model.presets.templates(mode, cells.atm[[i]], cells.x[[i]], cells.y[[i]])[0]
        return arena, np.array([math.log(counts.sum() / h.sum()), cells.x[i], cells.y[i], ozone, math.log(visibility)])

    top = int(np.argmax(cells.log_post))
    atm_mass = np.bincount(cells.atm, weights=cells.weights, minlength=model.presets.tables.n_atmospheres)
    for k in np.argsort(-atm_mass)[:SEEDS]:  # the most probable atmospheres first
        if atm_mass[k] < SEED_MASS:
            break
        mine = np.flatnonzero(cells.atm == k)
        i = int(mine[np.argmax(cells.log_post[mine])])
        p = preset(int(labels[i]))
        seeds.append(start(i, PRESET_ARENAS[(int(labels[i]) - 1) // 9], p.ozone_ppb, p.visibility_km))
    best = preset(int(labels[top]))
    for arena in ARENAS:  # every arena is fitted: modes a few nats apart sit in different arenas
        if all(a != arena for a, _ in seeds):
            seeds.append(start(top, arena, best.ozone_ppb, best.visibility_km))
    return seeds, cells


def _ridge(model: ContinuousModel, mode: str, counts, peak: Peak) -> tuple[np.ndarray, np.ndarray]:
    """(ln T points, log density) of a peak's ln T marginal along its ridge: at each ln T the log
    posterior maximized over (ln J, ln v, o, s), plus its Laplace term in them and the log of the
    Gaussian's mass inside the box there (log_box_mass). From the peak outward in steps of
    RIDGE_STEP_SD of its Laplace sd, until RIDGE_DROP nats below the peak or the box's edge; the
    linearization is rebuilt where (o, s) move more than RIDGE_TOLERANCE_SD sds from its centre."""
    def log_density(phi, evaluation):
        info = evaluation[2][np.ix_(AT_TTI, AT_TTI)]
        cov = np.linalg.inv(info)
        sign, log_det = np.linalg.slogdet(2 * np.pi * cov)
        sd = np.sqrt(np.diag(cov))
        return evaluation[0] + 0.5 * log_det + log_box_mass(model, phi, sd[1:]), sd

    x0 = float(peak.params[1])
    step = RIDGE_STEP_SD * math.sqrt(peak.cov[1, 1])
    top, _ = log_density(peak.params, _evaluate(peak.linearization, mode, counts, peak.params))
    xs, logs = [x0], [top]
    for direction in (-1.0, 1.0):
        phi, lin = peak.params, peak.linearization
        for k in range(1, RIDGE_POINTS + 1):
            x = x0 + direction * k * step
            low, high = _velocity_bounds(model.presets, x)
            if low >= high:
                break  # the box holds no velocity at this ln T
            phi = phi.copy()
            phi[1] = x
            phi = _clip(model, phi, hold_tti=True)
            for _ in range(OUTER_STEPS):
                ascent = _ascend(model, lin, mode, counts, phi, AT_TTI)
                if ascent is None:
                    break
                phi, evaluation = ascent
                value, sd = log_density(phi, evaluation)
                if np.all(np.abs(phi[3:] - np.array(lin.centre)) < RIDGE_TOLERANCE_SD * sd[2:]):
                    break
                lin = model.linearization(phi, peak.arena)
            if ascent is None:
                break
            xs.append(x)
            logs.append(value)
            if value < top - RIDGE_DROP:
                break
    order = np.argsort(xs)
    return np.asarray(xs)[order], np.asarray(logs)[order]


def ridge_marginal(model: ContinuousModel, mode: str, counts, peaks: list[Peak]) -> tuple[np.ndarray, np.ndarray, float]:
    """(ln T grid, CDF on it, log evidence) of the mixture of the peaks' ridge densities (_ridge),
    each interpolated (PCHIP in log density) between its points and zero beyond them."""
    ridges = [_ridge(model, mode, counts, p) for p in peaks]
    grid = np.linspace(min(x[0] for x, _ in ridges), max(x[-1] for x, _ in ridges), GRID_POINTS)
    top = max(float(np.max(v)) for _, v in ridges)
    density = np.zeros_like(grid)
    for x, v in ridges:
        if x.size < 2:
            continue
        inside = (grid >= x[0]) & (grid <= x[-1])
        density[inside] += np.exp(PchipInterpolator(x, v - top)(grid[inside]))
    cdf = np.concatenate([[0.0], np.cumsum(0.5 * (density[1:] + density[:-1]) * np.diff(grid))])
    mass = float(cdf[-1])
    if mass <= 0:
        return grid, np.linspace(0.0, 1.0, grid.size), -math.inf
    return grid, cdf / mass, top + math.log(mass)


def preset_marginal(cells: Cells, counts: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """(ln T knots, CDF, log evidence) of joint/poisson's posterior, the evidence on the scale of
    Peak.log_evidence: the multinomial likelihood times Gamma(N) is the Poisson likelihood
    integrated over ln J; the 27 presets share the prior mass equally."""
    knots, cdf = marginal_cdf(cells.weights, cells.x, cells.hx)
    log_volume = cells.log_post + np.log(cells.hx * cells.hy)
    top = float(log_volume.max())
    log_evidence = top + math.log(float(np.exp(log_volume - top).sum())) + float(gammaln(counts.sum()))
    return knots, cdf, log_evidence - math.log(N_PRESETS)


def estimate_joint_continuous(rings, window, model: ContinuousModel | None = None,
                              preset_prior_mass: float = PRESET_PRIOR_MASS) -> Estimate:
    """TTI (s from the window's end) from the ring sums (n_bins, 3) and the window frames
    (n_bins * 10,), either may be None: as joint.estimate_joint (same statuses and faults), with the
    atmosphere continuous (module docstring). The message names the fitted atmosphere, or why
    joint/poisson's value is given."""
    start = time.process_time()
    parts = posterior_parts(rings, window, model)
    estimate = parts if isinstance(parts, Estimate) else parts.estimate(preset_prior_mass)
    return check_fit(estimate, stream_cells(rings, window)[1], 6, PRESET_PRECISION).with_compute_time(  # J T v O3 V arena
        time.process_time() - start)


def posterior_parts(rings, window, model: ContinuousModel | None = None) -> TwoParts | Estimate:
    """The window's posterior under each part of the prior (TwoParts: mixing them for any preset
    prior mass is cheap), or the invalid estimate where there is nothing to fit."""
    model = model or continuous_model()
    mode, counts, fault = stream_cells(rings, window, model.presets.n_bins)
    if not mode:
        return invalid(METHOD, Status.BAD_INPUT, fault)
    if counts.sum() <= 0:
        return invalid(METHOD, Status.NO_SIGNAL, "no counts in the usable streams: nothing to estimate"
                       + (f" ({fault})" if fault else ""))
    before = model.tables_built
    seeds, cells = _seeds(model, mode, counts)
    peaks: list[Peak] = []
    for arena, phi in seeds:  # the most probable arena first: its peak sets the floor of the others
        floor = max((p.log_post for p in peaks), default=None)
        peak = _fit(model, mode, counts, arena, phi, SEARCH_TOLERANCE_SD,
                    None if floor is None else floor - MASS_CUT - FLOOR_MARGIN, tuple(peaks))
        if peak is not None and not any(_same(peak, q) for q in peaks):
            peaks.append(peak)
    if peaks:  # the peaks with mass, to the final tolerance
        top = max(p.log_evidence for p in peaks)
        polished = [_fit(model, mode, counts, p.arena, p.params, OUTER_TOLERANCE_SD) if p.log_evidence >= top - MASS_CUT
                    else p for p in peaks]
        peaks = [q if q is not None else p for p, q in zip(peaks, polished)]
    continuous = ()
    if peaks:
        best = max(peaks, key=lambda p: p.log_evidence)
        kept = [p for p in peaks if p.log_evidence >= best.log_evidence - MASS_CUT]
        grid_c, cdf_c, log_c = ridge_marginal(model, mode, counts, kept)
        continuous = ((grid_c, cdf_c), log_c - model.log_atmosphere_volume, best, len(kept))
    presets = replace(summarize(model.presets, mode, counts, cells, cells.atm.size), method=METHOD,
                      iterations=model.tables_built - before)  # every table built: fits and ridges
    knots_d, cdf_d, log_d = preset_marginal(cells, counts)
    return TwoParts(presets, (knots_d, cdf_d), log_d, fault, *continuous)


@dataclass(frozen=True)
class TwoParts:
    """A window's posterior under each part of the prior: joint/poisson's summary, and each part's
    (ln T knots, CDF) and log evidence per unit of its prior mass (continuous: None where no
    peak was found); the stream fault, if any."""

    presets: Estimate
    preset_cdf: tuple[np.ndarray, np.ndarray]
    preset_log_evidence: float
    fault: str
    continuous_cdf: tuple[np.ndarray, np.ndarray] | None = None
    continuous_log_evidence: float = -math.inf
    best: Peak | None = None
    kept: int = 0

    def estimate(self, preset_prior_mass: float = PRESET_PRIOR_MASS) -> Estimate:
        """The estimate under the two-part prior with that mass on the presets (module docstring), or
        the preset part alone where no continuous peak was found."""
        estimate = self._mixed(check_range("preset_prior_mass", preset_prior_mass, 0.0, 1.0,
                                           low_inclusive=False, high_inclusive=False))
        if self.fault:
            estimate = replace(estimate, status=Status.STREAM_FAULT, message=f"{self.fault}; {estimate.message}")
        return estimate

    def preset_weight(self, preset_prior_mass: float = PRESET_PRIOR_MASS) -> float:
        """P(a preset atmosphere) a posteriori, with that prior mass on the presets (1 where no
        continuous peak was found)."""
        if self.best is None:
            return 1.0
        log_c = math.log(1 - preset_prior_mass) + self.continuous_log_evidence
        log_d = math.log(preset_prior_mass) + self.preset_log_evidence
        top = max(log_c, log_d)
        return math.exp(log_d - top) / (math.exp(log_d - top) + math.exp(log_c - top))

    def _mixed(self, mass: float) -> Estimate:
        presets, best = self.presets, self.best
        if best is None:
            return replace(presets, message="no continuous peak (singular information): the preset part alone")
        w_d = self.preset_weight(mass)
        (knots_d, cdf_d), (grid_c, cdf_c) = self.preset_cdf, self.continuous_cdf
        grid = np.union1d(grid_c, knots_d)
        cdf = w_d * np.interp(grid, knots_d, cdf_d, left=0.0, right=1.0) + (1 - w_d) * np.interp(grid, grid_c, cdf_c,
                                                                                                left=0.0, right=1.0)
        mean, sd, lower, upper, confidence = log_tti_summary(grid, cdf)
        x, y, o, s = best.params[1:]
        where = (f"P(a preset atmosphere) {w_d:.3g}; continuous fit O3 {o:.1f} ppb, V {math.exp(s):.1f} km, "
                 f"{best.arena} ({self.kept} arena peaks)")
        if w_d >= 0.5:
            return replace(presets, tti_s=mean, standard_error_s=sd, interval_lower_s=lower, interval_upper_s=upper,
                           confidence=confidence, message=where + (f"; {presets.message}" if presets.message else ""))
        return Estimate(
            method=METHOD, status=Status.OK, message=where,
            tti_s=mean, range_m=math.exp(x + y), velocity_mps=math.exp(y), intensity_mw_sr=math.exp(best.params[0]),
            atmosphere_index=presets.atmosphere_index, iterations=presets.iterations, standard_error_s=sd,
            interval_lower_s=lower, interval_upper_s=upper, interval_level=INTERVAL_LEVEL, confidence=confidence,
            confidence_kind=ConfidenceKind.POSTERIOR_20PCT, fit_cost=best.deviance)
