"""param_match and curve_fit nodes: ring or window sums in over real topics, estimates out,
equal to what the library returns for the same windows; resets on gaps; bad sums reported."""
import numpy as np
import pytest

pytest.importorskip("rclpy")
import rclpy  # noqa: E402

from pipeline_tools import close, make_node, run_node  # noqa: E402
from rostools import ros_context, spin_until  # noqa: E402
from samples import T0_NS, bins_msgs, both_streams, window_msgs  # noqa: E402
from tti_core.estimators.curve_fit.profile import fit_profile  # noqa: E402
from tti_core.estimators.curve_fit.thesis import fit_thesis  # noqa: E402
from tti_core.estimators.param_match.canonical_set import load_canonical_set  # noqa: E402
from tti_core.estimators.param_match.dispatch import MATCHERS  # noqa: E402
from tti_estimator.curve_fit import CurveFitNode  # noqa: E402
from tti_estimator.param_match import ParamMatchNode  # noqa: E402
from tti_msgs.msg import RingSums, TtiEstimate  # noqa: E402
from tti_ros.conversions import ns_to_stamp, stamp_to_ns  # noqa: E402

pytestmark = pytest.mark.ros


@pytest.mark.parametrize("method", ["poisson", "thesis"])
def test_param_match_node_equals_the_library(method):
    msgs, z = bins_msgs()
    got, _ = run_node(ParamMatchNode, "/uv/rings", "param_match", msgs, expected_count=6, method=method)
    cset = load_canonical_set()
    for i, (stamp, (est, conf)) in enumerate(got.items()):
        assert stamp == T0_NS + (20 + i) * 10**8
        lib = MATCHERS[f"param_match/{method}"](z[i:i + 20], cset)
        assert est.method == lib.method and est.status == lib.status
        assert (est.tti_s, est.range_m, est.closing_velocity_mps, est.atmosphere_index) == \
            (lib.tti_s, lib.range_m, lib.velocity_mps, lib.atmosphere_index)
        assert (conf.interval_lower_s, conf.interval_upper_s, conf.confidence) == pytest.approx(
            (lib.interval_lower_s, lib.interval_upper_s, lib.confidence), nan_ok=True, rel=0, abs=0)
        assert est.frames_used == 20 and stamp_to_ns(est.window_start) == T0_NS + i * 10**8


def test_param_match_default_estimates_every_window_on_the_continuous_model():
    """method continuous (the default), in its worker process, every_window: all 6 windows, each equal to
    param_match/continuous in the library with the boresight continuous stream model."""
    from tti_core.estimators.param_match.continuous import METHOD, estimate_continuous
    from tti_core.streams.continuous_model import continuous_stream_model
    msgs, z = bins_msgs()
    got, diag = run_node(ParamMatchNode, "/uv/rings", "param_match", msgs, expected_count=6, every_window=True)
    model = continuous_stream_model(0.0, 0.0)
    assert not diag.get("windows_dropped")
    for i, (stamp, (est, conf)) in enumerate(got.items()):
        lib = estimate_continuous(z[i:i + 20], model)
        assert stamp == T0_NS + (20 + i) * 10**8
        assert est.method == METHOD and (est.status, est.tti_s, est.range_m) == (lib.status, lib.tti_s, lib.range_m)
        assert (conf.interval_lower_s, conf.interval_upper_s) == (lib.interval_lower_s, lib.interval_upper_s)


@pytest.mark.parametrize("method,fit", [("profile", fit_profile), ("thesis", fit_thesis)])
def test_curve_fit_node_equals_the_library(method, fit):
    msgs, counts = window_msgs()
    got, _ = run_node(CurveFitNode, "/uv/window", "curve_fit", msgs, expected_count=4, method=method)
    ends = [k for k in range(199, 230) if (k + 1) % 10 == 0]
    assert [s for s in got] == [T0_NS + (k + 1) * 10**7 for k in ends]
    for k, (est, conf) in zip(ends, got.values()):
        stamps_ns = T0_NS + (np.arange(k - 199, k + 1) + 1) * 10**7
        t_s = (stamps_ns - stamps_ns[-1]) * 1e-9  # as the node derives them from the header stamps
        lib = fit(counts[k - 199:k + 1], t_s, frame_period_s=0.01)
        assert est.status == lib.status
        assert est.tti_s == lib.tti_s or (np.isnan(est.tti_s) and np.isnan(lib.tti_s))
        assert conf.interval_lower_s == lib.interval_lower_s or np.isnan(lib.interval_lower_s)


