"""A QoS mismatch is reported, not silent: a best-effort frame publisher beside the default
reliable aoa_rings delivers nothing (DDS matches neither), and both ends say so on /diagnostics
(counter incompatible_qos, ERROR, the topic and the policy named) and in their log; with the
subscriber best-effort too, frames flow.
"""
import pytest

pytest.importorskip("rclpy")
import rclpy  # noqa: E402
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus  # noqa: E402

from pipeline_tools import close, make_node, spin_nodes  # noqa: E402
from rostools import ros_context, spawn, spin_until, stop  # noqa: E402
from tti_core.physics.scenario import Scenario  # noqa: E402
from tti_estimator.aoa_rings import AoaRingsNode  # noqa: E402
from tti_msgs.msg import RingSums  # noqa: E402
from tti_sensor_sim.uv_imager import UvImagerNode  # noqa: E402

pytestmark = pytest.mark.ros
SCENARIO = Scenario(n_pixels=32, intensity_mw_sr=300.0, start_range_m=1500.0, duration_s=20.0, seed=2)


def statuses_by_node(got: list) -> dict:
    """node name -> its latest status carrying an incompatible_qos count."""
    return {s.name: s for s in got if any(kv.key == "incompatible_qos" for kv in s.values)}


def test_best_effort_imager_beside_reliable_rings_node_is_reported_by_both():
    got, windows = [], []
    with ros_context() as ctx:
        listener = rclpy.create_node("listener", context=ctx)
        listener.create_subscription(DiagnosticArray, "/diagnostics", lambda m: got.extend(m.status), 100)
        listener.create_subscription(RingSums, "/uv/window", windows.append, 100)
        imager = make_node(UvImagerNode, ctx, **SCENARIO.to_dict(), qos_reliability="best_effort")
        rings = make_node(AoaRingsNode, ctx)  # reliable, the default
        nodes = [listener, imager, rings]
        assert spin_nodes(nodes, lambda: {"/uv_imager", "/aoa_rings"} <= set(statuses_by_node(got)), timeout_s=30)
        spin_nodes(nodes, lambda: False, timeout_s=0.5)
        close(nodes)
    reported = statuses_by_node(got)
    for name, side in (("/aoa_rings", "a publisher offers"), ("/uv_imager", "a subscriber requests")):
        status = reported[name]
        assert status.level == DiagnosticStatus.ERROR
        assert "/uv/frame" in status.message and side in status.message and "RELIABILITY" in status.message
    assert not windows, "a reliable subscriber received frames from a best-effort publisher"


def test_a_best_effort_rings_node_receives_the_best_effort_frames():
    windows = []
    with ros_context() as ctx:
        listener = rclpy.create_node("listener", context=ctx)
        listener.create_subscription(RingSums, "/uv/window", windows.append, 100)
        nodes = [listener, make_node(UvImagerNode, ctx, **SCENARIO.to_dict(), qos_reliability="best_effort"),
                 make_node(AoaRingsNode, ctx, qos_reliability="best_effort")]
        assert spin_nodes(nodes, lambda: len(windows) >= 5, timeout_s=30)
        assert not nodes[2].diag.counters["incompatible_qos"]
        close(nodes)


def test_the_mismatch_is_in_the_log_once():
    """A separate process: its stderr carries one ERROR line naming the topic and the policy."""
    rings = spawn("tti_estimator", "aoa_rings")
    imager = spawn("tti_sensor_sim", "uv_imager", "-p", "qos_reliability:=best_effort", "-p", "n_pixels:=32")
    with ros_context() as ctx:
        listener = rclpy.create_node("listener", context=ctx)
        got = []
        listener.create_subscription(DiagnosticArray, "/diagnostics", lambda m: got.extend(m.status), 100)
        assert spin_until(lambda: "/aoa_rings" in statuses_by_node(got), [listener], timeout_s=30)
        listener.destroy_node()
    stop(imager)
    code, _, err = stop(rings)
    lines = [line for line in err.splitlines() if "incompatible" in line]
    assert code == 0 and len(lines) == 1 and "[ERROR]" in lines[0] and "/uv/frame" in lines[0], err
    assert "RELIABILITY" in lines[0]
