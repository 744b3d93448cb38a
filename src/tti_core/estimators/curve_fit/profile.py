"""The improved curve fit: profile likelihood over c3 (TTI) of the Poisson model of eq. 4.12.

For each candidate TTI the nuisance parameters (ln c1, c2) are maximised out by the Poisson GLM
of `glm` (on counts, not logs, so zero counts need no special case). The profile
l_p(T) is then searched in one dimension (estimation-notes 2.5, 2.6):

1. a coarse geometric scan of `tti_bounds_s` (ratio GRID_RATIO between neighbours), so the
   search cannot be trapped by a local optimum of a poor starting point;
2. Brent's method (scipy brentq) on the profile score d l_p / dT in the scan cell where it
   changes sign (the score is analytic by the envelope theorem); if the scan's best point is on
   a search bound and the score points outward, the estimate is that bound, status AT_BOUND;
   where the score does not change sign round the best point (a flat profile: no signal above
   the background) the scan's best TTI is kept, AT_BOUND if it is a bound;
3. standard error from the observed profile information -d2 l_p / dT2 at the optimum (inf if
   that curvature is not positive);
4. the likelihood-ratio interval {T : 2 (l_max - l_p(T)) <= chi2_1(level)} around the optimum:
   each end lies in the first scan cell beyond which the deviance exceeds the critical value,
   where brentq solves the cubic Hermite interpolant of the deviance (exact values and exact
   slopes at the cell's ends: no further inner fits); an end whose deviance never reaches the
   critical value inside the search range is unbounded: upper = +inf, lower = 0 (one-sided);
5. confidence = P(|TTI - tti_s| <= 0.2 tti_s) with the normalised profile likelihood as the
   posterior under a prior flat in ln T over the search range (ConfidenceKind.POSTERIOR_20PCT),
   integrated over the scan with the log-profile taken piecewise linear in ln T.

Optional physical clipping of c2 = -k v (estimation-notes 2.5 end): rows whose free optimum
falls outside `c2_bounds_per_s` are refitted with c2 held on the violated bound (for the convex
no-background case that is the exact constrained optimum).
fit_cost is the Poisson deviance 2 sum(n ln(n / mu) - (n - mu)) at the optimum; iterations
counts the TTIs at which the profile was evaluated (scan and refinement).
"""
from __future__ import annotations

import math
from functools import lru_cache

import numpy as np
from scipy.optimize import brentq
from scipy.special import chdtri

from tti_core.estimate import ConfidenceKind, Estimate, Status
from tti_core.estimators.likelihood import GROWTH_PRECISION, check_fit
from tti_core.validation import check_range

from .glm import GlmFit, PoissonGrowthGlm
from .window import prepare_window

METHOD = "curve_fit/profile"
#: Ratio between neighbouring TTIs of the coarse scan (15 %: 52 points over 0.05 to 60 s).
GRID_RATIO = 1.15
#: Half-width of the confidence window, relative to tti_s (thesis 5.2.3's 20 % rule of thumb).
CONFIDENCE_BAND = 0.2
#: Inner tolerance (Newton decrement, nll units) of the scan: its deviances, good to 5e-5
#: (measured as for DECREMENT_TOLERANCE), serve the interval ends and the confidence; the
#: refinement's fits use DECREMENT_TOLERANCE.
SCAN_TOLERANCE = 1e-4
#: Scan rows whose nll is this far above the best row's stop early: a deviance above 400 matters
#: neither to the interval (critical values of a few units) nor to the confidence (exp(-200)).
SCAN_IRRELEVANT = 200.0


class _Profile:
    """The profile of one window: inner fits with c2 clipping, warm starts, an evaluation count."""

    def __init__(self, glm: PoissonGrowthGlm, c2_bounds, scan_s: np.ndarray):
        self.glm = glm
        self.c2_bounds = c2_bounds
        self.evaluations = 0
        self.scan, self._scan_held = self.fit(scan_s, tolerance=SCAN_TOLERANCE, irrelevant_above=SCAN_IRRELEVANT)
        self.scan_score = glm.score(self.scan)  # d nll_p / dT at the scan's TTIs
        self._exact: list[tuple[float, GlmFit, bool]] = []  # scalar fits at full tolerance

    def fit(self, tti_s, ln_c1=None, c2=None, **tolerances) -> tuple[GlmFit, np.ndarray]:
        """Inner optimum per TTI (PoissonGrowthGlm.fit's tolerances), and which rows hold c2 on a bound."""
        tti_s = np.asarray(tti_s, dtype=float)
        self.evaluations += tti_s.size
        fit = self.glm.fit(tti_s, ln_c1, c2, **tolerances)
        if self.c2_bounds is None:
            return fit, np.zeros(tti_s.shape, bool)
        clipped = np.clip(fit.c2_per_s, *self.c2_bounds)
        held = clipped != fit.c2_per_s
        if held.any():
            fit = self.glm.fit(tti_s, fit.ln_c1, clipped, c2_fixed=held, **tolerances)
        return fit, held

    def at(self, tti_s: float) -> tuple[GlmFit, bool]:
        """Exact inner optimum at one TTI (a scalar fit), warm-started from the latest exact fit
        (the refinement closes in on one point) or, before any, from the scan interpolated in T."""
        for seen_s, fit, held in self._exact:
            if seen_s == tti_s:
                return fit, held
        if self._exact:
            start = self._exact[-1][1]
            ln_c1, c2 = start.ln_c1, start.c2_per_s
        else:
            ln_c1 = np.interp(tti_s, self.scan.tti_s, self.scan.ln_c1)
            c2 = np.interp(tti_s, self.scan.tti_s, self.scan.c2_per_s)
        fit, held = self.fit(tti_s, ln_c1, c2)
        self._exact.append((tti_s, fit, bool(held)))
        return fit, bool(held)


