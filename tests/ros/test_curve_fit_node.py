"""The curve_fit node's continuous (default) and hybrid methods over real topics: estimates with
their windows' header stamps, equal to the library's on the same windows, near the truth of the
seeded engagement; /diagnostics; bad input and bad parameters refused without a flood.

The engagement (tests/ros/samples.py): Poisson draws of the signal model at ATM 5, 500 m/s, the
last frame at 1200 m, 128-pixel geometry (the models' own), TTI 2.4 s at the last frame.
"""
import os

import numpy as np
import pytest

pytest.importorskip("rclpy")

from pipeline_tools import close, make_node, run_node  # noqa: E402
from rostools import ros_context  # noqa: E402
from samples import T0_NS, both_streams, window_msgs  # noqa: E402
from tti_core.estimate import Status  # noqa: E402
from tti_core.estimators.curve_fit.continuous import METHOD as CONTINUOUS, fit_continuous  # noqa: E402
from tti_core.estimators.hybrid import METHOD as HYBRID, fit_hybrid  # noqa: E402
from tti_core.estimators.param_match.canonical_set import load_canonical_set  # noqa: E402
from tti_core.streams.continuous_model import continuous_stream_model  # noqa: E402
from tti_estimator.curve_fit import CurveFitNode  # noqa: E402
from tti_ros.conversions import ns_to_stamp, stamp_to_ns  # noqa: E402
from tti_ros.parameters import ParameterError  # noqa: E402

pytestmark = pytest.mark.ros

V_MPS, RANGE_END_M, FRAME_S = 500.0, 1200.0, 0.01


def true_tti_s(last_frame: int, n_frames: int) -> float:
    """The engagement's TTI at the end of frame last_frame of a stream of n_frames."""
    return (RANGE_END_M + V_MPS * FRAME_S * (n_frames - 1 - last_frame)) / V_MPS


def window_ends(n_frames: int) -> list[int]:
    """The last frames of the windows the node estimates: 200 frames, one every 10."""
    return [k for k in range(199, n_frames) if (k + 1) % 10 == 0]


def stamps_s(last_frame: int) -> np.ndarray:
    """The fitters' t_s of the window ending with last_frame, as the node derives them from the stamps."""
    stamps_ns = T0_NS + (np.arange(last_frame - 199, last_frame + 1) + 1) * 10**7
    return (stamps_ns - stamps_ns[-1]) * 1e-9


def test_continuous_default_estimates_every_window_near_the_truth_with_diagnostics():
    """The default method (continuous), every_window: each of the 21 windows of a 4 s stream is
    published, stamped with its last frame, equal to curve_fit/continuous in the library with the
    boresight continuous model, valid, and near the truth in its own standard errors. The 21
    windows share 180 of their 200 frames, so their z are one draw's, strongly correlated, and this
    seeded draw is an unusual one: on issue 21's physics its last window is z -4.8 (rms 1.9 over
    the stream), and the posterior summed by brute force on a grid puts the truth in the upper
    0.19 % tail there (z -3.7; docs/curve_fit.md). The bounds hold the node to that, not to a
    calibration this one draw cannot show (tests/core and bench_curve_fit_continuous do, over
    many). /diagnostics reports the compute time."""
    n_frames = 400
    msgs, counts = window_msgs(n_frames=n_frames)
    diagnostics = []
    got, counters = run_node(CurveFitNode, "/uv/window", "curve_fit", msgs, expected_count=21,
                             diagnostics=diagnostics, every_window=True)
    ends = window_ends(n_frames)
    assert list(got) == [T0_NS + (k + 1) * 10**7 for k in ends]
    assert not counters.get("windows_dropped") and not counters.get("windows_superseded")
    model = continuous_stream_model(0.0, 0.0)
    z = []
    for k, (est, conf) in zip(ends, got.values()):
        lib = fit_continuous(counts[k - 199:k + 1], stamps_s(k), frame_period_s=FRAME_S, model=model)
        assert est.method == CONTINUOUS and est.valid and (est.status, est.tti_s) == (int(lib.status), lib.tti_s)
        assert (conf.interval_lower_s, conf.interval_upper_s) == (lib.interval_lower_s, lib.interval_upper_s)
        z.append((est.tti_s - true_tti_s(k, n_frames)) / conf.standard_error_s)
        assert est.frames_used == 200 and est.compute_time_s > 0
    assert np.sqrt(np.mean(np.square(z))) <= 2.0 and np.abs(z).max() <= 5.0, np.round(z, 2)
    values = {kv.key: kv.value for kv in diagnostics[-1].values}
    assert values["estimates"] == "21" and float(values["last_compute_ms"]) > 0


def test_continuous_newest_window_when_busy_counts_the_superseded():
    """every_window false (live operation): the windows arriving while the worker is busy
    supersede each other; every window is either estimated or counted as superseded, and the
    newest (the last) is estimated."""
    msgs, _ = window_msgs(n_frames=400)
    ends = window_ends(400)
    last_ns = T0_NS + (ends[-1] + 1) * 10**7
    got, counters = run_node(CurveFitNode, "/uv/window", "curve_fit", msgs, expected_count=None,
                             until=lambda pairs: last_ns in pairs)
    assert len(got) + counters.get("windows_superseded", 0) == len(ends)
    assert all(e.method == CONTINUOUS for e, _ in got.values())


