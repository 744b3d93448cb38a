"""The real-time continuous-atmosphere estimators against the 27-preset ones, on the same windows.

Usage: python bench/bench_continuous_estimators.py [--cases N] [--draws M]

Windows: the first N cases of the world set (evaluation/cases.py: atmosphere, geometry and
intensity drawn over the prior box; at boresight) with M fast-path draws each from the exact
physics (seeded).
Each window goes through param_match/continuous and param_match/poisson (the rings) and
joint/continuous and joint/poisson (both streams), after a warm-up (models and lattices built),
on one core with one BLAS thread. Per estimator: CPU time per window (median, p90, p99, max),
90 % interval coverage with its binomial 95 % interval, mean squared z, the share of estimates
MISFIT and of the continuous estimators' windows that took the coarse lattice's quadrature (no
fits: iterations 0). Writes bench/results/continuous_estimators.json and prints it.
"""
import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"  # one core, set before numpy loads BLAS

import argparse  # noqa: E402
import json  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
from bench_joint_tracker import machine, percentiles  # noqa: E402
from scipy.stats import beta  # noqa: E402

from tti_core.estimate import Status  # noqa: E402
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

OUT = Path(__file__).parent / "results" / "continuous_estimators.json"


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


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=100)
    parser.add_argument("--draws", type=int, default=2)
    args = parser.parse_args(argv)
    model, presets, cset = continuous_stream_model(), default_model(), load_canonical_set()
    estimators = {
        "param_match/continuous": lambda rings, window: estimate_continuous(rings, model),
        "param_match/poisson": lambda rings, window: estimate_poisson(rings, cset),
        "joint/continuous": lambda rings, window: estimate_joint_continuous(rings, window, model),
        "joint/poisson": lambda rings, window: estimate_joint(rings, window, presets),
    }
    windows = list(world_windows(args.cases, args.draws))
    for run in estimators.values():  # warm-up: lattices, kernels
        run(*windows[0][1:])
    result = {"machine": machine(), "physics_hash": current_physics_hash(), "windows": len(windows),
              "cases": args.cases, "draws": args.draws}
    for name, run in estimators.items():
        ms, hits, z2, misfit, coarse = [], 0, [], 0, 0
        for tti_s, rings, window in windows:
            start = time.process_time()
            e = run(rings, window)
            ms.append(1e3 * (time.process_time() - start))
            misfit += e.status is Status.MISFIT
            coarse += e.iterations == 0
            if e.valid:
                hits += e.interval_lower_s <= tti_s <= e.interval_upper_s
                z2.append(((e.tti_s - tti_s) / e.standard_error_s) ** 2)
        result[name] = {"ms": percentiles(ms), "coverage_90": coverage(hits, len(windows)),
                        "mean_z2": float(np.mean(z2)), "misfit": misfit,
                        **({"coarse_path": coarse} if "continuous" in name else {})}
    OUT.write_text(json.dumps(result, indent=2) + "\n")
    print(json.dumps(result, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
