"""curve_fit/continuous and curve_fit/hybrid against the thesis fitter and curve_fit/profile, on
the same draws: a small seeded cut of thesis-small and of the world set, one core.

Usage: scripts/run.sh python bench/bench_curve_fit_continuous.py [--reps N] [--world N] [--latency N]
Runs the campaign's own per-chunk evaluation (runner.evaluate_chunk, fast path: the draws are the
campaign's, seeded by case) with cf-cont, cf-hybrid, cf-thesis and cf-profile on thesis-small in
ATM 5 (4 velocities x 3 intensities x 9 ranges) and on the first N cases of the world set, N reps
a case. Per estimator and cut: 90 % coverage (with its exact 95 % band) pooled and per velocity x
intensity slice, ZMS, rms over all valid runs, the fraction with an estimate (table 4.1's
"converged"), estimates at a bound counted apart by whether the window's Cramer-Rao bound
(atmosphere unknown) exceeds half the TTI, and the cells (cases) where an estimator's rms over
all its runs is at or below cf-thesis's rms over its converged runs. Latency: process time of
each fit on the first window of every latency-th case (median, p90, max). Writes
bench/results/curve_fit_continuous.json and prints a summary.
"""
import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"  # one core, set before numpy loads BLAS

import argparse  # noqa: E402
import math  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from tti_core.estimators.curve_fit.continuous import fit_continuous  # noqa: E402
from tti_core.estimators.hybrid import fit_hybrid  # noqa: E402
from tti_core.estimators.curve_fit.profile import fit_profile  # noqa: E402
from tti_core.estimators.curve_fit.thesis import fit_thesis  # noqa: E402
from tti_core.estimators.param_match.canonical_set import load_canonical_set  # noqa: E402
from tti_core.evaluation.cases import thesis_small_set, with_reps, world_set  # noqa: E402
from tti_core.evaluation.metrics import group, pool  # noqa: E402
from tti_core.evaluation.runner import case_draws, case_means, chunks, evaluate_chunk  # noqa: E402
from tti_core.evaluation.signals import FRAME_PERIOD_S  # noqa: E402
from tti_core.streams.continuous_model import aoa_cell, continuous_stream_model  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_results import machine, write  # noqa: E402

KEYS = ("cf-cont", "cf-hybrid", "cf-thesis", "cf-profile")
#: World slices: velocity (m/s) and intensity (mW/sr, log thirds of 5-500) edges.
WORLD_VELOCITY_EDGES = (200.0, 500.0, 800.0, 1100.0)
WORLD_INTENSITY_EDGES = (5.0, 23.2, 107.7, 500.0)


def evaluate(cases) -> list[dict]:
    rows = []
    for part in chunks(cases):
        rows += evaluate_chunk(part, KEYS).rows
    return rows


def at_bound_counts(rows) -> dict:
    """Estimates at a bound, split by whether the window's CRLB (atmosphere unknown) exceeds TTI / 2."""
    out = {"where_crlb_over_half_tti": 0, "elsewhere": 0}
    for r in rows:
        n = int(round(r["at_bound_fraction"] * r["reps"]))
        out["where_crlb_over_half_tti" if r["crlb_atm_s"] > 0.5 * r["tti_s"] else "elsewhere"] += n
    return out


def summary(rows) -> dict:
    p = pool(rows)
    return {**{k: p[k] for k in ("cases", "reps", "valid_fraction", "rms_s", "rms_interior_s", "bias_s", "coverage",
                                 "coverage_band", "zms", "median_interval_width_s", "median_rms_over_crlb")},
            "at_bound": at_bound_counts(rows)}


def slice_of(row, world: bool) -> str:
    if not world:
        return f"v{row['velocity_mps']:g}-J{row['intensity_mw_sr']:g}"
    v = np.searchsorted(WORLD_VELOCITY_EDGES, row["velocity_mps"]) - 1
    j = np.searchsorted(WORLD_INTENSITY_EDGES, row["intensity_mw_sr"]) - 1
    return (f"v{WORLD_VELOCITY_EDGES[v]:g}-{WORLD_VELOCITY_EDGES[v + 1]:g}"
            f"-J{WORLD_INTENSITY_EDGES[j]:g}-{WORLD_INTENSITY_EDGES[j + 1]:g}")


