"""The continuous stream model against the exact physics, over the whole prior box.

Usage: python bench/continuous_model_accuracy.py [--atmospheres N] [--windows M]

Draws N atmospheres (ozone uniform over the prior, ln visibility uniform, arena uniform) and M
windows each (range 100-4500 m, velocity 200-1100 m/s at the window's end), and compares the
model's bin means of the four annuli with the exact ones (joint/model's annulus tables of that
atmosphere, from SignalModel) in units of the Poisson sd of a 500 mW/sr source (the brightest of
the test sets): |model - exact| J / sqrt(J exact). Also the model's build time (fresh, and from
the cached grid tables), its size, and the time of one batch of bin means. Writes
bench/results/continuous_model.json and prints it.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

import numpy as np  # noqa: E402

from tti_core.estimators.joint.model import atmosphere_tables  # noqa: E402
from tti_core.physics.atmosphere import Atmosphere  # noqa: E402
from tti_core.streams.continuous_model import (ARENAS, OZONE_PRIOR_PPB, VISIBILITY_PRIOR_KM,  # noqa: E402
                                               ContinuousStreamModel, grid_tables)

OUT = Path(__file__).parent / "results" / "continuous_model.json"
EDGES_S = 0.1 * np.arange(20, -1, -1, dtype=float)
BRIGHTEST_MW_SR = 500.0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--atmospheres", type=int, default=40)
    parser.add_argument("--windows", type=int, default=200)
    args = parser.parse_args()
    rng = np.random.default_rng(20261219)
    grid_tables.cache_clear()
    start = time.process_time()
    model = ContinuousStreamModel()
    build_s = time.process_time() - start
    grid_tables.cache_clear()
    start = time.process_time()
    ContinuousStreamModel(30.0, -10.0)
    cached_s = time.process_time() - start
    sds, rels, worst = [], [], None
    for _ in range(args.atmospheres):
        arena = int(rng.integers(len(ARENAS)))
        ozone = float(rng.uniform(*OZONE_PRIOR_PPB))
        visibility = math.exp(rng.uniform(*np.log(VISIBILITY_PRIOR_KM)))
        exact_tables = atmosphere_tables((Atmosphere(ozone, visibility, ARENAS[arena]),))
        range_m = rng.uniform(100.0, 4500.0, args.windows)
        velocity = rng.uniform(200.0, 1100.0, args.windows)
        exact = exact_tables.bin_means(np.zeros(args.windows, int), range_m / velocity, velocity, EDGES_S)
        got = model.bin_means(np.full(args.windows, arena), ozone, math.log(visibility), np.log(range_m / velocity),
                              np.log(velocity), EDGES_S).h
        sd = np.abs(got - exact) * BRIGHTEST_MW_SR / np.sqrt(BRIGHTEST_MW_SR * exact)
        sds.append(sd.ravel())
        rels.append(np.abs(got / exact - 1.0).ravel())
        if worst is None or sd.max() > worst["sd"]:
            i = np.unravel_index(np.argmax(sd), sd.shape)
            worst = {"sd": float(sd.max()), "arena": ARENAS[arena], "ozone_ppb": round(ozone, 1),
                     "visibility_km": round(visibility, 2), "range_m": round(float(range_m[i[0]]), 1),
                     "velocity_mps": round(float(velocity[i[0]]), 1), "bin": int(i[1]), "annulus": "ABCD"[i[2]]}
    sd, rel = np.concatenate(sds), np.concatenate(rels)
    points = 50
    arena = rng.integers(len(ARENAS), size=points)
    theta = [rng.uniform(20, 80, points), np.log(rng.uniform(10, 30, points)), np.log(4.0) + rng.normal(0, 0.05, points),
             np.log(500.0) + rng.normal(0, 0.1, points)]
    model.bin_means(arena, *theta, EDGES_S, jacobian=True)
    start = time.process_time()
    for _ in range(50):
        model.bin_means(arena, *theta, EDGES_S, jacobian=True)
    batch_ms = (time.process_time() - start) / 50 * 1e3
    result = {
        "grid": {"ozone_nodes": model.grid.ozone_nodes, "visibility_nodes": model.grid.visibility_nodes,
                 "arenas": len(ARENAS), "atmospheres": len(ARENAS) * model.grid.ozone_nodes * model.grid.visibility_nodes},
        "model_mb": round(model.nbytes / 1e6, 1),
        "build_cpu_s_fresh": round(build_s, 2), "build_cpu_s_cached_tables": round(cached_s, 2),
        "bin_means_50_points_with_jacobian_cpu_ms": round(batch_ms, 2),
        "error_sd_at_500_mw_sr": {"median": float(np.median(sd)), "p99": float(np.percentile(sd, 99)),
                                  "p999": float(np.percentile(sd, 99.9)), "max": float(sd.max()),
                                  "share_above_0.1": float(np.mean(sd > 0.1))},
        "error_relative": {"median": float(np.median(rel)), "p99": float(np.percentile(rel, 99)), "max": float(rel.max())},
        "worst": worst, "atmospheres": args.atmospheres, "windows_each": args.windows,
        "load": os.getloadavg()[0],
    }
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(json.dumps(result, indent=1) + "\n")
    print(json.dumps(result, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
