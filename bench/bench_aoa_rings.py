"""The aoa_rings node's per-frame computation (RingIntegrator.add: AOA on the 10-frame sum, ring
and window sums, binning) at 64, 128 and 256 pixels a side, against the same code at a baseline
revision, measured in the same run on the same frames, and checked to give the same numbers.

    scripts/run.sh python bench/bench_aoa_rings.py [--baseline-rev 735cd6e]

The baseline's tti_core is extracted with `git archive` into a temporary folder and timed in a
child process (its own imports); both sides render the same frames (seeded) of a bright source
at a sensor corner, where the rings span three sensors. One core (BLAS threads 1). Each is
timed warm (frame after frame) and cold (64 MB written between frames, evicting the caches, as
the imager, DDS and the other nodes do in the 10 ms between two frames of the live node: there
the time is the cold one). Writes bench/results/aoa_rings.json.
"""
from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # one core, as the targets are stated; set before numpy loads

import argparse  # noqa: E402
import hashlib  # noqa: E402
import json  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
SIZES = (64, 128, 256)
N_FRAMES = 400
WARM_UP = 20
EVICT_BYTES = 64 * 2**20  # twice the L3 of this machine kind (32 MB)


def frames(n_pixels: int) -> list[np.ndarray]:
    """N_FRAMES noisy frames of a 500 mW/sr source at a sensor corner, ATM 5, seeded."""
    from tti_core.physics.atmosphere import preset
    from tti_core.physics.engagement import Engagement
    from tti_core.physics.imager import Imager

    engagement = Engagement(500.0, 300.0, 3000.0, 0.785, 0.6155, preset(5), reference_time_s=0.0)
    renderer = Imager(n_pixels=n_pixels).renderer(engagement)
    rng = np.random.default_rng(n_pixels)
    return [renderer.sample(0.01 * (i + 1), rng).counts for i in range(N_FRAMES)]


def run_stream(stream: list[np.ndarray], evict: np.ndarray | None) -> tuple[np.ndarray, str]:
    """ms per RingIntegrator.add after the warm-up, and a digest of every output; evict, if given,
    is written over between frames."""
    from tti_core.streams.ring_stream import RingIntegrator

    integrator = RingIntegrator()
    seconds, digest = [], hashlib.sha256()
    for i, counts in enumerate(stream):
        if evict is not None:
            evict += 1
        start = time.thread_time()
        result = integrator.add(i, i * 10_000_000, counts, 65535)
        seconds.append(time.thread_time() - start)
        digest.update(np.array([result.aoa.azimuth_rad, result.aoa.elevation_rad]).tobytes())
        digest.update(np.concatenate((result.sums.sums, result.sums.pixels,
                                      [result.sums.window_sum, result.sums.window_pixels])).tobytes())
    return 1e3 * np.array(seconds[WARM_UP:]), digest.hexdigest()


def time_integrator() -> dict:
    """Per size, warm and cold: median and p99 ms of RingIntegrator.add, and the outputs' digest."""
    evict = np.zeros(EVICT_BYTES // 8)
    out = {}
    for n in SIZES:
        stream = frames(n)
        out[str(n)] = {}
        for label, buffer in (("warm", None), ("cold", evict)):
            ms, digest = run_stream(stream, buffer)
            out[str(n)][label] = {"median_ms": round(float(np.median(ms)), 4),
                                  "p99_ms": round(float(np.percentile(ms, 99)), 4), "outputs_sha256": digest}
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline-rev", default="735cd6e", help="git revision timed as the baseline "
                        "(default: the last commit before the tiled ring sums)")
    parser.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    opts = parser.parse_args()
    if opts.child:
        print(json.dumps(time_integrator()))
        return 0
    from bench_results import baseline_env, child_json, machine, write

    with baseline_env(opts.baseline_rev) as env:  # time_integrator() on the baseline's tti_core
        base = child_json(__file__, env=env)
    ours = time_integrator()
    result = {"frames": N_FRAMES, "scenario": "500 mW/sr at a sensor corner, 300 m/s from 3000 m, ATM 5",
              "baseline_rev": opts.baseline_rev, "ours": ours, "baseline": base,
              "speedup_median": {n: {k: round(base[n][k]["median_ms"] / ours[n][k]["median_ms"], 2) for k in ours[n]}
                                 for n in ours},
              "core_fraction_at_100_hz_cold": {n: round(ours[n]["cold"]["median_ms"] * 0.1, 4) for n in ours},
              "same_outputs": {n: all(base[n][k]["outputs_sha256"] == ours[n][k]["outputs_sha256"] for k in ours[n])
                               for n in ours},
              "machine": machine()}
    write("aoa_rings", result)
    print(json.dumps(result, indent=2))
    return 0 if all(result["same_outputs"].values()) else 1


if __name__ == "__main__":
    raise SystemExit(main())
