"""The real-time continuous-atmosphere estimators against the 27-preset ones, on the same windows.

Usage: python bench/bench_continuous_estimators.py [--cases N] [--draws M] [--baseline-rev REV [--rounds K]]

Windows: the first N cases of the world set (evaluation/cases.py: atmosphere, geometry and
intensity drawn over the prior box; at boresight) with M fast-path draws each from the exact
physics (seeded).
Each window goes through param_match/continuous and param_match/poisson (the rings) and
joint/continuous and joint/poisson (both streams), after a warm-up (models and lattices built),
on one core with one BLAS thread. Per estimator: CPU time per window (median, p90, p99, max),
90 % interval coverage with its binomial 95 % interval, mean squared z, the share of estimates
MISFIT and of the continuous estimators' windows that took the coarse lattice's quadrature (no
fits: iterations 0). curve_fit/continuous (the same marginalizer on the window stream) is timed too.

With --baseline-rev, the continuous estimators of that git revision (its src/ extracted with git
archive) and of this tree run on the same windows in child processes, alternately, K rounds each;
a window's time is its least over the rounds (a shared machine's noise only adds), and the
estimates of both are compared against the baseline's own standard error.
Writes bench/results/continuous_estimators.json and prints it.
"""
import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"  # one core, set before numpy loads BLAS

import argparse  # noqa: E402
import json  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402
from bench_joint_tracker import percentiles  # noqa: E402
from bench_results import baseline_env, child_json, machine, write  # noqa: E402
from scipy.stats import beta  # noqa: E402

from tti_core.estimate import Status  # noqa: E402
from tti_core.estimators.curve_fit.continuous import fit_continuous  # noqa: E402
from tti_core.estimators.joint.continuous import estimate_joint_continuous  # noqa: E402
from tti_core.estimators.joint.model import default_model  # noqa: E402
from tti_core.estimators.joint.poisson import estimate_joint  # noqa: E402
from tti_core.estimators.param_match.canonical_set import current_physics_hash, load_canonical_set  # noqa: E402
from tti_core.estimators.param_match.continuous import estimate_continuous  # noqa: E402
from tti_core.estimators.param_match.poisson import estimate_poisson  # noqa: E402
from tti_core.evaluation.cases import world_set  # noqa: E402
from tti_core.evaluation.sampling import draw_fast  # noqa: E402
from tti_core.evaluation.signals import StreamMeans, signal_model, stream_means  # noqa: E402
from tti_core.streams.continuous_model import continuous_stream_model  # noqa: E402

def world_windows(n_cases: int, draws: int):
    """(true TTI s, rings (20, 3), window (200,)) of the first n_cases world cases, draws each."""
    for case in world_set()[:n_cases]:
        means = stream_means(signal_model(case.make_atmosphere()), [case.intensity_mw_sr], [case.velocity_mps],
                             [case.range_m])  # at boresight, the AOA the models here are built for
        d = draw_fast(StreamMeans(rings=means.rings[0], window=means.window[0]), draws, case.seed)
        for i in range(draws):
            yield case.tti_s, d.rings[i], d.window[i]


def coverage(hits: int, n: int) -> dict:
    """The share covered and its Clopper-Pearson 95 % interval."""
    low = beta.ppf(0.025, hits, n - hits + 1) if hits else 0.0
    high = beta.ppf(0.975, hits + 1, n - hits) if hits < n else 1.0
    return {"covered": hits, "of": n, "share": hits / n, "ci95": [float(low), float(high)]}


def continuous_estimators(model) -> dict:
    """The real-time continuous estimators, each a function of a window's (rings, window frames)."""
    return {
        "param_match/continuous": lambda rings, window: estimate_continuous(rings, model),
        "joint/continuous": lambda rings, window: estimate_joint_continuous(rings, window, model),
        "curve_fit/continuous": lambda rings, window: fit_continuous(window, 0.01 * np.arange(1, window.size + 1),
                                                                     model=model),
    }


def timed(run, windows) -> list:
    """(CPU ms, estimate) of run on each (true TTI, rings, window), in order."""
    out = []
    for _, rings, window in windows:
        start = time.process_time()
        e = run(rings, window)
        out.append((1e3 * (time.process_time() - start), e))
    return out


