"""Cost of the evaluation campaign on one core: per estimator call, per case overhead, projection.

Usage: python bench/bench_eval.py [--cases N]
Draws fast-path windows for N cases sampled uniformly from the thesis set (docs/design.md 8), as many a
case as the thesis set gives each estimator (50 ring windows, 100 rho windows: an estimator that
batches across a case's repetitions is timed as the campaign runs it), times every estimator of
the registry on them after a warm-up (one BLAS thread), times the campaign's own
per-case work (noiseless means, Cramer-Rao bounds, draws) on whole chunks, and projects the full
set's CPU time: sum over estimators of (calls in the set) x (mean cost per call), plus the
overhead. It also times the products that batch entry points across repetitions would turn
from matrix-vector into matrix-matrix (one pass over the canonical set's views per case instead
of one per repetition). Writes bench/results/eval.json and prints a table.
"""
import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"  # one core, set before numpy loads BLAS

import argparse  # noqa: E402
import json  # noqa: E402
import platform  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from tti_core.estimators.param_match.canonical_set import load_canonical_set  # noqa: E402
from tti_core.evaluation.cases import THESIS_REPS_RINGS, THESIS_REPS_WINDOW, thesis_set  # noqa: E402
from tti_core.evaluation.crlb import tti_bounds  # noqa: E402
from tti_core.evaluation.estimators import DEFAULT_KEYS, ESTIMATORS  # noqa: E402
from tti_core.evaluation.runner import chunks  # noqa: E402
from tti_core.evaluation.sampling import draw_fast  # noqa: E402
from tti_core.evaluation.signals import StreamMeans, signal_model, stream_means  # noqa: E402

HERE = Path(__file__).resolve().parent


def sample_draws(cases, reps: int):
    out = []
    for case in cases:
        means = stream_means(signal_model(case.make_atmosphere()), case.intensity_mw_sr, case.velocity_mps,
                             case.range_m)
        out.append(draw_fast(means, reps, case.seed))
    return out


def estimator_costs(draws, keys) -> dict:
    """Mean and median seconds per call of each estimator over all sampled windows (a case's
    windows in one call, as many as the thesis set gives the estimator's stream)."""
    out = {}
    for key in keys:
        est = ESTIMATORS[key]
        reps = est.reps(THESIS_REPS_RINGS, THESIS_REPS_WINDOW)
        est.estimate(draws[0], 2)  # warm-up: loads the set, builds memoized views
        per_call = []
        for d in draws:
            start = time.perf_counter()
            est.estimate(d, reps)
            per_call.append((time.perf_counter() - start) / reps)
        out[key] = {"mean_ms": 1e3 * float(np.mean(per_call)), "median_ms": 1e3 * float(np.median(per_call)),
                    "p90_ms": 1e3 * float(np.percentile(per_call, 90)), "windows": len(per_call) * reps}
    return out


def overhead_per_case(all_cases, n_chunks: int, rng) -> dict:
    """Seconds per case of the campaign's own work, timed on whole chunks (as the runner does it)."""
    parts = chunks(all_cases)
    chosen = [parts[i] for i in rng.choice(len(parts), n_chunks, replace=False)]
    timings = {"means": 0.0, "crlb": 0.0, "draws": 0.0}
    n = 0
    for part in chosen:
        first = part[0][1]
        j, v, r = ([getattr(c, f) for _, c in part] for f in ("intensity_mw_sr", "velocity_mps", "range_m"))
        t0 = time.perf_counter()
        means = stream_means(signal_model(first.make_atmosphere()), j, v, r)
        t1 = time.perf_counter()
        tti_bounds(first.make_atmosphere(), 0.0, 0.0, j, v, r)
        t2 = time.perf_counter()
        for k, (_, case) in enumerate(part):
            draw_fast(StreamMeans(means.rings[k], means.window[k]), max(case.reps_rings, case.reps_window), case.seed)
        t3 = time.perf_counter()
        timings["means"] += t1 - t0
        timings["crlb"] += t2 - t1
        timings["draws"] += t3 - t2
        n += len(part)
    return {k: v / n for k, v in timings.items()}


