"""Run a campaign: cases in chunks, on a local process pool or on a Dask cluster.

A chunk holds cases that share an atmosphere and AOA (at most CHUNK_CASES), so its noiseless
means and Cramer-Rao bounds are one vectorized call each and its signal model is built once per
worker. Each case's draws depend only on its seed (sampling.py), and rows are put back in case
order, so the numbers are identical whatever the number of workers (a test checks it). That
needs one BLAS thread in every process that computes (a multi-threaded BLAS sums in another
order and changes last bits), so chunks always run in worker processes started with one BLAS
thread, never in the calling process; Dask workers started by a nanny get one BLAS thread by
default (distributed.nanny.pre-spawn-environ). Across machines with other CPUs, BLAS kernels may
still differ in the last bits. Estimator time is measured per chunk and reported apart from the results, which
hold no timing and so are byte-identical on a rerun. With a checkpoint directory every finished
chunk is saved there, and a rerun of the same campaign (same cases, estimators and path) loads
the saved chunks instead of computing them again: a long campaign survives an interruption. A
saved chunk is only reused by the same code and physics (code_digest: the tti_core sources but
the report's, and the physics hash), so chunks saved before an estimator changed are recomputed.

Chunks are started in a seeded shuffled order, so that the progress bar's rate (the average since
the start) is that of a sample of the whole campaign and its time remaining honest early: in case
order, the chunks of one atmosphere and AOA come together and cost alike. A worker that dies, a
scheduler that cannot be reached or a saved chunk that cannot be read stops nothing silently:
CampaignError says what happened in one line, no partial campaign is returned, and the chunks
finished before are in the checkpoint for the next run.
"""
from __future__ import annotations

import hashlib
import os
import pickle
import random
import sys
import time
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from contextlib import contextmanager
from dataclasses import asdict, dataclass, field, replace
from functools import lru_cache
from multiprocessing import get_context
from pathlib import Path

from tqdm import tqdm

from tti_core.estimate import Estimate, Status, invalid

from .cases import Case
from .crlb import tti_bounds
from .estimators import estimators
from .metrics import case_metrics
from .sampling import Draws, draw_fast, draw_full
from .signals import StreamMeans, signal_model, stream_means