def cells_beating_thesis(rows, key: str) -> dict:
    """Cases where key's rms over all its valid runs is at or below cf-thesis's over its converged
    runs (cases where cf-thesis converged at least twice)."""
    by_case = {(r["case"], r["estimator"]): r for r in rows}
    cases = [c for c, k in by_case if k == "cf-thesis" and by_case[(c, k)]["n_valid"] >= 2]
    wins = sum(by_case[(c, key)]["rms_s"] <= by_case[(c, "cf-thesis")]["rms_s"] for c in cases)
    return {"cells": len(cases), "at_or_below": int(wins), "fraction": wins / len(cases) if cases else math.nan}


def cut_report(rows, world: bool) -> dict:
    out = {}
    for (key,), members in group(rows, "estimator").items():
        slices = {s: {k: v for k, v in pool(m).items() if k in ("reps", "coverage", "coverage_band", "zms", "rms_s",
                                                                 "valid_fraction")}
                  for (s,), m in group([{**r, "slice": slice_of(r, world)} for r in members], "slice").items()}
        out[key] = {"pooled": summary(members), "slices": slices}
        if key != "cf-thesis":
            out[key]["vs_thesis_converged"] = cells_beating_thesis(rows, key)
    return out


def latency(cases, every: int) -> dict:
    """Process time (ms) of each fitter on the first window of every every-th case."""
    cset = load_canonical_set()
    times = {k: [] for k in KEYS}
    for case in cases[::every]:
        draws = case_draws(case, case_means(case), 1)
        model = continuous_stream_model(*aoa_cell(case.azimuth_deg, case.elevation_deg))
        rings, window, t_s = draws.rings[0], draws.window[0], draws.t_s
        calls = {"cf-cont": lambda: fit_continuous(window, t_s, frame_period_s=FRAME_PERIOD_S, model=model),
                 "cf-hybrid": lambda: fit_hybrid(rings, window, t_s, cset, frame_period_s=FRAME_PERIOD_S),
                 "cf-thesis": lambda: fit_thesis(window, t_s, frame_period_s=FRAME_PERIOD_S),
                 "cf-profile": lambda: fit_profile(window, t_s, frame_period_s=FRAME_PERIOD_S)}
        for key, call in calls.items():
            call()  # warm: caches of the model's lattice, the canonical set's views
            start = time.process_time()
            call()
            times[key].append(1e3 * (time.process_time() - start))
    return {k: {"windows": len(t), "median_ms": float(np.median(t)), "p90_ms": float(np.percentile(t, 90)),
                "max_ms": float(np.max(t))} for k, t in times.items()}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--reps", type=int, default=20, help="repetitions a case (default 20)")
    parser.add_argument("--world", type=int, default=40, help="first N cases of the world set (default 40)")
    parser.add_argument("--latency", type=int, default=4, help="time the first window of every Nth case")
    args = parser.parse_args()
    cuts = {"thesis-small-atm5": [c for c in thesis_small_set() if c.atmosphere == 5],
            "world": world_set()[:args.world]}
    result = {"machine": machine(), "reps": args.reps, "keys": KEYS, "cuts": {}}
    for name, cases in cuts.items():
        start = time.perf_counter()
        rows = evaluate(with_reps(cases, args.reps))
        result["cuts"][name] = {"cases": len(cases), "wall_s": time.perf_counter() - start,
                                **cut_report(rows, name == "world"),
                                "latency": latency(cases, args.latency)}
        for key in KEYS:
            s = result["cuts"][name][key]["pooled"]
            print(f"{name:18s} {key:10s} valid {s['valid_fraction']:.3f} cov {s['coverage']:.3f} "
                  f"zms {s['zms']:.2f} rms {s['rms_s']:.2f} s at_bound {s['at_bound']} "
                  f"lat {result['cuts'][name]['latency'][key]['median_ms']:.2f} ms "
                  f"{result['cuts'][name][key].get('vs_thesis_converged', '')}")
    print(write("curve_fit_continuous", result))


if __name__ == "__main__":
    main()