def _check_bounds(name: str, bounds, low=None, high=None, unit="") -> tuple[float, float]:
    """A (lower, upper) pair with low <= lower < upper <= high; else ValueError."""
    lower = check_range(f"{name}[0]", bounds[0], low, high, unit)
    upper = check_range(f"{name}[1]", bounds[1], lower, high, unit, low_inclusive=False)
    return lower, upper


def _posterior_band_mass(ln_t: np.ndarray, drop: np.ndarray, centre: float) -> float:
    """Share of exp(-drop) over ln_t within ln(centre (1 +- band)); drop piecewise linear in ln_t."""
    edges = (math.log(centre * (1.0 - CONFIDENCE_BAND)), math.log(centre * (1.0 + CONFIDENCE_BAND)))
    knots = np.sort(np.concatenate([ln_t, [min(max(edge, ln_t[0]), ln_t[-1]) for edge in edges]]))
    d = np.interp(knots, ln_t, drop)
    width, d0, d1 = np.diff(knots), d[:-1], d[1:]
    rise = d1 - d0
    small = np.abs(rise) < 1e-6  # exact integral of exp(-d) over each cell, d linear in it
    cell = width * np.where(small, np.exp(-d0) * (1.0 - rise / 2),
                            (np.exp(-d0) - np.exp(-d1)) / np.where(small, 1.0, rise))
    inside = (knots[:-1] >= edges[0] - 1e-12) & (knots[1:] <= edges[1] + 1e-12)
    return min(1.0, float(cell[inside].sum() / cell.sum()))


@lru_cache(maxsize=8)
def _scan_grid_s(lo_s: float, hi_s: float) -> np.ndarray:
    """The scan's TTIs: geometric from lo_s to hi_s, neighbours at most GRID_RATIO apart (read-only)."""
    grid_s = np.geomspace(lo_s, hi_s, max(3, math.ceil(math.log(hi_s / lo_s) / math.log(GRID_RATIO)) + 1))
    grid_s.flags.writeable = False
    return grid_s


def _refine(profile: _Profile, best: int) -> tuple[float, Status]:
    """The optimum from the scan cell where the score changes sign, or a bound (AT_BOUND)."""
    grid_s, scan_score = profile.scan.tti_s, profile.scan_score
    left, right = (best - 1, best) if scan_score[best] > 0 else (best, best + 1)
    if left < 0:
        return float(grid_s[0]), Status.AT_BOUND
    if right >= grid_s.size:
        return float(grid_s[-1]), Status.AT_BOUND
    if not scan_score[left] < 0 < scan_score[right]:  # a flat profile, or two extrema in one cell
        return float(grid_s[best]), Status.AT_BOUND if best in (0, grid_s.size - 1) else Status.OK

    def score(tti_s: float) -> float:  # at the cell's ends the scan's score (its sign) serves
        ends = {grid_s[left]: scan_score[left], grid_s[right]: scan_score[right]}
        return float(ends[tti_s]) if tti_s in ends else float(profile.glm.score(profile.at(tti_s)[0]))

    return brentq(score, grid_s[left], grid_s[right], xtol=1e-9, rtol=1e-8), Status.OK


