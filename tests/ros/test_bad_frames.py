"""aoa_rings under bad input (docs/design.md 9): malformed images, an empty frame and a replay loop give
one log line each, a /diagnostics warning and a reset, and the node keeps going."""
import pytest

pytest.importorskip("rclpy")
import rclpy  # noqa: E402
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus  # noqa: E402
from rcl_interfaces.msg import Log  # noqa: E402

from pipeline_tools import Collector, make_node  # noqa: E402
from rostools import ros_context, spin_until  # noqa: E402
from tti_core.physics.scenario import Scenario  # noqa: E402
from tti_core.physics.simulation import Simulation  # noqa: E402
from tti_estimator.aoa_rings import AoaRingsNode  # noqa: E402
from tti_msgs.msg import RingSums, UvFrame  # noqa: E402
from tti_ros.conversions import frame_to_msg  # noqa: E402

pytestmark = pytest.mark.ros

SCENARIO = Scenario(intensity_mw_sr=500.0, start_range_m=1000.0, duration_s=0.3, n_pixels=16, seed=3)


def good(sim, k):
    f = sim.frame(k)
    return frame_to_msg(f.counts, int(round(sim.frame_end_s(k) * 1e9)), k, 0.01, 16, f.saturated_pixels)


def broken(sim, k, how):
    msg = good(sim, k)
    img = msg.images[2]
    if how == "encoding":
        img.encoding = "rgb8"
    elif how == "step":
        img.step = 7
    elif how == "size":
        img.height = img.width = 8
    elif how == "empty":
        for im in msg.images:
            im.data = bytes(len(im.data))
    return msg


def test_bad_frames_are_reported_once_and_the_stream_recovers():
    sim = Simulation(SCENARIO)
    stream = ([good(sim, k) for k in range(15)]
              + [broken(sim, 15, "encoding"), broken(sim, 16, "step"), broken(sim, 17, "size"), broken(sim, 18, "empty")]
              + [good(sim, k) for k in range(19, 30)]
              + [good(sim, k) for k in range(10)])  # a replay loop: stamps go backwards
    with ros_context() as ctx:
        probe = rclpy.create_node("probe", context=ctx)
        got = Collector(probe)
        diags, logs = [], []
        probe.create_subscription(DiagnosticArray, "/diagnostics",
                                  lambda m: diags.extend(s for s in m.status if s.name == "/aoa_rings"), 100)
        probe.create_subscription(Log, "/rosout", lambda m: logs.append(m) if m.name == "aoa_rings" else None, 100)
        node = make_node(AoaRingsNode, ctx)
        pub = probe.create_publisher(UvFrame, "/uv/frame", 100)
        nodes = [probe, node]
        assert spin_until(lambda: pub.get_subscription_count() and node.window_pub.get_subscription_count(), nodes)
        for msg in stream:
            pub.publish(msg)
        expected_windows = len(stream) - 3  # the three malformed frames are skipped
        assert spin_until(lambda: len(got.window) == expected_windows, nodes, timeout_s=30)
        spin_until(lambda: len(got.rings) >= 3, nodes, timeout_s=10)
        node.destroy_node()
        probe.destroy_node()

    published = [w[0] for w in got.window]
    assert 15 not in published and 16 not in published and 17 not in published
    assert [w[6] for w in got.window if w[0] == 18] == [RingSums.STATUS_NO_SOURCE]
    # bin 10..19 lost frames: dropped; 20..29 complete; the replayed 0..9 starts a fresh bin
    assert [(b[0], b[1]) for b in got.rings] == [(0, 9), (20, 29), (0, 9)]
    warnings = [s.message for s in diags if s.level == DiagnosticStatus.WARN]
    for needle in ("encoding 'rgb8'", "step 7", "8x8 pixels", "no source", "backwards"):
        assert any(needle in m for m in warnings), f"no /diagnostics warning about {needle}: {warnings}"
        assert sum(needle in m.msg for m in logs) == 1, f"expected one log line about {needle}"
