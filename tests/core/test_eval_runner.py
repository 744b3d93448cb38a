"""The campaign runner: identical numbers whatever the workers (in process, a process pool, a Dask
LocalCluster), identical files on a rerun, a checkpointed run that resumes, and a campaign that
stops (a worker killed, no scheduler, a damaged checkpoint) in one line."""
import math
import multiprocessing
import os
import signal
import threading
import time

import pytest

from tti_core.evaluation import runner
from tti_core.evaluation.cases import thesis_small_set, with_reps
from tti_core.evaluation.cli import main
from tti_core.evaluation.estimators import DEFAULT_KEYS
from tti_core.evaluation.runner import CampaignError, chunks, run

#: 6 cases in two atmospheres (two chunks of 3 at chunk_size 3, so pools have work to split).
CASES = with_reps([c for c in thesis_small_set() if c.atmosphere in (4, 6) and c.velocity_mps == 750.0
                   and c.intensity_mw_sr == 50.0 and c.range_m in (1000.0, 2500.0, 4000.0)], 3)


def same(a, b) -> bool:
    return a == b or (isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b))


def assert_same_rows(left, right):
    assert len(left) == len(right)
    for x, y in zip(left, right):
        assert x.keys() == y.keys()
        bad = [k for k in x if not same(x[k], y[k])]
        assert not bad, (x["case"], x.get("estimator"), {k: (x[k], y[k]) for k in bad})


@pytest.fixture(scope="module")
def serial():
    return run(CASES, DEFAULT_KEYS, workers=1, progress=False, chunk_size=3)


def test_rows_come_in_case_order_with_every_estimator(serial):
    assert len(CASES) == 6 and len(chunks(CASES, 3)) == 2
    assert [(r["case"], r["estimator"]) for r in serial.rows] == [(c.case, k) for c in CASES for k in DEFAULT_KEYS]
    assert [b["case"] for b in serial.bounds] == [c.case for c in CASES]
    assert all(r["reps"] == 3 for r in serial.rows)
    assert serial.calls == {k: 18 for k in DEFAULT_KEYS}


def test_a_process_pool_gives_the_same_numbers(serial):
    pooled = run(CASES, DEFAULT_KEYS, workers=2, progress=False, chunk_size=3)
    assert pooled.workers == 2
    assert_same_rows(serial.rows, pooled.rows)
    assert_same_rows(serial.bounds, pooled.bounds)


def test_a_dask_local_cluster_gives_the_same_numbers(serial):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address=None) as cluster:
        on_dask = run(CASES, DEFAULT_KEYS, scheduler=cluster.scheduler_address, progress=False, chunk_size=3)
    assert on_dask.workers == 2
    assert_same_rows(serial.rows, on_dask.rows)


def test_a_rerun_writes_identical_files_and_a_checkpoint_resumes(tmp_path):
    args = ["run", "--set", "thesis-small", "--where", "atmosphere=5", "--where", "velocity_mps=1000",
            "--where", "intensity_mw_sr=500", "--reps", "2", "--workers", "1", "--no-progress",
            "--estimators", "cf-profile"]
    first, second = tmp_path / "first", tmp_path / "second"
    assert main(args + ["--out", str(first), "--checkpoint"]) == 0
    assert main(args + ["--out", str(second)]) == 0
    for name in ("results.csv", "results.json", "bounds.csv"):
        assert (first / name).read_bytes() == (second / name).read_bytes(), name
    assert main(args + ["--out", str(first), "--checkpoint"]) == 0  # every chunk reloaded
    assert '"resumed_chunks": 1' in (first / "timing.json").read_text()
    assert (first / "results.csv").read_bytes() == (second / "results.csv").read_bytes()


def test_a_damaged_or_foreign_checkpoint_is_said_in_one_line_and_computed_again(tmp_path, capsys):
    args = ["run", "--set", "thesis-small", "--where", "atmosphere=5", "--where", "velocity_mps=1000",
            "--where", "intensity_mw_sr=500", "--reps", "2", "--workers", "1", "--no-progress",
            "--estimators", "cf-profile", "--out", str(tmp_path), "--checkpoint"]
    assert main(args) == 0
    expected = (tmp_path / "results.csv").read_bytes()
    (saved,) = (tmp_path / "chunks").glob("chunk-*.pkl")
    saved.write_bytes(saved.read_bytes()[:100])  # truncated, as by a full disk
    capsys.readouterr()
    assert main(args) == 0
    said = capsys.readouterr().err.strip().splitlines()
    assert len(said) == 1 and "unreadable" in said[0] and "computed again" in said[0]
    assert (tmp_path / "results.csv").read_bytes() == expected
    os.replace(saved, saved.with_name("chunk-000000000000000000000000.pkl"))  # saved by other code
    assert main(args) == 0
    said = capsys.readouterr().err.strip().splitlines()
    assert len(said) == 1 and "1 saved chunks are from other code" in said[0]
    assert (tmp_path / "results.csv").read_bytes() == expected


