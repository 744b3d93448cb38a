"""Latency of the parameter matchers on one core, against a plain numpy baseline and memory bandwidth.

Usage: python bench/bench_param_match.py [--toy] [--repeats N] [--miss-windows N]
  --toy  use the toy analytic ring set of tests/core (when the physics core is not available)
Writes bench/results/param_match.json and prints a table. The memory-bandwidth time is that of
reading an array of the set's size once with BLAS sdot (x . x), which streams it at the rate
a GEMV can at best. Also measures how often the
coarse-to-fine search misses the exhaustive optimum on noisy and on noiseless windows.
"""
import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"  # one core, set before numpy loads BLAS

import argparse  # noqa: E402
import json  # noqa: E402
import platform  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from tti_core.param_match_poisson import estimate_poisson  # noqa: E402
from tti_core.param_match_thesis import estimate_coarse_to_fine, estimate_exhaustive  # noqa: E402

HERE = Path(__file__).resolve().parent
READ_ONCE = "one read of a float32 array of the set's size (BLAS sdot)"
DEC_ALPHA_S = 1.0  # thesis 5.2.3: CPU time per parameter-matching estimate on a DEC Alpha
CELLS = [("ATM 5, 500 m/s, 1000 m, 50 mW/sr", 5, 500.0, 1000.0, 50.0),
         ("ATM 5, 500 m/s, 2000 m, 50 mW/sr", 5, 500.0, 2000.0, 50.0)]


def median_s(fn, windows, repeats: int) -> float:
    """Median wall time of fn(window) over repeats passes through windows (after one warm-up)."""
    fn(windows[0])
    times = []
    for _ in range(repeats):
        for z in windows:
            start = time.perf_counter()
            fn(z)
            times.append(time.perf_counter() - start)
    return float(np.median(times))


def plain_cosine_baseline(means: np.ndarray):
    """Eq. 3.6 as written, with no precomputed normalization: cosines over per-entry norms."""
    def search(z):
        z32 = np.asarray(z, dtype=np.float32).reshape(-1)
        return int(np.argmax((means @ z32) / (np.linalg.norm(means, axis=1) * np.linalg.norm(z32))))
    return search


def cell_entry(cset, atm: int, velocity_mps: float, range_m: float) -> int:
    a = int(np.flatnonzero(cset.atmospheres == atm)[0])
    v = int(np.flatnonzero(cset.velocities_mps == velocity_mps)[0])
    r = int(np.flatnonzero(cset.ranges_m == range_m)[0])
    return int(np.ravel_multi_index((a, v, r), cset.grid_shape))


def miss_rates(cset, rng, windows_per_cell: int) -> dict:
    """Fraction of windows where coarse-to-fine returns another entry than exhaustive."""
    same = lambda a, b: (a.range_m, a.velocity_mps, a.atmosphere_index) == (b.range_m, b.velocity_mps, b.atmosphere_index)
    out = {}
    for name, atm, velocity, range_m, intensity in CELLS:
        mean = intensity * cset.means[cell_entry(cset, atm, velocity, range_m)].astype(np.float64)
        misses = sum(not same(estimate_coarse_to_fine(z, cset), estimate_exhaustive(z, cset))
                     for z in rng.poisson(mean, size=(windows_per_cell, mean.size)))
        out[name] = {"windows": windows_per_cell, "missed": int(misses)}
    entries = rng.choice(cset.n_entries, windows_per_cell, replace=False)
    misses = sum(not same(estimate_coarse_to_fine(cset.means[e] * 100.0, cset), estimate_exhaustive(cset.means[e] * 100.0, cset))
                 for e in entries)
    out["noiseless, random grid entries"] = {"windows": windows_per_cell, "missed": int(misses)}
    return out