def run_child(cases: int, draws: int) -> dict:
    """Per continuous estimator: CPU ms, TTI, standard error and status of every window, in order."""
    runs = continuous_estimators(continuous_stream_model())
    windows = list(world_windows(cases, draws))
    out = {}
    for name, run in runs.items():
        run(*windows[0][1:])  # warm-up: the lattice of its mode
        out[name] = [[ms, e.tti_s, e.standard_error_s, int(e.status)] for ms, e in timed(run, windows)]
    return out


def against_baseline(rev: str, cases: int, draws: int, rounds: int) -> dict:
    """This tree's continuous estimators against revision rev's on the same windows (module docstring)."""
    args = ("--cases", str(cases), "--draws", str(draws))
    runs = {"baseline": [], "ours": []}
    with baseline_env(rev) as base_env:
        env = {"baseline": base_env, "ours": None}
        for _ in range(rounds):
            for side in runs:
                runs[side].append(child_json(__file__, args, env[side]))
    out = {"baseline_rev": rev, "rounds": rounds}
    for name in runs["ours"][0]:
        base, ours = (np.array([r[name] for r in runs[side]], dtype=float) for side in ("baseline", "ours"))
        base_ms, ours_ms = base[:, :, 0].min(axis=0), ours[:, :, 0].min(axis=0)
        sd = base[0, :, 2]
        both = np.isfinite(sd) & (sd > 0) & np.isfinite(ours[0, :, 1]) & np.isfinite(base[0, :, 1])
        out[name] = {"baseline_ms": percentiles(base_ms), "ours_ms": percentiles(ours_ms),
                     "median_ratio": float(np.median(ours_ms) / np.median(base_ms)),
                     "total_cpu_ratio": float(ours_ms.sum() / base_ms.sum()),
                     "status_differences": int(np.sum(base[0, :, 3] != ours[0, :, 3])),
                     "max_tti_difference_over_sd": float(np.max(np.abs(ours[0, both, 1] - base[0, both, 1]) / sd[both],
                                                                 initial=0.0))}
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=100)
    parser.add_argument("--draws", type=int, default=2)
    parser.add_argument("--baseline-rev", help="git revision whose continuous estimators are timed beside these")
    parser.add_argument("--rounds", type=int, default=2, help="alternating runs of each side (--baseline-rev)")
    parser.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.child:
        print(json.dumps(run_child(args.cases, args.draws)))
        return 0
    model, presets, cset = continuous_stream_model(), default_model(), load_canonical_set()
    estimators = {
        **continuous_estimators(model),
        "param_match/poisson": lambda rings, window: estimate_poisson(rings, cset),
        "joint/poisson": lambda rings, window: estimate_joint(rings, window, presets),
    }
    windows = list(world_windows(args.cases, args.draws))
    for run in estimators.values():  # warm-up: lattices, kernels
        run(*windows[0][1:])
    result = {"machine": machine(), "physics_hash": current_physics_hash(), "windows": len(windows),
              "cases": args.cases, "draws": args.draws}
    for name, run in estimators.items():
        ms, hits, z2, misfit, coarse = [], 0, [], 0, 0
        for (tti_s, _, _), (window_ms, e) in zip(windows, timed(run, windows)):
            ms.append(window_ms)
            misfit += e.status is Status.MISFIT
            coarse += e.iterations == 0
            if e.valid:
                hits += e.interval_lower_s <= tti_s <= e.interval_upper_s
                z2.append(((e.tti_s - tti_s) / e.standard_error_s) ** 2)
        result[name] = {"ms": percentiles(ms), "coverage_90": coverage(hits, len(windows)),
                        "mean_z2": float(np.mean(z2)), "misfit": misfit,
                        **({"coarse_path": coarse} if "continuous" in name else {})}
    if args.baseline_rev:
        result["against_baseline"] = against_baseline(args.baseline_rev, args.cases, args.draws, args.rounds)
    write("continuous_estimators", result)
    print(json.dumps(result, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