def test_hybrid_seeds_each_window_with_the_ring_bins_of_its_instant():
    """method hybrid, both streams of the same frames (500 mW/sr): each of the 5 windows equals
    fit_hybrid in the library seeded by the 20 ring bins ending with its last frame; the converged
    ones are within 15 % of the truth (eq. 4.12's band-effect bias at 1200 to 1400 m, 500 m/s, is
    -5 to -9 %: docs/curve_fit.md, and the fit's noise a few %)."""
    msgs, rings, window = both_streams(intensity=500.0)
    got, _ = run_node(CurveFitNode, None, "curve_fit", msgs, expected_count=5, method="hybrid")
    cset = load_canonical_set()
    n_frames = len(window)
    converged = 0
    for i, (stamp, (est, conf)) in enumerate(got.items()):
        k = 199 + 10 * i
        assert stamp == T0_NS + (k + 1) * 10**7
        lib = fit_hybrid(rings[i:i + 20], window[k - 199:k + 1], stamps_s(k), cset, frame_period_s=FRAME_S)
        assert est.method == HYBRID and (est.status, est.message) == (int(lib.status), lib.message)
        assert est.tti_s == lib.tti_s or (np.isnan(est.tti_s) and np.isnan(lib.tti_s))
        if est.valid:
            converged += 1
            assert abs(est.tti_s / true_tti_s(k, n_frames) - 1) <= 0.15
    assert converged >= 3


def test_hybrid_without_ring_bins_says_so_once_and_keeps_going():
    """method hybrid with no ring stream: every window lag_frames old is published invalid
    (STREAM_FAULT, saying no ring bins came), and the node logs it at most once a second."""
    msgs, _ = window_msgs(n_frames=300)
    warnings = []

    def record_warnings(node):
        logger = node.get_logger()
        node.get_logger = lambda: type("Log", (), {"warning": warnings.append, "error": warnings.append,
                                                    "info": logger.info})()

    got, counters = run_node(CurveFitNode, "/uv/window", "curve_fit", msgs, expected_count=9,
                             before_streaming=record_warnings, method="hybrid", lag_frames=20)
    assert list(got) == [T0_NS + (k + 1) * 10**7 for k in window_ends(300)[:9]]
    for est, _ in got.values():
        assert est.status == Status.STREAM_FAULT and not est.valid and "no ring bins" in est.message
    assert counters["stream_fault"] == 9
    faults = [w for w in warnings if "no ring bins" in w]
    assert 1 <= len(faults) <= 3  # the stream lasts under 3 s: one line a second at most


def shifted(msgs, frames: int):
    """msgs moved frames later (frame indices and stamps): a later part of the same stream."""
    for m in msgs:
        m.first_frame_index += frames
        m.last_frame_index += frames
        m.header.stamp = ns_to_stamp(stamp_to_ns(m.header.stamp) + frames * 10**7)
    return msgs


@pytest.mark.parametrize("method", ["continuous", "hybrid"])
def test_flat_zero_windows_and_gaps_give_invalid_estimates_or_none(method):
    """One stream: 230 frames of zero counts (flat data: NO_SIGNAL, published), then 450 frames
    with one lost every 150 (too few frames for a window: none estimated, the resets counted),
    then 230 good frames (estimated again; hybrid, without their ring bins: STREAM_FAULT, and the
    last window still waits for them when the stream ends)."""
    zeros, _ = window_msgs(n_frames=230)
    for m in zeros:
        m.sums = [0]
    cut = [m for m in shifted(window_msgs(n_frames=450)[0], 1000) if m.last_frame_index % 150]
    good = shifted(window_msgs(n_frames=230, seed=3)[0], 2000)
    msgs = [("/uv/window", m) for m in zeros + cut + good]
    if method == "hybrid":  # the ring bins of the zero frames only
        msgs = [(t, m) for t, m in both_streams()[0] if t == "/uv/rings"] + msgs
    ends = window_ends(230)
    good_ends = [2000 + k for k in ends[:4 if method == "continuous" else 3]]
    got, counters = run_node(CurveFitNode, None, "curve_fit", msgs, expected_count=len(ends) + len(good_ends),
                             method=method, every_window=True, lag_frames=10)
    assert list(got) == [T0_NS + (k + 1) * 10**7 for k in ends + good_ends]
    estimates = [e for e, _ in got.values()]
    assert all(e.status == Status.NO_SIGNAL and not e.valid for e in estimates[:4])
    assert all(e.status == (Status.OK if method == "continuous" else Status.STREAM_FAULT) for e in estimates[4:])
    assert counters["window_reset"] >= 3


@pytest.mark.parametrize("values, words", [
    ({"method": "Continuous"}, "method"),
    ({"window_length": 150}, "too short for method continuous"),
    ({"method": "hybrid", "publish_every_frames": 15}, "multiple of 10"),
    ({"lag_frames": 0}, "lag_frames"),
    ({"aoa_grid_deg": 46.0}, "aoa_grid_deg"),
])
def test_refuses_bad_method_parameters(values, words):
    with ros_context() as ctx:
        with pytest.raises(ParameterError, match=words):
            make_node(CurveFitNode, ctx, **values)


@pytest.mark.parametrize("every_window", [False, True], ids=["live", "every_window"])
def test_the_live_worker_runs_below_the_node_priority(every_window):
    """worker_nice lowers the worker process's priority in live operation only (so that the sensor
    chain keeps its cores); an every-window run's worker keeps the node's."""
    ours = os.nice(0)
    with ros_context() as ctx:
        node = make_node(CurveFitNode, ctx, every_window=every_window, worker_nice=5)
        try:
            assert node.worker.started.result(timeout=120) == (ours if every_window else min(ours + 5, 19))
        finally:
            node.stop_worker()
            close([node])