def batching_gain(cset, reps: int, repeats: int = 5) -> dict:
    """Per-repetition time of the canonical-set products one window at a time and for a case's reps at once."""
    rng = np.random.default_rng(1)
    z32 = rng.poisson(50.0, size=(reps, cset.n_elements)).astype(np.float32)
    z64 = z32.astype(np.float64)
    all_entries = np.arange(cset.n_entries)

    def best(fn):
        fn()
        return min(_timed(fn) for _ in range(repeats))

    views = {
        "thesis eq. 3.8 scores, unit (float32) @ z": (lambda: [cset.unit @ z for z in z32], lambda: cset.unit @ z32.T),
        "poisson screening, log_p[all] (float32) @ z (float64), as param_match_poisson does on a flat likelihood":
            (lambda: [cset.log_p[all_entries] @ z for z in z64], lambda: cset.log_p @ z32.T),
    }
    return {name: {"per_window_ms": 1e3 * best(single) / reps, "batched_per_window_ms": 1e3 * best(batched) / reps}
            for name, (single, batched) in views.items()}


def _timed(fn) -> float:
    start = time.perf_counter()
    fn()
    return time.perf_counter() - start


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=40, help="thesis cases sampled uniformly")
    parser.add_argument("--chunks", type=int, default=4, help="chunks timed for the per-case overhead")
    args = parser.parse_args(argv)
    rng = np.random.default_rng(2026)
    full = thesis_set()
    sample = [full[i] for i in rng.choice(len(full), args.cases, replace=False)]
    cset = load_canonical_set()
    draws = sample_draws(sample, max(THESIS_REPS_RINGS, THESIS_REPS_WINDOW))
    keys = list(DEFAULT_KEYS) + [k for k in ESTIMATORS if k not in DEFAULT_KEYS]
    costs = estimator_costs(draws, keys)
    overhead = overhead_per_case(full, args.chunks, rng)
    calls = {k: sum(ESTIMATORS[k].reps(c.reps_rings, c.reps_window) for c in full) for k in keys}
    cpu_s = {k: calls[k] * costs[k]["mean_ms"] / 1e3 for k in keys}
    overhead_s = len(full) * sum(overhead.values())
    default_cpu_s = sum(cpu_s[k] for k in DEFAULT_KEYS) + overhead_s
    result = {
        "sample": {"cases": args.cases, "reps_rings": THESIS_REPS_RINGS, "reps_window": THESIS_REPS_WINDOW,
                   "seed": 2026},
        "estimator_cost": costs,
        "overhead_s_per_case": overhead,
        "thesis_set_calls": calls,
        "projected_cpu_s": {**cpu_s, "campaign_overhead": overhead_s, "default_estimators_total": default_cpu_s},
        "projected_wall_min_on_2_workers": default_cpu_s / 2 / 60,
        "batching": batching_gain(cset, 50),
        "machine": {"python": platform.python_version(), "numpy": np.__version__,
                    "processor": platform.processor() or platform.machine(), "threads": 1,
                    "load_average": os.getloadavg()},
    }
    out = HERE / "results" / "eval.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(result, indent=2) + "\n")
    print(f"{'estimator':14s} {'mean ms':>8s} {'median':>7s} {'p90':>7s} {'calls':>10s} {'CPU min':>8s}")
    for k in keys:
        c = costs[k]
        print(f"{k:14s} {c['mean_ms']:8.2f} {c['median_ms']:7.2f} {c['p90_ms']:7.2f} {calls[k]:10,d} "
              f"{cpu_s[k] / 60:8.1f}")
    print("campaign overhead per case: " + ", ".join(f"{k} {1e3 * v:.2f} ms" for k, v in overhead.items())
          + f" ({overhead_s / 60:.1f} CPU min for the set)")
    print(f"projected, four default estimators: {default_cpu_s / 60:.0f} CPU min, "
          f"{result['projected_wall_min_on_2_workers']:.0f} min wall on 2 workers")
    for name, b in result["batching"].items():
        print(f"{name}: {b['per_window_ms']:.2f} ms a window alone, {b['batched_per_window_ms']:.3f} ms batched (50)")
    print(f"load average {os.getloadavg()[0]:.2f}; wrote {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
