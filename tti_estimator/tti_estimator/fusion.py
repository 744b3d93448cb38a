"""fusion: the joint ring-and-window TTI estimator (beyond the thesis; issue 9) as a node.

Subscribes /uv/rings and /uv/window, pairs the ring bins with the window frames of the same
200 frames (tti_core.stream_pair), and for each new ring bin once 20 are held publishes
/tti/fusion/estimate and /tti/fusion/confidence from one likelihood over both streams
(tti_core.joint). A stalled or broken stream leaves the other to go alone: status STREAM_FAULT,
the reason in the message, one log line and a /diagnostics warning (DESIGN 9).

    ros2 run tti_estimator fusion
"""
from __future__ import annotations

import time

from rclpy.node import Node

from tti_core.joint import METHOD, estimate_joint
from tti_core.joint_model import default_model
from tti_core.stream_pair import JointWindow, StreamPair
from tti_msgs.msg import RingSums, TtiConfidence, TtiEstimate
from tti_ros import qos
from tti_ros.conversions import BadMessage, msg_to_ring_bin
from tti_ros.diagnostics import Diagnostics
from tti_ros.node_main import run
from tti_ros.parameters import Param, declare_parameters
from tti_estimator.window_node import publish_estimate

PARAMS = [
    Param("lag_frames", 50, "frames the window stream may lag a ring bin before the rings go alone", "frames",
          low=1, high=10000),
    Param("qos_reliability", "reliable", "reliability of the input subscriptions", choices=tuple(qos.RELIABILITY)),
]


class FusionNode(Node):
    """Ring bins and window frames in; joint estimates out."""

    def __init__(self, **node_kwargs):
        super().__init__("fusion", **node_kwargs)
        self.p = declare_parameters(self, PARAMS)
        self.diag = Diagnostics(self)
        self.model = default_model()
        self.pair = StreamPair(self.model.n_bins, lag_frames=self.p.lag_frames)
        self.est_pub = self.create_publisher(TtiEstimate, "/tti/fusion/estimate", qos.profile("estimates"))
        self.conf_pub = self.create_publisher(TtiConfidence, "/tti/fusion/confidence", qos.profile("estimates"))
        sums_qos = qos.profile("sums", self.p.qos_reliability)
        self.create_subscription(RingSums, "/uv/rings", lambda m: self._on(m, 3), sums_qos)
        self.create_subscription(RingSums, "/uv/window", lambda m: self._on(m, 1), sums_qos)
        self.get_logger().info(f"/uv/rings + /uv/window -> /tti/fusion/estimate ({METHOD}), "
                               f"{self.model.n_bins} bins per window")

    def _on(self, msg: RingSums, n_rings: int) -> None:
        try:
            item = msg_to_ring_bin(msg, n_rings)
        except BadMessage as err:
            self.diag.problem(f"bad_message_{err.kind}", f"skipped a malformed RingSums ({err})")
            return
        if item.status != RingSums.STATUS_OK:
            return  # no source: the stream's own window resets on the gap this leaves
        duration_ns = int(round(item.integration_time_s * 1e9))
        if n_rings == 3:
            due = self.pair.add_bin(item.first_frame_index, item.last_frame_index, item.stamp_ns, duration_ns, item.sums)
        else:
            due = self.pair.add_frame(item.last_frame_index, item.stamp_ns, duration_ns, int(item.sums[0]))
        for window in due:
            self._publish(window)

    def _publish(self, window: JointWindow) -> None:
        start = time.process_time()
        est = estimate_joint(window.rings, window.window, self.model)
        est = est.with_compute_time(time.process_time() - start)
        n = self.model.n_bins if window.rings is not None else len(window.window)
        publish_estimate(self, est, window.stamp_ns, window.start_ns, n)


def main(args=None) -> int:
    return run(FusionNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
