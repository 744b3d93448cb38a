"""joint/continuous_exact against joint/poisson: latency per window on one core, same windows, same run.

Usage: python bench/bench_joint_exact.py [--draws N]
Windows: the thesis cells (docs/design.md 8) at 50 mW/sr in ATM 5 and in X1's off-grid atmosphere
(20 ppb, 12 km, rural), and the X1 atmosphere at 15 and 150 mW/sr; N fast-path draws each
(seeded). Both estimators after a warm-up (their models built), one BLAS thread; the cost of
joint/continuous_exact is dominated by its annulus-table builds (about 5 ms each), so the table count
per window is recorded beside the time. Writes bench/results/joint_exact.json and prints it.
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

from tti_core.estimators.joint.continuous_exact import continuous_model, estimate_joint_continuous  # noqa: E402
from tti_core.estimators.joint.poisson import estimate_joint  # noqa: E402
from tti_core.estimators.param_match.canonical_set import current_physics_hash  # noqa: E402
from tti_core.evaluation.cases import THESIS_CELLS  # noqa: E402
from tti_core.evaluation.sampling import draw_fast  # noqa: E402
from tti_core.evaluation.signals import signal_model, stream_means  # noqa: E402
from tti_core.physics.atmosphere import Atmosphere, preset  # noqa: E402

OUT = Path(__file__).parent / "results" / "joint_exact.json"
SETTINGS = ((preset(5), 50.0), (Atmosphere(20.0, 12.0, "rural"), 15.0), (Atmosphere(20.0, 12.0, "rural"), 50.0),
            (Atmosphere(20.0, 12.0, "rural"), 150.0))


def main(argv=None) -> int:
    args = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    args.add_argument("--draws", type=int, default=2)
    draws = args.parse_args(argv).draws
    model = continuous_model()
    windows = []
    for index, (atmosphere, j) in enumerate(SETTINGS):
        sm = signal_model(atmosphere)
        for c, (v, r) in enumerate(THESIS_CELLS):
            d = draw_fast(stream_means(sm, j, v, r), draws, 1000 * index + c)
            windows += [(d.rings[k], d.window[k]) for k in range(draws)]
    estimate_joint(*windows[0], model.presets)  # warm-up: coarse lattice, kernels
    estimate_joint_continuous(*windows[0], model)
    poisson_ms, continuous_ms, tables = [], [], []
    for rings, window in windows:
        start = time.perf_counter()
        estimate_joint(rings, window, model.presets)
        poisson_ms.append(1e3 * (time.perf_counter() - start))
        start = time.perf_counter()
        e = estimate_joint_continuous(rings, window, model)
        continuous_ms.append(1e3 * (time.perf_counter() - start))
        tables.append(e.iterations)
    result = {"machine": machine(), "physics_hash": current_physics_hash(), "windows": len(windows),
              "joint_poisson": percentiles(poisson_ms), "joint_continuous": percentiles(continuous_ms),
              "median_ratio": float(np.median(continuous_ms) / np.median(poisson_ms)),
              "tables_per_window": {"median": float(np.median(tables)), "max": int(np.max(tables))},
              "ms_per_table": float(np.sum(continuous_ms) / max(np.sum(tables), 1))}
    OUT.write_text(json.dumps(result, indent=2) + "\n")
    print(json.dumps(result, indent=2))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
