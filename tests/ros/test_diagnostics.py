"""Diagnostics: one status per node on /diagnostics, at once when a problem worsens it."""
import pytest

pytest.importorskip("rclpy")
import rclpy  # noqa: E402
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus  # noqa: E402

from rostools import ros_context, spin_until  # noqa: E402
from tti_ros.diagnostics import WARN, Diagnostics  # noqa: E402

pytestmark = pytest.mark.ros


def test_periodic_status_then_problem_published_at_once():
    with ros_context() as ctx:
        node = rclpy.create_node("diag_subject", context=ctx)
        listener = rclpy.create_node("diag_listener", context=ctx)
        got = []
        listener.create_subscription(DiagnosticArray, "/diagnostics", lambda m: got.append(m.status[0]), 10)
        diag = Diagnostics(node, period_s=0.2)
        diag.ok("running")
        assert spin_until(lambda: any(s.message == "running" for s in got), [node, listener])
        first = [s for s in got if s.message == "running"][0]
        assert first.level == DiagnosticStatus.OK and first.name == "/diag_subject"
        diag.problem("bad_image", "image 2: encoding 'rgb8', expected 'mono16'")
        assert spin_until(lambda: any(s.level == DiagnosticStatus.WARN for s in got), [node, listener])
        warn = [s for s in got if s.level == DiagnosticStatus.WARN][-1]
        assert {kv.key: kv.value for kv in warn.values}["bad_image"] == "1"
        assert WARN == 1
        node.destroy_node()
        listener.destroy_node()
