"""Which posterior summary and prior serve the Poisson matcher: a study on the physics canonical set.

Usage: python bench/param_match_summaries.py [--runs N] [--draws N]
For Poisson draws of the ATM 5 physics cells of tests/core/param_match_mc.py (runs each) and of
random thesis test-set cases (draws), it computes from the posterior quadrature
(estimators.param_match.poisson.posterior_quadrature) on the ring shapes alone and with the intensity prior
the TTI posterior mean and median under the flat prior, under a prior 1/v (range uniform,
velocity log-uniform) and under 1/(R v) (both log-uniform), and the best point; beside them the
thesis's exhaustive match. Per cell it also reports, for each likelihood, the posterior mass on
the true atmosphere and the coverage of the 90 % interval of the posterior restricted to it.
Writes bench/results/param_match_summaries.json.
"""
import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import sys  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "tests" / "core"))
from bench_results import machine, write  # noqa: E402
from param_match_mc import PHYSICS_CELLS, grid_draws, thesis_test_set_entries  # noqa: E402

from tti_core.estimators.param_match.canonical_set import load_canonical_set  # noqa: E402
from tti_core.estimate import INTERVAL_LEVEL  # noqa: E402
from tti_core.estimators.param_match.poisson import _smoothed_cdf, posterior_quadrature  # noqa: E402
from tti_core.estimators.param_match.thesis import estimate_exhaustive  # noqa: E402

PRIORS = {"flat": (0.0, 0.0), "1/v": (0.0, -1.0), "1/(R v)": (-1.0, -1.0)}  # powers of R and v


def quantiles(quad, weights, levels) -> np.ndarray:
    """Quantiles of the TTI posterior, each point a uniform over its cell (as the matcher reads it)."""
    order = np.argsort(quad.tti_s)
    tti, w = quad.tti_s[order], weights[order] / weights.sum()
    knots = np.sort(np.concatenate((tti - quad.half_width_s, tti + quad.half_width_s)))
    return np.interp(levels, _smoothed_cdf(knots, tti, w, quad.half_width_s), knots)


LIKELIHOODS = {"shapes": False, "shapes and total": True}  # posterior_quadrature's intensity_prior


def summaries(cset, counts, truth_atm: int | None = None) -> dict:
    """TTI point estimates of one window; with truth_atm, the mass on it and the interval given it."""
    out = {"thesis exhaustive": estimate_exhaustive(counts, cset).tti_s}
    for likelihood, intensity_prior in LIKELIHOODS.items():
        quad = posterior_quadrature(cset, counts, intensity_prior)
        like = np.exp(quad.log_like - quad.log_like.max())
        out[f"{likelihood}: best point"] = float(quad.tti_s[np.argmax(quad.log_like)])
        for name, (a, b) in PRIORS.items():
            weights = like * quad.range_m**a * quad.velocity_mps**b
            out[f"{likelihood}: mean, {name}"] = float(weights @ quad.tti_s / weights.sum())
            out[f"{likelihood}: median, {name}"] = float(quantiles(quad, weights, [0.5])[0])
        if truth_atm is not None:
            mine = quad.atmosphere == truth_atm
            tail = (1 - INTERVAL_LEVEL) / 2
            out[f"{likelihood}: mass on the true atmosphere"] = float(like[mine].sum() / like.sum())
            out[f"{likelihood}: interval given the atmosphere"] = quantiles(quad, like * mine, [tail, 1 - tail])
    return out


def table(rows, truths) -> dict:
    """rms and bias of each point estimate over rows (dicts of summaries)."""
    names = [k for k in rows[0] if "atmosphere" not in k]
    errors = {k: np.array([r[k] for r in rows]) - truths for k in names}
    return {k: {"bias_s": float(e.mean()), "rms_s": float(np.sqrt(np.mean(e**2)))} for k, e in errors.items()}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=500, help="Poisson draws per cell")
    parser.add_argument("--draws", type=int, default=2000, help="thesis test-set cases")
    args = parser.parse_args(argv)
    cset = load_canonical_set(progress=True)
    rng = np.random.default_rng(77)
    result = {"runs_per_cell": args.runs, "test_set_draws": args.draws, "cells": {}}
    for cell in (c for c in PHYSICS_CELLS if c.atmosphere == 5):
        window = cell.mean_window()
        rows = [summaries(cset, rng.poisson(window).reshape(60).astype(float), truth_atm=4) for _ in range(args.runs)]
        entry = table(rows, cell.tti_s)
        for likelihood in LIKELIHOODS:
            entry[f"{likelihood}: mass on the true atmosphere"] = float(
                np.mean([r[f"{likelihood}: mass on the true atmosphere"] for r in rows]))
            intervals = [r[f"{likelihood}: interval given the atmosphere"] for r in rows]
            entry[f"{likelihood}: coverage given the atmosphere"] = float(
                np.mean([lo <= cell.tti_s <= hi for lo, hi in intervals]))
        result["cells"][cell.label] = entry
        print(cell.label, {k: (round(v["rms_s"], 3) if isinstance(v, dict) else round(v, 3)) for k, v in entry.items()},
              flush=True)
    means, tti = grid_draws(cset, *thesis_test_set_entries(cset, args.draws, seed=78))
    draws = [(rng.poisson(m).reshape(60).astype(float), t) for m, t in zip(means, tti)]
    draws = [(z, t) for z, t in draws if z.any()]
    result["thesis test set"] = table([summaries(cset, z) for z, _ in draws], np.array([t for _, t in draws]))
    result["thesis test set"]["draws with counts"] = len(draws)
    print("thesis test set", {k: round(v["rms_s"], 3) for k, v in result["thesis test set"].items()
                              if isinstance(v, dict)})
    result["machine"] = machine()
    print(f"wrote {write('param_match_summaries', result)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
