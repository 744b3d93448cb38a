"""Issue 9's Done-when numbers for the joint estimator: rms against both improved single-stream
estimators, and calibration, on the thesis cells and the off-grid set.

Usage: python bench/joint_campaign.py SET [--reps N] [--out PATH]    (SET: thesis-cells | offgrid)
Runs the evaluation's own chunks (same draws, same metrics as tti-eval) in this process for the
estimators joint, pm-poisson and cf-profile, and writes per-case rows and the summary to
bench/results/joint_campaign_SET.json: the fraction of cases where the joint rms is below both
others', the joint's pooled 90 % coverage (with its Clopper-Pearson interval), the fraction of
cases whose coverage lies in the binomial 99 % band of 0.9, and the rms ratios.
"""
import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"  # one core, set before numpy loads BLAS

import argparse  # noqa: E402
import json  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
from scipy import stats  # noqa: E402

from tti_core.estimators.param_match.canonical_set import current_physics_hash  # noqa: E402
from tti_core.evaluation.cases import named_set, with_reps  # noqa: E402
from tti_core.evaluation.runner import chunks, evaluate_chunk  # noqa: E402

KEYS = ("joint", "pm-poisson", "cf-profile")
RESULTS = Path(__file__).parent / "results"


def summary(rows: list[dict]) -> dict:
    by_case: dict[str, dict] = {}
    for row in rows:
        by_case.setdefault(row["case"], {})[row["estimator"]] = row
    joint_best, ratios_pm, ratios_cf, in_band, hits, n_int = 0, [], [], 0, 0, 0
    for per in by_case.values():
        j, p, c = (per[k]["rms_s"] for k in KEYS)
        joint_best += bool(j < p and j < c)
        ratios_pm.append(j / p)
        ratios_cf.append(j / c)
        n, cov = per["joint"]["n_interval"], per["joint"]["coverage"]
        low, high = stats.binom.interval(0.99, n, 0.9)
        in_band += bool(low <= round(cov * n) <= high)
        hits += round(cov * n)
        n_int += n
    pooled = stats.binomtest(hits, n_int, 0.9).proportion_ci(method="exact")
    return {"cases": len(by_case), "joint_below_both_fraction": joint_best / len(by_case),
            "joint_coverage_pooled": hits / n_int, "joint_coverage_ci95": [pooled.low, pooled.high],
            "cases_coverage_in_99pct_band": in_band / len(by_case),
            "rms_ratio_joint_over_pm_poisson": {"median": float(np.median(ratios_pm)),
                                                "geometric_mean": float(np.exp(np.mean(np.log(ratios_pm))))},
            "rms_ratio_joint_over_cf_profile": {"median": float(np.median(ratios_cf)),
                                                "geometric_mean": float(np.exp(np.mean(np.log(ratios_cf))))}}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("set", choices=("thesis-cells", "offgrid"))
    parser.add_argument("--reps", type=int, default=None, help="repetitions per case (default: the set's)")
    parser.add_argument("--out", type=Path, default=None)
    args = parser.parse_args(argv)
    cases = with_reps(named_set(args.set), args.reps)
    start = time.perf_counter()
    rows, seconds, calls = [], {}, {}
    for i, part in enumerate(chunks(cases)):
        result = evaluate_chunk(part, KEYS)
        rows += result.rows
        for k in result.seconds:
            seconds[k] = seconds.get(k, 0.0) + result.seconds[k]
            calls[k] = calls.get(k, 0) + result.calls[k]
        print(f"chunk {i + 1}: {len(rows) // len(KEYS)} / {len(cases)} cases, {time.perf_counter() - start:.0f} s",
              flush=True)
    out = args.out or RESULTS / f"joint_campaign_{args.set}.json"
    keep = ("case", "range_m", "velocity_mps", "intensity_mw_sr", "atmosphere", "azimuth_deg", "elevation_deg",
            "tti_s", "estimator", "rms_s", "bias_s", "coverage", "n_interval", "zms", "crlb_s", "crlb_atm_s",
            "valid_fraction", "at_bound_fraction")
    report = {"set": args.set, "reps_rings": cases[0].reps_rings, "reps_window": cases[0].reps_window,
              "physics_hash": current_physics_hash(), "summary": summary(rows), "ms_per_call": {k: 1e3 * seconds[k] / calls[k] for k in seconds},
              "rows": [{k: r[k] for k in keep} for r in rows]}
    out.write_text(json.dumps(report, separators=(",", ":")))  # rows: compact
    print(json.dumps(report["summary"], indent=1), json.dumps(report["ms_per_call"]))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
