"""A deaf frame link (tti_ros.link_watch): aoa_rings, whose frames' publisher is there but sends
nothing, rebuilds itself on a new DDS participant once, counts it (`link_silent`) on /diagnostics
with one log line, and takes frames again; the frames lost meanwhile are counted as missed, as
any gap is.

The deafness itself (Fast DDS's shared-memory transport after the reader stalled) is a race: about
one 3 s stall in 100 in a probe. A publisher that goes quiet gives the reader the same silence,
deterministically.
"""
import signal
import time

import pytest

pytest.importorskip("rclpy")
import rclpy  # noqa: E402
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402

from rostools import ros_context, spawn, spin_for, stop  # noqa: E402
from tti_core.physics.scenario import Scenario  # noqa: E402
from tti_core.physics.simulation import Simulation  # noqa: E402
from tti_msgs.msg import RingSums, UvFrame  # noqa: E402
from tti_ros.conversions import frame_to_msg  # noqa: E402

pytestmark = pytest.mark.ros
SCENARIO = Scenario(intensity_mw_sr=500.0, velocity_mps=100.0, start_range_m=5000.0, duration_s=30.0, n_pixels=16,
                    seed=3)
SILENCE_S = 1.5


def test_a_silent_link_rebuilds_the_node_once_and_frames_flow_again():
    sim = Simulation(SCENARIO)

    def frame(k):
        f = sim.frame(k)
        return frame_to_msg(f.counts, int(round(sim.frame_end_s(k) * 1e9)), k, 0.01, 16, f.saturated_pixels)

    rings = spawn("tti_estimator", "aoa_rings", "-p", f"frame_silence_s:={SILENCE_S}")
    windows, status = [], {}

    def on_diagnostics(msg):
        for s in msg.status:
            if s.name == "/aoa_rings":
                status.update({kv.key: kv.value for kv in s.values})

    with ros_context() as ctx:
        probe = rclpy.create_node("link_probe", context=ctx)
        executor = SingleThreadedExecutor(context=ctx)
        executor.add_node(probe)
        pub = probe.create_publisher(UvFrame, "/uv/frame", 100)
        probe.create_subscription(RingSums, "/uv/window", lambda m: windows.append(m.last_frame_index), 1000)
        probe.create_subscription(DiagnosticArray, "/diagnostics", on_diagnostics, 100)

        def spin(seconds, until):
            return spin_for(executor, seconds, until)

        assert spin(30, lambda: pub.get_subscription_count() >= 1 and probe.count_publishers("/uv/window"))
        for k in range(10):
            pub.publish(frame(k))
        assert spin(15, lambda: len(windows) == 10), f"windows before the silence: {windows}"
        # the publisher stays, silent: the watch trips after SILENCE_S of the node's running time
        assert spin(15, lambda: status.get("link_silent") == "1"), f"no link_silent on /diagnostics: {status}"
        # frames again, one every 50 ms, until the rebuilt node's windows come back and its
        # /diagnostics count the gap (fed all along: a second silence would trip the watch again)
        k = 20

        def fed_until(seconds, until):
            nonlocal k
            end = time.monotonic() + seconds
            while time.monotonic() < end and not until():
                pub.publish(frame(k))
                k += 1
                spin(0.05, until)
            return until()

        if not fed_until(20, lambda: windows[-1] >= 20):
            pytest.fail(f"no window after the rebuild; aoa_rings said: {stop(rings, signal.SIGINT)[2][-3000:]}")
        first_after = next(i for i in windows if i >= 20)
        assert fed_until(10, lambda: status.get("frames_missed") == str(first_after - 10)), \
            f"frames 10..{first_after - 1} never reached the node; /diagnostics says {status}"
        executor.shutdown()
        probe.destroy_node()
    code, _, err = stop(rings, signal.SIGINT)
    assert code == 0, err
    assert status.get("link_silent") == "1"
    assert err.count("rebuilding this node on a new DDS participant") == 1, err