def test_a_killed_worker_stops_the_campaign_in_one_line_and_the_checkpoint_resumes(tmp_path, serial):
    store, outcome = tmp_path / "chunks", {}
    before = set(multiprocessing.active_children())

    def campaign():
        try:
            outcome["campaign"] = run(CASES, DEFAULT_KEYS, workers=1, progress=False, chunk_size=3, checkpoint=store)
        except CampaignError as err:
            outcome["error"] = err

    thread = threading.Thread(target=campaign)
    thread.start()
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and not list(store.glob("chunk-*.pkl")):
        time.sleep(0.02)
    for child in set(multiprocessing.active_children()) - before:  # the pool's worker, mid second chunk
        os.kill(child.pid, signal.SIGKILL)
    thread.join(120)
    assert "campaign" not in outcome, "the campaign finished before its worker was killed"
    message = str(outcome["error"])
    assert "\n" not in message and "worker process died" in message
    assert "1 of 2 chunks had finished" in message and "run the same command again" in message
    resumed = run(CASES, DEFAULT_KEYS, workers=1, progress=False, chunk_size=3, checkpoint=store)
    assert resumed.resumed_chunks == 1
    assert_same_rows(serial.rows, resumed.rows)
    assert_same_rows(serial.bounds, resumed.bounds)


def test_a_scheduler_that_cannot_be_reached_is_one_line_and_no_results(tmp_path, monkeypatch, capsys):
    pytest.importorskip("distributed")
    monkeypatch.setattr(runner, "SCHEDULER_CONNECT_S", 2.0)
    out = tmp_path / "out"
    status = main(["run", "--set", "thesis-small", "--where", "atmosphere=5", "--where", "velocity_mps=1000",
                   "--where", "intensity_mw_sr=500", "--reps", "1", "--estimators", "cf-profile", "--no-progress",
                   "--scheduler", "tcp://127.0.0.1:9", "--out", str(out)])
    said = capsys.readouterr().err.strip().splitlines()
    assert status == 1
    assert len(said) == 1 and "cannot reach the dask scheduler" in said[0], said
    assert not out.exists()


def inline_chunks(monkeypatch, code: str) -> list[int]:
    """evaluate_chunk replaced by one that returns at once rows of bare indices, as computed by
    code (a code digest), in this process: the list it returns gets each chunk's first case index
    as the chunk starts."""
    started = []

    def evaluate(part, keys, path="fast"):
        started.append(part[0][0])
        rows = [{"index": i} for i, _ in part]
        return runner.ChunkResult(rows=rows, bounds=list(rows), code=code)

    monkeypatch.setattr(runner, "evaluate_chunk", evaluate)
    monkeypatch.setattr(runner, "ProcessPoolExecutor", _InlinePool)
    return started


def test_chunks_start_in_a_seeded_shuffled_order_and_the_rows_come_back_in_case_order(monkeypatch):
    """The order chunks run in is a seeded shuffle (an honest rate for the time remaining); the
    rows do not depend on it."""
    started = inline_chunks(monkeypatch, runner.code_digest())
    cases = with_reps(thesis_small_set()[:60], 1)
    first = run(cases, DEFAULT_KEYS, workers=1, progress=False, chunk_size=1)
    order, started[:] = list(started), []
    run(cases, DEFAULT_KEYS, workers=1, progress=False, chunk_size=1)
    assert started == order and sorted(order) == list(range(60)) and order != sorted(order)
    assert [r["index"] for r in first.rows] == list(range(60))


def test_a_worker_with_other_code_stops_the_campaign(monkeypatch):
    """A cluster's worker on another revision (or other tables) would mix its numbers in."""
    inline_chunks(monkeypatch, "0" * 64)
    with pytest.raises(CampaignError, match="a worker runs other code or physics than this client"):
        run(with_reps(thesis_small_set()[:6], 1), DEFAULT_KEYS, workers=1, progress=False, chunk_size=1)


