"""The campaign runner: identical numbers whatever the workers (in process, a process pool, a Dask
LocalCluster), identical files on a rerun, and a checkpointed run that resumes."""
import math

import pytest

from tti_core.evaluation.cases import thesis_small_set, with_reps
from tti_core.evaluation.cli import main
from tti_core.evaluation.estimators import DEFAULT_KEYS
from tti_core.evaluation.runner import chunks, run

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
