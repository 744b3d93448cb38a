"""tracker: one TTI track that improves as evidence accumulates (beyond the thesis; issue 9).

Subscribes the estimate and confidence of one estimator family (default fusion: the joint
estimator) and uv/window. Each window estimate (its estimate and confidence paired by stamp,
whichever arrives first: tti_ros.pairing; a half whose other never comes is counted on
/diagnostics as unpaired_inputs) updates the track of the intercept time
(tti_core.tracking: fusing only disjoint windows, gating outliers, resetting on an AOA jump, a
lost source or a source that stops closing); tti/track/estimate and tti/track/confidence go
out, in the input's frame_id, with every input estimate (the ring rate: reproducible on replay),
or with publish_on_frames at every uv/window frame (100 Hz): TTI(t) = t_intercept - t from the
latest track. At 100 Hz a frame's output depends on whether the input estimate of the same
instant arrived before it, so those outputs are not bit-reproducible between runs.

    ros2 run tti_estimator tracker --ros-args -p input:=fusion
"""
from __future__ import annotations

import math

from rclpy.node import Node

from tti_core.estimate import Status
from tti_core.tracking import TtiTracker
from tti_msgs.msg import RingSums, TtiConfidence, TtiEstimate
from tti_ros import qos, topics
from tti_ros.conversions import (ARRAY_FRAME_ID, BadMessage, check_stamp, estimate_to_msgs, msg_to_ring_bin,
                                 msgs_to_estimate)
from tti_ros.diagnostics import Diagnostics
from tti_ros.node_main import run
from tti_ros.pairing import EstimatePairs
from tti_ros.parameters import Param, check_topic_family, declare_parameters
from tti_estimator.window_node import estimate_publishers

PARAMS = [
    Param("input", "fusion", "estimator family to track: tti/<input>/estimate and /confidence",
          check=lambda v: check_topic_family("input", v)),
    Param("window_s", 2.0, "the input estimator's window length (decides which windows are disjoint)", "s",
          low=0.01, high=600.0),
    Param("gate_sigma", 4.0, "outlier gate on a new estimate against the track", "sigma", low=0.5, high=100.0),
    Param("resets_after", 3, "outliers in a row that restart the track (the engagement changed)", low=1, high=1000),
    Param("aoa_jump_deg", 5.0, "an AOA move larger than this restarts the track (a new source)", "deg",
          low=0.0, high=180.0, low_open=True),
    Param("lost_after_s", 1.0, "no usable estimate for this long drops the track (a lost source)", "s",
          low=0.01, high=600.0),
    Param("publish_on_frames", False, "publish at every uv/window frame (100 Hz) instead of at every input estimate"),
]


class TrackerNode(Node):
    """Window estimates in, a continuous TTI track out."""

    def __init__(self, **node_kwargs):
        super().__init__("tracker", **node_kwargs)
        self.p = declare_parameters(self, PARAMS)
        self.diag = Diagnostics(self)
        self.tracker = TtiTracker(self.p.window_s, self.p.gate_sigma, self.p.resets_after, self.p.aoa_jump_deg,
                                  self.p.lost_after_s)
        self._pairs = EstimatePairs()
        self._aoa = (None, None)
        self._resets_seen = 0
        self.frame_id = ARRAY_FRAME_ID  # the input estimates', carried to the track
        self.est_pub, self.conf_pub = estimate_publishers(self, "track")
        family = self.p.input
        for cls, topic, callback, profile in ((TtiEstimate, topics.estimate(family), self._on_half, "estimates"),
                                              (TtiConfidence, topics.confidence(family), self._on_half, "estimates"),
                                              (RingSums, topics.WINDOW, self._on_window, "sums")):
            self.create_subscription(cls, topic, callback, qos.profile(profile),
                                     event_callbacks=self.diag.subscription_events(topic))
        self.get_logger().info(f"tracking {self.resolve_topic_name(topics.estimate(family))} -> "
                               f"{self.est_pub.topic_name}, "
                               f"{'every frame' if self.p.publish_on_frames else 'every estimate'}")

    def _on_half(self, msg: TtiEstimate | TtiConfidence) -> None:
        """An estimate or a confidence: fused once its other half (the same stamp) is there too,
        whichever came first (tti_ros.pairing)."""
        try:
            stamp = check_stamp(msg.header.stamp)
        except BadMessage as err:
            self.diag.problem(f"bad_input_{err.kind}", f"skipped a {type(msg).__name__}: {err}")
            return
        pair = self._pairs.add(stamp, msg)
        self.diag.values["unpaired_inputs"] = str(self._pairs.unpaired)
        if pair is None:
            return
        try:
            estimate = msgs_to_estimate(*pair)
        except BadMessage as err:
            self.diag.problem(f"bad_input_{err.kind}", f"skipped an input estimate: {err}")
            return
        self.frame_id = pair[0].header.frame_id
        track = self.tracker.update(stamp, estimate, *self._aoa)
        if self.tracker.resets > self._resets_seen:
            self._resets_seen = self.tracker.resets
            self.diag.problem("track_reset", f"track restarted: {self.tracker.last_reset_reason}")
        if not self.p.publish_on_frames:
            self._publish(track, stamp)

    def _on_window(self, msg: RingSums) -> None:
        try:
            item = msg_to_ring_bin(msg, 1)
        except BadMessage as err:
            self.diag.problem(f"bad_window_{err.kind}", f"skipped a malformed /uv/window message ({err})")
            return
        if item.status == RingSums.STATUS_OK:
            if math.isfinite(item.azimuth_rad) and math.isfinite(item.elevation_rad) \
                    and abs(item.azimuth_rad) <= math.pi and abs(item.elevation_rad) <= math.pi / 2:
                self._aoa = (item.azimuth_rad, item.elevation_rad)
            else:
                self.diag.problem("bad_aoa", f"a window frame's AOA ({item.azimuth_rad}, {item.elevation_rad}) rad "
                                  "is not an angle of arrival: not used")
        if self.p.publish_on_frames:
            self._publish(self.tracker.estimate_at(item.stamp_ns), item.stamp_ns)

    def _publish(self, track, stamp_ns: int) -> None:
        e_msg, c_msg = estimate_to_msgs(track, stamp_ns, stamp_ns, track.iterations, self.frame_id)
        self.est_pub.publish(e_msg)
        self.conf_pub.publish(c_msg)
        self.diag.counters["published"] += 1
        if track.status in (Status.OK, Status.TRACK_RESET):
            self.diag.ok(f"track: tti {track.tti_s:.2f} +- {track.standard_error_s:.2f} s")


def main(args=None) -> int:
    return run(TrackerNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