def test_a_gap_resets_the_window_and_bad_sums_are_reported():
    msgs, _ = bins_msgs(n_bins=40)
    del msgs[12]  # a lost bin: the window restarts at bin 13, full again at bin 32
    bad = RingSums(first_frame_index=999, last_frame_index=999, frames_binned=0, integration_time_s=float("nan"),
                   sums=[1, 2])
    bad.header.stamp = ns_to_stamp(T0_NS)
    msgs.insert(3, bad)  # a malformed message early on: skipped, reported, window reset
    got, diag = run_node(ParamMatchNode, "/uv/rings", "param_match", msgs, expected_count=8, method="thesis")
    assert list(got) == [T0_NS + (b + 1) * 10**8 for b in range(32, 40)]
    assert diag["bad_message_radii"] == 1 and diag["window_reset"] >= 1


def run_fusion(msgs, track=False, until=lambda got: len(got) == 5, before_streaming=lambda fusion: None,
               at_end=lambda fusion: None, **params):
    """A fusion node (and a tracker, if track) fed msgs in order, as fast as the executor takes
    them, until until(fusion estimates by stamp) (default: the 5 windows' estimates are out):
    (estimates by family and stamp, the fusion node's diagnostics counters and values,
    at_end(node)). before_streaming(node) runs once the topics match."""
    from tti_estimator.fusion import FusionNode
    from tti_estimator.tracker import TrackerNode
    with ros_context() as ctx:
        probe = rclpy.create_node("probe", context=ctx)
        fusion = make_node(FusionNode, ctx, **params)
        nodes = [probe, fusion] + ([make_node(TrackerNode, ctx, publish_on_frames=True)] if track else [])
        got = {"fusion": {}, "track": {}}
        for fam in got:
            probe.create_subscription(TtiEstimate, f"/tti/{fam}/estimate",
                                      lambda m, f=fam: got[f].__setitem__(stamp_to_ns(m.header.stamp), m), 1000)
        pubs = {t: probe.create_publisher(RingSums, t, 1000) for t in ("/uv/window", "/uv/rings")}
        assert spin_until(lambda: all(p.get_subscription_count() >= 1 for p in pubs.values())
                          and (not track or probe.count_publishers("/tti/track/estimate")), nodes)
        before_streaming(fusion)
        queue = list(msgs)
        probe.create_timer(0.0, lambda: pubs[queue[0][0]].publish(queue.pop(0)[1]) if queue else None)
        assert spin_until(lambda: until(got["fusion"]) and not queue, nodes, timeout_s=120)
        if track:
            spin_until(lambda: len(got["track"]) >= 240, nodes, timeout_s=10)
        out = dict(fusion.diag.counters), dict(fusion.diag.values), at_end(fusion)
        close(nodes[::-1])
    return got, *out


def assert_equals_the_library(got, rings, window, model):
    """Each of the 5 windows' estimates is the library's on the same window with this model."""
    from tti_core.estimators.joint.poisson import estimate_joint
    assert len(got) == 5
    for i, (stamp, est) in enumerate(sorted(got.items())):
        lib = estimate_joint(rings[i:i + 20], window[10 * i:10 * i + 200], model)
        assert stamp == T0_NS + (200 + 10 * i) * 10**7
        assert (est.status, est.tti_s) == (lib.status, lib.tti_s)


def test_fusion_node_equals_the_library_and_tracker_follows():
    from tti_core.estimators.joint.model import default_model
    msgs, rings, window = both_streams()
    got, _, values, _ = run_fusion(msgs, track=True, method="joint/poisson")
    assert_equals_the_library(got["fusion"], rings, window, default_model())
    assert values["model_aoa_deg"] == "0, 0"
    track = [m for _, m in sorted(got["track"].items())]
    assert len(track) >= 240 and not track[0].valid and track[-1].valid  # no track before the first window
    last_fusion = got["fusion"][max(got["fusion"])]
    assert abs(track[-1].tti_s - last_fusion.tti_s) < 0.2  # the track follows its input


def at_aoa(msgs, azimuth_deg, elevation_deg):
    """Set the AOA of the ring bins among msgs; those ring bins' messages."""
    ring_msgs = [m for topic, m in msgs if topic == "/uv/rings"]
    for m in ring_msgs:
        m.aoa_azimuth_rad, m.aoa_elevation_rad = np.radians(azimuth_deg), np.radians(elevation_deg)
    return ring_msgs


@pytest.mark.parametrize("grid_deg, cell", [(2.0, (26.0, -16.0)), (0.0, (0.0, 0.0))])
def test_fusion_estimates_with_the_model_of_the_aoa_cell_and_reports_a_bad_aoa(grid_deg, cell):
    """Ring bins at AOA (25.3, -15.2) deg, one of them with a NaN azimuth: every window is
    estimated with the model of the grid cell the AOA is in (boresight on grid 0), and the bad
    AOA is counted (the bin's sums still used)."""
    import math

    from tti_core.estimators.joint.poisson import estimate_joint
    from tti_core.estimators.joint.model import default_model
    msgs, rings, window = both_streams()
    ring_msgs = at_aoa(msgs, 25.3, -15.2)
    ring_msgs[21].aoa_azimuth_rad = math.nan
    got, counters, values, _ = run_fusion(msgs, aoa_grid_deg=grid_deg, method="joint/poisson")
    assert counters.get("bad_aoa") == 1 and values["model_aoa_deg"] == f"{cell[0]:g}, {cell[1]:g}"
    assert_equals_the_library(got["fusion"], rings, window, default_model(*cell))
    if grid_deg:  # the model matters: the boresight model's estimates differ
        boresight = [estimate_joint(rings[i:i + 20], window[10 * i:10 * i + 200], default_model()).tti_s
                     for i in range(5)]
        assert all(b != e.tti_s for b, (_, e) in zip(boresight, sorted(got["fusion"].items())))