CHUNK_CASES = 45
#: Seed of the order chunks are started in (the numbers do not depend on it).
ORDER_SEED = 1996
#: How long to try to reach a dask scheduler before giving up [s].
SCHEDULER_CONNECT_S = 20.0
PATHS = ("fast", "full")
#: One BLAS thread per worker process: the workers are the parallelism.
_SINGLE_THREAD = {k: "1" for k in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")}


class CampaignError(RuntimeError):
    """A campaign that could not finish: one line on what happened and how to resume."""


class _DaskWorkersDied(RuntimeError):
    """The dask workers that ran one chunk died, as many times as the scheduler allows."""


@dataclass
class ChunkResult:
    """Rows (one per case and estimator, case order) and bound rows (one per case) of a chunk,
    with the estimators' summed compute time and call counts."""

    rows: list[dict]
    bounds: list[dict]
    seconds: dict[str, float] = field(default_factory=dict)
    calls: dict[str, int] = field(default_factory=dict)
    code: str = ""  # code_digest() of the worker that computed it


def chunks(cases: Sequence[Case], size: int = CHUNK_CASES) -> list[list[tuple[int, Case]]]:
    """(index, case) lists of at most size cases sharing an atmosphere and AOA, in case order."""
    groups: dict[tuple, list[tuple[int, Case]]] = {}
    for index, case in enumerate(cases):
        groups.setdefault(case.atmosphere_key, []).append((index, case))
    return [members[i:i + size] for members in groups.values() for i in range(0, len(members), size)]


def evaluate_chunk(chunk: list[tuple[int, Case]], keys: Sequence[str], path: str = "fast") -> ChunkResult:
    """Draw, estimate and score every case of one chunk (all sharing an atmosphere and AOA)."""
    chosen = estimators(keys)
    first = chunk[0][1]
    atmosphere = first.make_atmosphere()
    model = signal_model(atmosphere, first.azimuth_deg, first.elevation_deg)
    j, v, r = ([getattr(c, name) for _, c in chunk] for name in ("intensity_mw_sr", "velocity_mps", "range_m"))
    means = stream_means(model, j, v, r)
    bounds = tti_bounds(atmosphere, first.azimuth_deg, first.elevation_deg, j, v, r)
    result = ChunkResult(rows=[], bounds=[], code=_worker_code())
    for k, (index, case) in enumerate(chunk):
        reps = max(e.reps(case.reps_rings, case.reps_window) for e in chosen)
        draws = case_draws(case, StreamMeans(rings=means.rings[k], window=means.window[k]), reps, path)
        case_fields = {"index": index, **asdict(case), "tti_s": case.tti_s}
        result.bounds.append({**case_fields, **{f"crlb_{s}_s": float(b[k]) for s, b in bounds.known.items()},
                              **{f"crlb_{s}_atm_s": float(b[k]) for s, b in bounds.nuisance.items()}})
        for est in chosen:
            n = est.reps(case.reps_rings, case.reps_window)
            start = time.perf_counter()
            try:
                estimates = est.estimate(draws, n)
            except Exception as err:
                err.add_note(f"tti-eval: estimator {est.key} on case {case.case} (seed {case.seed}, path {path})")
                raise
            result.seconds[est.key] = result.seconds.get(est.key, 0.0) + time.perf_counter() - start
            estimates = as_the_nodes_publish(est.method, draws, estimates)
            result.calls[est.key] = result.calls.get(est.key, 0) + n
            row = {**case_fields, "estimator": est.key, "method": est.method, "stream": est.stream,
                   "path": path, **case_metrics(estimates, case.tti_s),
                   "crlb_s": float(bounds.known[est.crlb_stream][k]),
                   "crlb_atm_s": float(bounds.nuisance[est.crlb_stream][k])}
            row["rms_over_crlb"] = row["rms_s"] / row["crlb_s"]
            result.rows.append(row)
    return result


def case_means(case: Case) -> StreamMeans:
    """One case's expected streams, from the model of its atmosphere and AOA (the means a chunk
    computes for all its cases at once)."""
    model = signal_model(case.make_atmosphere(), case.azimuth_deg, case.elevation_deg)
    means = stream_means(model, [case.intensity_mw_sr], [case.velocity_mps], [case.range_m])
    return StreamMeans(rings=means.rings[0], window=means.window[0])


def case_draws(case: Case, means: StreamMeans, reps: int, path: str = "fast") -> Draws:
    """reps repetitions of one case's streams as a campaign draws them (the first k are the same for
    any reps >= k): fast, from its means and seed; full, through the imager."""
    if path == "fast":
        return replace(draw_fast(means, reps, case.seed), azimuth_deg=case.azimuth_deg,
                       elevation_deg=case.elevation_deg)
    return draw_full(case, reps)


def as_the_nodes_publish(method: str, draws: Draws, estimates: list[Estimate]) -> list[Estimate]:
    """The estimates with those of saturated or lost repetitions (full path) replaced by what the
    estimator nodes publish there: SATURATED, or nothing at all (a window reset), counted as
    INSUFFICIENT_DATA."""
    out = []
    for i, e in enumerate(estimates):
        if draws.saturated[i]:
            e = invalid(method, Status.SATURATED, "saturated pixels in the window: counts biased low")
        elif draws.lost[i]:
            e = invalid(method, Status.INSUFFICIENT_DATA, "the aoa_rings code lost the source in this window")
        out.append(e)
    return out


@dataclass
class Campaign:
    """All rows in case order, the bounds per case, and timing: per-estimator compute seconds and
    calls summed over workers (resumed chunks included), and this run's wall time (resumed chunks
    not included)."""

    rows: list[dict]
    bounds: list[dict]
    seconds: dict[str, float]
    calls: dict[str, int]
    wall_s: float
    workers: int
    resumed_chunks: int
    chunks: int


@contextmanager
def _single_threaded_children():
    """Environment that spawned workers inherit: one BLAS thread each."""
    saved = {k: os.environ.get(k) for k in _SINGLE_THREAD}
    os.environ.update(_SINGLE_THREAD)
    try:
        yield
    finally:
        for k, value in saved.items():
            if value is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = value


def run(cases: Sequence[Case], keys: Sequence[str], path: str = "fast", workers: int | None = None,
        scheduler: str | None = None, progress: bool = True, chunk_size: int = CHUNK_CASES,
        checkpoint: Path | None = None) -> Campaign:
    """Evaluate every case with every estimator of keys.

    workers: local worker processes (default: all cores); scheduler: the address of a
    dask.distributed scheduler (e.g. tcp://10.0.0.5:8786), used instead of local processes;
    checkpoint: a directory where finished chunks are kept and reloaded (see the module docstring).
    """
    estimators(keys)  # refuse unknown keys before any work
    if path not in PATHS:
        raise ValueError(f"path = {path!r} is not accepted: choose one of {', '.join(PATHS)}")
    parts = chunks(cases, chunk_size)
    code = code_digest()
    store = _Checkpoint(checkpoint, keys, path, code) if checkpoint else None
    results: list[ChunkResult | None] = [store.load(part) if store else None for part in parts]
    todo = [i for i, r in enumerate(results) if r is None]
    if store and len(todo) == len(parts):
        store.say_if_foreign(parts)
    random.Random(ORDER_SEED).shuffle(todo)
    # smoothing 0: the rate is the average since the start, over chunks in shuffled order
    bar = tqdm(total=len(cases), initial=sum(len(p) for p, r in zip(parts, results) if r is not None), unit="case",
               desc="tti-eval", disable=not progress, smoothing=0)

    def done(i: int, result: ChunkResult):
        if result.code != code:  # a cluster's worker with another revision or other tables
            raise CampaignError(_stopped(f"a worker runs other code or physics than this client (code digest "
                                         f"{result.code[:12] or 'none'}, here {code[:12]}): install the same "
                                         "revision and tables on every worker", results, store))
        results[i] = result
        if store:
            store.save(parts[i], result)
        bar.update(len(parts[i]))

    start = time.perf_counter()
    try:
        if scheduler:
            workers = _run_dask([parts[i] for i in todo], keys, path, scheduler, lambda k, r: done(todo[k], r))
        else:
            workers = workers or os.cpu_count() or 1
            if todo:
                with _single_threaded_children(), ProcessPoolExecutor(workers, mp_context=get_context("spawn")) as pool:
                    try:
                        futures = {pool.submit(evaluate_chunk, parts[i], tuple(keys), path): i for i in todo}
                        for future in as_completed(futures):
                            done(futures[future], future.result())
                    except BaseException:  # stop now: the pool's exit would first run every chunk still queued
                        pool.shutdown(cancel_futures=True)
                        raise
    except BrokenProcessPool as err:
        raise CampaignError(_stopped("a worker process died (killed, or out of memory)", results, store)) from err
    except _DaskWorkersDied as err:
        raise CampaignError(_stopped(str(err), results, store)) from err
    finally:
        bar.close()
    return _collect(results, time.perf_counter() - start, workers, len(parts) - len(todo))


def _stopped(what: str, results: list, store) -> str:
    """The line a stopped campaign ends with: what happened, how far it got, how to go on."""
    finished = sum(r is not None for r in results)
    resume = ("they are in the checkpoint: run the same command again to resume" if store
              else "run with --checkpoint to keep finished chunks across a failure")
    return f"{what}; {finished} of {len(results)} chunks had finished, {resume}"


#: Modules of the evaluation package that only read or present results: editing them keeps checkpoints.
_REPORT_ONLY = ("cli.py", "figures.py", "report.py", "results.py")


def code_digest() -> str:
    """SHA-256 of what a chunk's numbers depend on besides its cases: every tti_core source file
    (the report's modules excepted) and the physics behind the tables (scattering_tables.physics_hash)."""
    from tti_core.physics.scattering_tables import physics_hash

    package = Path(__file__).resolve().parents[1]
    digest = hashlib.sha256(physics_hash().encode())
    for source in sorted(package.rglob("*.py")):
        relative = source.relative_to(package)
        if relative.parts[0] == "evaluation" and relative.name in _REPORT_ONLY:
            continue
        digest.update(str(relative).encode() + b"\0" + source.read_bytes())
    return digest.hexdigest()


@lru_cache(maxsize=1)
def _worker_code() -> str:
    """code_digest() once per worker process."""
    return code_digest()


class _Checkpoint:
    """Finished chunks as pickles named by a digest of (chunk cases, estimators, path, code: the run's code_digest)."""

    def __init__(self, directory: Path, keys: Sequence[str], path: str, code: str):
        self.directory = Path(directory)
        self.directory.mkdir(parents=True, exist_ok=True)
        self.tag = repr((tuple(keys), path, code))

    def _file(self, part) -> Path:
        digest = hashlib.sha256((self.tag + repr(part)).encode()).hexdigest()[:24]
        return self.directory / f"chunk-{digest}.pkl"

    def load(self, part) -> ChunkResult | None:
        """The saved result of a chunk; None (computed again, said in one line) if it is missing,
        unreadable or not this chunk's."""
        file = self._file(part)
        if not file.is_file():
            return None
        try:
            result = pickle.loads(file.read_bytes())
        except Exception as err:  # a truncated or foreign file: any unpickling error
            print(f"tti-eval: {file}: unreadable ({type(err).__name__}: {err}); its chunk is computed again",
                  file=sys.stderr)
            return None
        if not isinstance(result, ChunkResult) or [b["index"] for b in result.bounds] != [i for i, _ in part]:
            print(f"tti-eval: {file}: not the result of its chunk; computed again", file=sys.stderr)
            return None
        return result

    def say_if_foreign(self, parts) -> None:
        """One line if the directory holds saved chunks but none of this run's (other code, physics,
        estimators or path): every chunk is computed again, the others are left as they are."""
        ours = {self._file(part).name for part in parts}
        foreign = [f for f in self.directory.glob("chunk-*.pkl") if f.name not in ours]
        if foreign:
            print(f"tti-eval: {self.directory}: {len(foreign)} saved chunks are from other code, physics, estimators "
                  "or path; every chunk is computed again", file=sys.stderr)

    def save(self, part, result: ChunkResult):
        file = self._file(part)
        partial = file.with_suffix(".partial")
        partial.write_bytes(pickle.dumps(result))
        os.replace(partial, file)


def _run_dask(parts, keys, path: str, scheduler: str, done) -> int:
    """Evaluate parts on a dask.distributed cluster; done(k, result) as each finishes."""
    from distributed import Client, KilledWorker
    from distributed import as_completed as dask_completed

    try:
        client = Client(scheduler, timeout=SCHEDULER_CONNECT_S)
    except ValueError as err:
        raise CampaignError(f"--scheduler {scheduler}: not a dask scheduler address ({err})") from err
    except OSError as err:  # refused or timed out
        raise CampaignError(f"--scheduler {scheduler}: cannot reach the dask scheduler within "
                            f"{SCHEDULER_CONNECT_S:g} s ({type(err).__name__}: {err})") from err
    with client:
        futures = client.map(evaluate_chunk, parts, keys=tuple(keys), path=path, pure=False)
        where = {f.key: k for k, f in enumerate(futures)}
        try:
            for future in dask_completed(futures):
                done(where[future.key], future.result())
        except KilledWorker as err:
            raise _DaskWorkersDied(f"dask workers died on one chunk as often as the scheduler allows ({err})") from err
        return len(client.scheduler_info().get("workers", {})) or 1


def _collect(results: list[ChunkResult], wall_s: float, workers: int, resumed: int) -> Campaign:
    rows = sorted((row for r in results for row in r.rows), key=lambda row: row["index"])
    bounds = sorted((row for r in results for row in r.bounds), key=lambda row: row["index"])
    seconds: dict[str, float] = {}
    calls: dict[str, int] = {}
    for r in results:
        for key, value in r.seconds.items():
            seconds[key] = seconds.get(key, 0.0) + value
            calls[key] = calls.get(key, 0) + r.calls[key]
    return Campaign(rows=rows, bounds=bounds, seconds=seconds, calls=calls, wall_s=wall_s, workers=workers,
                    resumed_chunks=resumed, chunks=len(results))