class _InlinePool:
    """A ProcessPoolExecutor stand-in that runs each call at once, in order of submission."""

    def __init__(self, *args, **kwargs):
        pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False

    def shutdown(self, wait=True, cancel_futures=False):
        pass

    def submit(self, fn, *args):
        from concurrent.futures import Future

        future = Future()
        future.set_result(fn(*args))
        return future


def test_the_full_path_runs_and_flagged_repetitions_get_what_the_nodes_publish():
    import numpy as np

    from tti_core.estimate import Estimate, Status
    from tti_core.evaluation.runner import as_the_nodes_publish
    from tti_core.evaluation.sampling import Draws

    full = run(with_reps(CASES[:1], 1), ["cf-profile"], path="full", workers=1, progress=False)
    assert [r["path"] for r in full.rows] == ["full"] and full.rows[0]["reps"] == 1
    flags = np.array([False, True, False]), np.array([False, False, True])
    draws = Draws(rings=None, window=None, t_s=None, saturated=flags[0], lost=flags[1], aoa_error_rad=None)
    out = as_the_nodes_publish("m", draws, [Estimate("m", Status.OK, tti_s=1.0)] * 3)
    assert [e.status for e in out] == [Status.OK, Status.SATURATED, Status.INSUFFICIENT_DATA]


def test_the_joint_estimator_runs_from_the_registry_on_both_streams(capsys):
    from tti_core.evaluation.estimators import ESTIMATORS

    assert "joint" in ESTIMATORS and "joint" not in DEFAULT_KEYS  # asked for by key, not run by default
    assert main(["list"]) == 0 and "joint/poisson" in capsys.readouterr().out
    cases = with_reps(CASES[:2], 3)
    joint = run(cases, ["joint"], workers=1, progress=False)
    assert joint.calls == {"joint": 6}
    for row, bound in zip(joint.rows, joint.bounds):
        assert (row["estimator"], row["method"], row["stream"], row["reps"]) == ("joint", "joint/poisson", "both", 3)
        assert row["n_valid"] >= 1 and math.isfinite(row["rms_s"]) and row["rms_s"] < row["tti_s"]
        assert row["crlb_s"] == bound["crlb_joint_s"]  # held against the bound of both streams' data


def test_joint_continuous_runs_on_at_most_its_repetition_cap():
    from tti_core.evaluation.estimators import ESTIMATORS
    from tti_core.evaluation.joint_eval import JOINT_CONTINUOUS_REPS

    est = ESTIMATORS["joint-cont-exact"]
    assert est.reps(50, 100) == JOINT_CONTINUOUS_REPS and est.reps(2, 3) == 3 and "joint-cont-exact" not in DEFAULT_KEYS
    result = run(with_reps(CASES[:1], 2), ["joint-cont-exact"], workers=1, progress=False)
    (row,) = result.rows
    assert (row["method"], row["stream"], row["reps"]) == ("joint/continuous_exact", "both", 2)
    assert result.calls == {"joint-cont-exact": 2}
    assert row["n_valid"] >= 1 and math.isfinite(row["rms_s"]) and row["rms_s"] < row["tti_s"]


@pytest.mark.parametrize("key, method, stream", [("cf-cont", "curve_fit/continuous", "window"),
                                                 ("cf-hybrid", "curve_fit/hybrid", "both")])
def test_the_new_curve_fitters_run_from_the_registry(key, method, stream):
    """cf-cont (the window on the continuous model) and cf-hybrid (the thesis fit seeded by the
    rings) run through the campaign on their streams, held against their streams' bounds."""
    from tti_core.evaluation.estimators import ESTIMATORS

    assert key in ESTIMATORS and key not in DEFAULT_KEYS
    result = run(with_reps(CASES[:1], 3), [key], workers=1, progress=False)
    (row,) = result.rows
    assert (row["method"], row["stream"], row["reps"]) == (method, stream, 3)
    assert result.calls == {key: 3}
    crlb = result.bounds[0]["crlb_window_s" if stream == "window" else "crlb_joint_s"]
    assert row["crlb_s"] == crlb
    if key == "cf-cont":  # calibrated on the window alone: every repetition valid, near the truth
        assert row["n_valid"] == 3 and row["rms_s"] < 0.5 * row["tti_s"]