def test_fusion_default_estimates_every_window_with_the_continuous_model_of_its_cell():
    """method joint/continuous (the default), in its worker process, every_window (as in replays):
    every one of the 5 windows is estimated, in order, none superseded, each equal to the library's on the same window with
    the continuous stream model of the AOA cell."""
    from tti_core.estimators.joint.continuous import METHOD, estimate_joint_continuous
    from tti_core.streams.continuous_model import continuous_stream_model
    msgs, rings, window = both_streams()
    at_aoa(msgs, 25.3, -15.2)
    got, counters, _, _ = run_fusion(msgs, every_window=True)
    got = got["fusion"]
    assert len(got) == 5 and not counters.get("windows_superseded") and not counters.get("windows_dropped")
    model = continuous_stream_model(26.0, -16.0)
    for i, (stamp, est) in enumerate(sorted(got.items())):
        lib = estimate_joint_continuous(rings[i:i + 20], window[10 * i:10 * i + 200], model)
        assert stamp == T0_NS + (200 + 10 * i) * 10**7
        assert est.method == METHOD and (est.status, est.tti_s) == (lib.status, lib.tti_s)


LAST_WINDOW_NS = T0_NS + (200 + 10 * 4) * 10**7  # the stamp of both_streams()'s fifth and last window


def run_fusion_exact(msgs, before_streaming=lambda fusion: None, **params):
    """run_fusion with method joint/continuous_exact, until the last window's estimate is out: (estimates
    by stamp, the node's diagnostics counters, the pid of its worker process at the end)."""
    import os

    from tti_core.estimators.joint.continuous_exact import METHOD
    got, counters, _, worker_pid = run_fusion(
        msgs, until=lambda got: LAST_WINDOW_NS in got, before_streaming=before_streaming,
        at_end=lambda fusion: fusion.worker._pool.submit(os.getpid).result(timeout=60), method=METHOD, **params)
    return got["fusion"], counters, worker_pid


def test_fusion_exact_estimates_the_newest_window_whenever_it_is_free():
    """method joint/continuous_exact: the worker takes the first window, the ones that arrive while it
    is busy supersede each other, the newest is estimated next; each estimate equals the library's
    on its window with the model of its AOA cell, and every window is either estimated or counted
    as superseded."""
    from tti_core.estimators.joint.continuous_exact import METHOD, continuous_model, estimate_joint_continuous
    msgs, rings, window = both_streams()
    at_aoa(msgs, 25.3, -15.2)
    got, counters, _ = run_fusion_exact(msgs, preset_prior_mass=0.3)
    superseded = counters.get("windows_superseded", 0)
    assert superseded >= 1 and len(got) + superseded == 5
    model = continuous_model(26.0, -16.0)
    for stamp, est in got.items():
        i = (stamp - T0_NS) // 10**7 // 10 - 20
        lib = estimate_joint_continuous(rings[i:i + 20], window[10 * i:10 * i + 200], model, 0.3)
        assert est.method == METHOD and (est.status, est.tti_s) == (lib.status, lib.tti_s)


@pytest.mark.parametrize("values, words", [({"method": "joint/nope"}, "method"),
                                           ({"method": "joint/continuous_exact", "preset_prior_mass": 1.0},
                                            "preset_prior_mass")])
def test_fusion_refuses_an_unknown_method_or_a_prior_mass_outside_0_1(values, words):
    from tti_estimator.fusion import FusionNode
    from tti_ros.parameters import ParameterError
    with ros_context() as ctx:
        with pytest.raises(ParameterError, match=words):
            make_node(FusionNode, ctx, **values)


def test_fusion_exact_replaces_a_worker_process_that_died():
    """The worker is killed (SIGKILL) before the windows come: the node reports it on
    /diagnostics, starts another worker and goes on estimating."""
    import os
    import signal
    import time

    from tti_core.estimators.joint.continuous_exact import METHOD
    killed = []

    def kill_worker(fusion):
        killed.append(fusion.worker._pool.submit(os.getpid).result(timeout=60))  # the worker is up: its pid
        os.kill(killed[0], signal.SIGKILL)
        time.sleep(1.0)  # the pool sees its process gone

    got, counters, worker_pid = run_fusion_exact(both_streams()[0], kill_worker)
    assert counters.get("worker_restarts") == 1 and worker_pid != killed[0]
    assert got and all(m.method == METHOD for m in got.values())