def _interval_end(profile: _Profile, deviance: np.ndarray, critical: float, tti_s: float,
                  side: int) -> float:
    """The LR interval's end on `side` (-1 lower, +1 upper): where the deviance reaches critical.

    Found in the first scan cell beyond which the deviance exceeds critical, by Brent on the
    cubic Hermite interpolant of the deviance through the cell's ends: exact values, and exact
    slopes 2 d nll_p / dT from the score (at the optimum, 0 and 0), so no extra inner fits.
    """
    grid_s, slope = profile.scan.tti_s, 2.0 * profile.scan_score
    beyond = grid_s < tti_s if side < 0 else grid_s > tti_s
    crossing = np.flatnonzero(beyond & (deviance > critical))
    if crossing.size == 0:
        return 0.0 if side < 0 else math.inf
    outer = int(crossing[-1] if side < 0 else crossing[0])
    inner = outer - side  # the scan's neighbour toward the optimum, if still on this side
    x0, d0, s0 = (grid_s[inner], deviance[inner], slope[inner]) if beyond[inner] else (tti_s, 0.0, 0.0)
    x1, d1, s1 = grid_s[outer], deviance[outer], slope[outer]
    h = x1 - x0

    def excess(u: float) -> float:  # cubic Hermite in u = (T - x0) / h, minus critical
        return ((2 * u**3 - 3 * u**2 + 1) * d0 + (u**3 - 2 * u**2 + u) * h * s0
                + (3 * u**2 - 2 * u**3) * d1 + (u**3 - u**2) * h * s1 - critical)

    return float(x0 + h * brentq(excess, 0.0, 1.0, xtol=1e-12))


def _confidence(grid_s: np.ndarray, deviance: np.ndarray, tti_s: float) -> float:
    """P(|TTI - tti_s| <= 0.2 tti_s) under the normalised profile likelihood, flat in ln T."""
    at = int(np.searchsorted(grid_s, tti_s))
    ln_t = np.log(np.concatenate([grid_s[:at], [tti_s], grid_s[at:]]))
    return _posterior_band_mass(ln_t, np.concatenate([deviance[:at] / 2.0, [0.0], deviance[at:] / 2.0]), tti_s)


def fit_profile(counts, t_s, *, frame_period_s: float = 0.01, background_per_frame: float = 0.0,
                level: float = 0.90, tti_bounds_s=(0.05, 60.0), c2_bounds_per_s=None) -> Estimate:
    """TTI (s, from the end of the last frame) as the profile-likelihood optimum of eq. 4.12.

    Always an estimate for valid data (OK, or AT_BOUND on a search bound); bad parameters raise
    ValueError, bad data returns an invalid estimate (BAD_INPUT, INSUFFICIENT_DATA, NO_SIGNAL).
    """
    check_range("frame_period_s", frame_period_s, 0.0, unit="s", low_inclusive=False)
    background = check_range("background_per_frame", background_per_frame, 0.0, unit="counts")
    check_range("level", level, 0.0, 1.0, low_inclusive=False, high_inclusive=False)
    lo_s, hi_s = _check_bounds("tti_bounds_s", tti_bounds_s, 1e-3, 1e4, "s")
    c2_bounds = None if c2_bounds_per_s is None else _check_bounds("c2_bounds_per_s", c2_bounds_per_s,
                                                                    None, 0.0, "1/s")
    window = prepare_window(METHOD, counts, t_s, frame_period_s)
    if isinstance(window, Estimate):
        return window
    glm = PoissonGrowthGlm(window.counts, window.t_model_s, background)
    with np.errstate(all="ignore"):
        profile = _Profile(glm, c2_bounds, _scan_grid_s(lo_s, hi_s))
        best = int(np.argmin(profile.scan.nll))
        tti_s, status = _refine(profile, best)
        fit, held = profile.at(tti_s)
        nll_max = float(fit.nll)
        information = float(glm.information(fit, c2_free=not held))
        deviance = 2.0 * (profile.scan.nll - nll_max)
        critical = float(chdtri(1, 1.0 - level))  # chi2_1 quantile at level
        lower_s = _interval_end(profile, deviance, critical, tti_s, side=-1)
        upper_s = _interval_end(profile, deviance, critical, tti_s, side=+1)
        confidence = _confidence(profile.scan.tti_s, deviance, tti_s)
        fit_cost = max(0.0, float(glm.deviance(fit)))
    se_s = 1.0 / math.sqrt(information) if information > 0 else math.inf
    if status is Status.AT_BOUND:
        message = "optimum on a search bound"
    elif math.isinf(upper_s) or lower_s == 0.0:
        message = "profile flattens before a search bound: one-sided interval"
    else:
        message = "ok"
    return check_fit(Estimate(method=METHOD, status=status, message=message, tti_s=float(tti_s),
                       iterations=profile.evaluations, standard_error_s=se_s,
                       interval_lower_s=lower_s, interval_upper_s=upper_s, interval_level=level,
                       confidence=confidence, confidence_kind=ConfidenceKind.POSTERIOR_20PCT,
                       fit_cost=fit_cost), window.counts, n_fitted=3, precision=GROWTH_PRECISION)  # ln c1, c2, c3
