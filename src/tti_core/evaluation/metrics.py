"""Per-case metrics of an estimator's repetitions, and their exact pooling over groups of cases.

Per case (docs/design.md 8, issue 7): the fraction of repetitions with an estimate (Estimate.valid;
the thesis's "fraction converged"), and over those: mean estimate, bias, rms error, the fraction
within 20 % of the true TTI (the thesis's 5.2.3 rule of thumb, counted over all repetitions),
the fraction at a search bound (status AT_BOUND: the data bound TTI from one side only) and the
rms of the estimates not at a bound,
interval coverage and median width (over valid estimates that carry an interval), the mean
squared z-score (tti - truth) / standard_error (ZMS, estimation-notes 4: about 1 when the
reported standard errors are right) and the mean confidence. Every per-case number that pooling needs is kept (counts, means, mean squares), so
pooling over atmospheres, as the thesis's figures do, is exact: a pooled rms is the rms over all
the pooled repetitions with an estimate, not a mean of rms values.
"""
from __future__ import annotations

import math
from collections import Counter
from collections.abc import Iterable, Sequence

import numpy as np
from scipy.stats import binomtest

from tti_core.estimate import Estimate

RULE_OF_THUMB = 0.2  # thesis 5.2.3: rms error under 20 % of TTI
METRICS = ("reps", "n_valid", "valid_fraction", "mean_tti_s", "bias_s", "rms_s", "sd_s", "median_abs_error_s",
           "within_20pct", "at_bound_fraction", "n_interior", "rms_interior_s", "n_interval", "interval_level",
           "coverage", "median_interval_width_s", "n_se", "zms", "mean_confidence", "statuses")


def case_metrics(estimates: Sequence[Estimate], tti_s: float) -> dict:
    """The METRICS of one case's repetitions against the true TTI."""
    valid = [e for e in estimates if e.valid]
    tti = np.array([e.tti_s for e in valid])
    error = tti - tti_s
    n = len(valid)
    with_interval = [e for e in valid if not (math.isnan(e.interval_lower_s) or math.isnan(e.interval_upper_s))]
    lower = np.array([e.interval_lower_s for e in with_interval])
    upper = np.array([e.interval_upper_s for e in with_interval])
    confidence = np.array([e.confidence for e in valid if math.isfinite(e.confidence)])
    z = np.array([(e.tti_s - tti_s) / e.standard_error_s for e in valid
                  if math.isfinite(e.standard_error_s) and e.standard_error_s > 0])
    interior = np.array([e.tti_s - tti_s for e in valid if e.status.name != "AT_BOUND"])
    statuses = Counter(e.status.name for e in estimates)
    return {
        "reps": len(estimates),
        "n_valid": n,
        "valid_fraction": n / len(estimates),
        "mean_tti_s": float(tti.mean()) if n else math.nan,
        "bias_s": float(error.mean()) if n else math.nan,
        "rms_s": float(np.sqrt(np.mean(error**2))) if n else math.nan,
        "sd_s": float(error.std(ddof=1)) if n > 1 else math.nan,
        "median_abs_error_s": float(np.median(np.abs(error))) if n else math.nan,
        "within_20pct": float(np.count_nonzero(np.abs(error) <= RULE_OF_THUMB * tti_s)) / len(estimates),
        "at_bound_fraction": sum(e.status.name == "AT_BOUND" for e in valid) / len(estimates),
        "n_interior": int(interior.size),
        "rms_interior_s": float(np.sqrt(np.mean(interior**2))) if interior.size else math.nan,
        "n_interval": len(with_interval),
        "interval_level": float(np.mean([e.interval_level for e in with_interval])) if with_interval else math.nan,
        "coverage": float(np.mean((lower <= tti_s) & (tti_s <= upper))) if with_interval else math.nan,
        "median_interval_width_s": float(np.median(upper - lower)) if with_interval else math.nan,
        "n_se": int(z.size),
        "zms": float(np.mean(z**2)) if z.size else math.nan,
        "mean_confidence": float(confidence.mean()) if confidence.size else math.nan,
        "statuses": " ".join(f"{name}:{count}" for name, count in sorted(statuses.items())),
    }


def _weighted_mean(values: np.ndarray, weights: np.ndarray) -> float:
    keep = weights > 0
    total = weights[keep].sum()
    return float((values[keep] * weights[keep]).sum() / total) if total > 0 else math.nan


def pool(rows: Iterable[dict]) -> dict:
    """Pooled metrics of a group of per-case rows of one estimator (all repetitions together).

    bias and rms are over all valid repetitions of the group; coverage with its exact
    (Clopper-Pearson) 95 % band; the interval width and rms_over_crlb are medians over the cases.
    """
    rows = list(rows)

    def get(key: str) -> np.ndarray:
        return np.array([r[key] for r in rows], dtype=float)

    widths = get("median_interval_width_s")
    widths = widths[~np.isnan(widths)]
    reps, n_valid, n_interval = get("reps"), get("n_valid"), get("n_interval")
    hits = np.rint(np.nan_to_num(get("coverage")) * n_interval).astype(int)
    out = {
        "cases": len(rows),
        "reps": int(reps.sum()),
        "valid_fraction": float(n_valid.sum() / reps.sum()) if reps.sum() else math.nan,
        "mean_tti_s": _weighted_mean(get("mean_tti_s"), n_valid),
        "bias_s": _weighted_mean(get("bias_s"), n_valid),
        "rms_s": math.sqrt(_weighted_mean(get("rms_s") ** 2, n_valid)) if n_valid.sum() else math.nan,
        "within_20pct": _weighted_mean(get("within_20pct"), reps),
        "at_bound_fraction": _weighted_mean(get("at_bound_fraction"), reps),
        "rms_interior_s": math.sqrt(_weighted_mean(get("rms_interior_s") ** 2, get("n_interior")))
        if get("n_interior").sum() else math.nan,
        "n_interval": int(n_interval.sum()),
        "coverage": float(hits.sum() / n_interval.sum()) if n_interval.sum() else math.nan,
        "coverage_band": coverage_band(int(hits.sum()), int(n_interval.sum())),
        "median_interval_width_s": float(np.median(widths)) if widths.size else math.nan,
        "zms": _weighted_mean(get("zms"), get("n_se")),
        "mean_confidence": _weighted_mean(get("mean_confidence"), np.where(np.isfinite(get("mean_confidence")),
                                                                            n_valid, 0.0)),
    }
    ratio = get("rms_s") / get("crlb_s") if rows and "crlb_s" in rows[0] else np.array([])
    ratio = ratio[~np.isnan(ratio)]
    out["median_rms_over_crlb"] = float(np.median(ratio)) if ratio.size else math.nan
    return out


def coverage_band(hits: int, trials: int, confidence: float = 0.95) -> tuple[float, float]:
    """Exact (Clopper-Pearson) band of a coverage fraction; (nan, nan) without trials."""
    if trials == 0:
        return (math.nan, math.nan)
    ci = binomtest(hits, trials).proportion_ci(confidence, method="exact")
    return (float(ci.low), float(ci.high))


def group(rows: Iterable[dict], *keys: str) -> dict[tuple, list[dict]]:
    """Rows grouped by the values of keys, groups in order of first appearance."""
    out: dict[tuple, list[dict]] = {}
    for row in rows:
        out.setdefault(tuple(row[k] for k in keys), []).append(row)
    return out
