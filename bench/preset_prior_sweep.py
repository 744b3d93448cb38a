"""joint/continuous_exact's prior mass on the 27 presets, swept on a campaign's own draws.

Usage: python bench/preset_prior_sweep.py SET [--every K] [--masses 0.5,0.9,...] [--workers N]
Run after `make report`: the rivals' rows come from build/eval/SET/results.csv. For every K-th case
of SET (thesis-small, offgrid, ...), the campaign's first JOINT_CONTINUOUS_REPS windows are fitted
once (estimators.joint.continuous_exact.posterior_parts) and mixed at every mass. Per mass: pooled rms, 90 %
coverage with its 95 % band, ZMS, and the share of (v, J, R) cells where it beats pm-poisson and
cf-profile, and joint (report.paired_wins, the report's own count). Also checked: at the mass in
use the estimates give the campaign's mean TTI per case. Writes
bench/results/preset_prior_sweep_SET.json and prints it.
"""
import argparse
import json
import math
from dataclasses import asdict
from multiprocessing import Pool
from pathlib import Path

from tti_core.estimators.joint.continuous_exact import PRESET_PRIOR_MASS, continuous_model, posterior_parts
from tti_core.evaluation.cases import named_set
from tti_core.evaluation.joint_eval import JOINT_CONTINUOUS_REPS
from tti_core.evaluation.metrics import case_metrics, pool
from tti_core.evaluation.report import paired_wins
from tti_core.evaluation.results import read_rows
from tti_core.evaluation.runner import case_draws, case_means

OUT = Path(__file__).parent / "results"
MASSES = (0.5, 0.7, 0.8, 0.9, 0.95, 0.98, 0.99, 0.995, 0.999)


def _case_rows(args) -> list[dict]:
    """One case's metric rows, one per mass, from the campaign's draws of it (runner.case_draws,
    the first JOINT_CONTINUOUS_REPS used)."""
    case, masses = args
    draws = case_draws(case, case_means(case), max(case.reps_rings, case.reps_window))
    model = continuous_model(case.azimuth_deg, case.elevation_deg)
    parts = [posterior_parts(draws.rings[k], draws.window[k], model) for k in range(JOINT_CONTINUOUS_REPS)]
    return [{**asdict(case), "tti_s": case.tti_s, "estimator": f"mass {m:g}",
             **case_metrics([p.estimate(m) for p in parts], case.tti_s)} for m in masses]


def main(argv=None) -> int:
    args = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    args.add_argument("set")
    args.add_argument("--every", type=int, default=1, help="every K-th case of the set")
    args.add_argument("--masses", default=",".join(f"{m:g}" for m in MASSES))
    args.add_argument("--workers", type=int, default=2)
    a = args.parse_args(argv)
    masses = [float(m) for m in a.masses.split(",")]
    cases = named_set(a.set)[::a.every]
    names = {c.case for c in cases}
    campaign = [r for r in read_rows(Path("build/eval") / a.set) if r["case"] in names]
    with Pool(a.workers) as workers:
        rows = [r for rs in workers.imap(_case_rows, [(c, masses) for c in cases]) for r in rs]
    reference = {r["case"]: r["mean_tti_s"] for r in campaign if r["estimator"] == "joint-cont-exact"}
    in_use = [r for r in rows if r["estimator"] == f"mass {PRESET_PRIOR_MASS:g}"]
    mismatch = sum(not math.isclose(r["mean_tti_s"], reference[r["case"]], rel_tol=1e-6) for r in in_use)
    result = {"set": a.set, "cases": len(cases), "reps": JOINT_CONTINUOUS_REPS, "mass_in_use": PRESET_PRIOR_MASS,
              "cases_off_the_campaign_at_that_mass": mismatch if in_use else None, "masses": {}}
    for m in masses:
        key = f"mass {m:g}"
        p = pool([r for r in rows if r["estimator"] == key])
        both = paired_wins(rows + campaign, key, "pm-poisson", "cf-profile")
        result["masses"][f"{m:g}"] = {"rms_s": p["rms_s"], "coverage": p["coverage"],
                                      "coverage_band": p["coverage_band"], "zms": p["zms"],
                                      "cells_below_pm_poisson_and_cf_profile": both,
                                      "cells_below_joint": paired_wins(rows + campaign, key, "joint")}
    OUT.mkdir(exist_ok=True)
    (OUT / f"preset_prior_sweep_{a.set}.json").write_text(json.dumps(result, indent=2) + "\n")
    print(json.dumps(result, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
