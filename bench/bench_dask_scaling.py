"""Campaign scaling: one campaign on a local process pool and on a Dask LocalCluster, with 1 and
2 workers each; the same rows everywhere, wall times and their ratios, and what a cluster run
costs per chunk (for the projection to more machines).

    scripts/run.sh python bench/bench_dask_scaling.py [--set thesis-small] [--reps 10] [--chunk-cases 12]

Chunks of 12 cases by default (the campaign's are 45): thesis-small then has 27 chunks, enough for
two workers to share evenly, as the full set's 540 chunks are for many. The cluster's workers get
MALLOC_MMAP_THRESHOLD_=32 MiB (README, Evaluation): a dask nanny starts its workers with
MALLOC_TRIM_THRESHOLD_=65536, which also freezes glibc's mmap threshold at 128 KiB, so every large
numpy temporary is mapped and unmapped again, and a chunk took 1.6 times as long (8.0 against
4.9 s); the 1-worker cluster is also run without it, to show that.

Every run starts its workers cold (a pool is spawned per run; a cluster's workers import the
package on their first chunk), as a user's run does. Per chunk: the compute time (the 1-worker
local wall / chunks), the scheduler's overhead (the round trip of a task that returns at once,
carrying a chunk's arguments out and a result's bytes back, 200 of them on the 1-worker
cluster), and the bytes shipped (a chunk's pickled arguments out, its pickled result back).
Projection for W workers: wall ~ chunks x compute / W + chunks x overhead.
Writes bench/results/dask_scaling.json.
"""
from __future__ import annotations

import argparse
import math
import os
import pickle
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_results import machine, write  # noqa: E402
from tti_core.evaluation.cases import named_set, with_reps  # noqa: E402
from tti_core.evaluation.estimators import DEFAULT_KEYS  # noqa: E402
from tti_core.evaluation.runner import CHUNK_CASES, chunks, evaluate_chunk, run  # noqa: E402


def same_rows(left: list[dict], right: list[dict]) -> bool:
    """Every field equal (NaN equal to NaN)."""
    def same(a, b):
        return a == b or (isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b))
    return len(left) == len(right) and all(x.keys() == y.keys() and all(same(x[k], y[k]) for k in x)
                                           for x, y in zip(left, right))


#: glibc's largest dynamic mmap threshold, for the cluster's workers (see the module docstring)
MMAP_THRESHOLD = str(32 * 2**20)


def timed(label: str, cases, chunk_size: int, **kwargs) -> tuple[float, list[dict]]:
    """(wall s, rows) of the campaign on cases, run as `run(**kwargs)` directs."""
    start = time.perf_counter()
    campaign = run(cases, DEFAULT_KEYS, progress=False, chunk_size=chunk_size, **kwargs)
    wall = time.perf_counter() - start
    print(f"{label}: {wall:.1f} s", flush=True)
    return wall, campaign.rows


def echo(sent: bytes, returned: int) -> bytes:
    """A task as cheap as a task gets, shipping what a chunk ships."""
    return bytes(returned)


def on_cluster(cases, chunk_size: int, workers: int, sent: int, returned: int,
               mmap_threshold: str | None = MMAP_THRESHOLD) -> tuple[float, list[dict], float]:
    """(wall, rows) of the campaign on a LocalCluster of `workers` (their MALLOC_MMAP_THRESHOLD_,
    None for the nanny's default environment), and the round trip of one no-op task carrying a
    chunk's bytes [s]."""
    import distributed

    if mmap_threshold is None:
        os.environ.pop("MALLOC_MMAP_THRESHOLD_", None)
    else:
        os.environ["MALLOC_MMAP_THRESHOLD_"] = mmap_threshold  # the nannies pass it on to their workers
    with distributed.LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address=None) as cluster:
        wall, rows = timed(f"dask {workers}", cases, chunk_size, scheduler=cluster.scheduler_address)
        with distributed.Client(cluster.scheduler_address) as client:
            client.gather(client.map(echo, [bytes(sent)] * 10, returned=returned, pure=False))  # connections up
            start = time.perf_counter()
            client.gather(client.map(echo, [bytes(sent)] * 200, returned=returned, pure=False))
            round_trip = (time.perf_counter() - start) / 200
    return wall, rows, round_trip


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--set", default="thesis-small")
    parser.add_argument("--reps", type=int, default=10)
    parser.add_argument("--chunk-cases", type=int, default=12)
    opts = parser.parse_args()
    cases, size = with_reps(named_set(opts.set), opts.reps), opts.chunk_cases
    parts = chunks(cases, size)
    sent = int(sum(len(pickle.dumps((part, tuple(DEFAULT_KEYS), "fast"))) for part in parts[:3]) / 3)
    back = int(sum(len(pickle.dumps(evaluate_chunk(part, DEFAULT_KEYS))) for part in parts[:3]) / 3)
    walls, rows, round_trips = {}, {}, {}
    for workers in (1, 2):
        walls[f"local_{workers}"], rows[f"local_{workers}"] = timed(f"local {workers}", cases, size, workers=workers)
        walls[f"dask_{workers}"], rows[f"dask_{workers}"], round_trips[workers] = on_cluster(cases, size, workers,
                                                                                              sent, back)
    walls["dask_1_nanny_malloc"], rows["dask_1_nanny_malloc"], _ = on_cluster(cases, size, 1, sent, back,
                                                                              mmap_threshold=None)
    identical = {name: same_rows(rows["local_1"], r) for name, r in rows.items()}
    compute_s = walls["local_1"] / len(parts)
    results = {
        "set": opts.set, "reps": opts.reps, "cases": len(cases), "chunks": len(parts), "chunk_cases": size,
        "campaign_chunk_cases": CHUNK_CASES, "worker_mmap_threshold": MMAP_THRESHOLD,
        "estimators": list(DEFAULT_KEYS), "wall_s": {k: round(v, 2) for k, v in walls.items()},
        "speedup_2_workers": {"local": round(walls["local_1"] / walls["local_2"], 3),
                              "dask": round(walls["dask_1"] / walls["dask_2"], 3)},
        "dask_over_local": {w: round(walls[f"dask_{w}"] / walls[f"local_{w}"], 3) for w in (1, 2)},
        "identical_rows_to_local_1": identical,
        "per_chunk": {"compute_s": round(compute_s, 3), "scheduler_round_trip_s": round(round_trips[1], 5),
                      "bytes_sent": sent, "bytes_returned": back},
        "projection_note": "wall(W) ~ chunks x compute_s / W + chunks x scheduler_round_trip_s",
        "machine": machine(),
    }
    write("dask_scaling", results)
    print(results)
    return 0 if all(identical.values()) else 1


if __name__ == "__main__":
    raise SystemExit(main())