def load_set(toy: bool):
    if toy:
        sys.path.insert(0, str(HERE.parent / "tests" / "core"))
        from param_match_toy import toy_set
        return toy_set(), "toy analytic ring model (tests/core/param_match_toy.py)", None
    from tti_core.canonical_set import default_path, load_canonical_set
    cset = load_canonical_set(progress=True)
    return cset, "physics core", default_path()


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--toy", action="store_true", help="use the toy ring set instead of the physics")
    parser.add_argument("--repeats", type=int, default=20)
    parser.add_argument("--miss-windows", type=int, default=300)
    args = parser.parse_args(argv)
    cset, source, path = load_set(args.toy)
    rng = np.random.default_rng(2024)
    windows = [rng.poisson(intensity * cset.means[cell_entry(cset, atm, v, r)].astype(np.float64))
               for _, atm, v, r, intensity in CELLS for _ in range(5)]
    z32 = windows[0].astype(np.float32)
    flat = np.ones(cset.unit.size, dtype=np.float32)
    timings = {
        READ_ONCE: median_s(lambda _: flat @ flat, windows, args.repeats),
        "bare GEMV unit @ z": median_s(lambda _: cset.unit @ z32, windows, args.repeats),
        "plain numpy exhaustive baseline (eq. 3.6, norms per call)": median_s(plain_cosine_baseline(cset.means), windows,
                                                                             max(args.repeats // 4, 1)),
        "param_match/thesis_exhaustive": median_s(lambda z: estimate_exhaustive(z, cset), windows, args.repeats),
        "param_match/thesis (coarse-to-fine)": median_s(lambda z: estimate_coarse_to_fine(z, cset), windows, args.repeats),
        "param_match/poisson": median_s(lambda z: estimate_poisson(z, cset), windows, args.repeats),
    }
    bandwidth = cset.unit.nbytes / timings[READ_ONCE]
    result = {
        "set": source,
        "entries": cset.n_entries,
        "set_memory_MB": cset.nbytes / 1e6,
        "set_file_MB": path.stat().st_size / 1e6 if path and path.is_file() else None,
        "table_bytes_per_view_MB": cset.unit.nbytes / 1e6,
        "memory_bandwidth_GBps": bandwidth / 1e9,
        "median_latency_ms": {k: v * 1e3 for k, v in timings.items()},
        "speedup_vs_dec_alpha": {k: DEC_ALPHA_S / v for k, v in timings.items() if k.startswith("param_match")},
        "exhaustive_over_bandwidth_time": timings["param_match/thesis_exhaustive"]
        / timings[READ_ONCE],
        "exhaustive_vs_plain_baseline": timings["plain numpy exhaustive baseline (eq. 3.6, norms per call)"]
        / timings["param_match/thesis_exhaustive"],
        "coarse_to_fine_misses": miss_rates(cset, rng, args.miss_windows),
        "machine": {"python": platform.python_version(), "numpy": np.__version__, "processor": platform.processor(),
                    "threads": 1},
    }
    out = HERE / "results" / "param_match.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(result, indent=2) + "\n")
    print(f"set: {source}, {cset.n_entries} entries, {result['set_memory_MB']:.0f} MB loaded with views; "
          f"bandwidth {result['memory_bandwidth_GBps']:.1f} GB/s (one core)")
    print(f"{'what':62s} {'ms':>8s} {'x DEC Alpha':>12s}")
    for name, seconds in timings.items():
        alpha = f"{DEC_ALPHA_S / seconds:12.0f}" if name.startswith("param_match") else ""
        print(f"{name:62s} {seconds * 1e3:8.3f} {alpha}")
    print(f"exhaustive / one read of the set: {result['exhaustive_over_bandwidth_time']:.2f}; "
          f"plain baseline / exhaustive: {result['exhaustive_vs_plain_baseline']:.1f}")
    for name, miss in result["coarse_to_fine_misses"].items():
        print(f"coarse-to-fine missed the exhaustive optimum: {miss['missed']}/{miss['windows']} ({name})")
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
