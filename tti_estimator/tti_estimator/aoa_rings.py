"""aoa_rings: angle of arrival and pixel integration rings (thesis 3.1.2, 4.1; docs/design.md 5.1).

Subscribes uv/frame. For every frame: the AOA (brightest pixel, sub-pixel centroid, across
sensor edges), the sums of the rho window ([0, 10) deg, every frame) published on uv/window,
and the sums of the three rings ([0, 2.5), [2.5, 14), [14, 45) deg), binned over 10 consecutive
frames aligned on frame_index % 10 == 0 and published on uv/rings, in the frames' frame_id. Rings
crossing sensor boundaries are included. Malformed frames (tti_ros.conversions.check_frame: every
image's size, step and data against the frame's declared geometry and N_PIXELS_RANGE, the stamp,
the integration time, the bit depth; checked before anything is allocated) are skipped, counted
by kind on /diagnostics and logged once a second per kind, and the bin they fall in is dropped; a
frame with no source goes out as STATUS_NO_SOURCE. Frames that
never arrived (a gap in frame_index: the link lost them while this node lagged) are counted on
/diagnostics as `frames_missed`, so that /diagnostics and a bag recording it account for every
frame: none is lost silently. A frame link that goes deaf while its publisher is there (Fast
DDS's shared-memory transport after a stall: tti_ros.link_watch) rebuilds the node, once per
silence, on a new DDS participant; the frames lost meanwhile are counted as any gap.

    ros2 run tti_estimator aoa_rings --ros-args -p ring_radii_deg:=[2.5,14.0,45.0]
"""
from __future__ import annotations

import numpy as np
from rclpy.node import Node

from tti_core.streams.ring_stream import RingIntegrator
from tti_core.streams.rings import DEFAULT_RING_RADII_DEG, DEFAULT_WINDOW_RADIUS_DEG, check_radii
from tti_msgs.msg import RingSums, UvFrame
from tti_ros import qos, topics
from tti_ros.conversions import BadMessage, RingBin, msg_to_frame, ring_bin_to_msg, stamp_to_ns
from tti_ros.diagnostics import Diagnostics
from tti_ros.link_watch import LinkWatch
from tti_ros.node_main import run
from tti_ros.parameters import Param, declare_parameters

def check_three_radii(name: str, radii_deg) -> tuple[float, ...]:
    """Three strictly increasing radii in (0, 180] deg: every estimator takes three rings (thesis 3.1.2)."""
    radii = check_radii(name, radii_deg)
    if len(radii) != 3:
        raise ValueError(f"{name} = {list(radii)} is not accepted: give three radii (the estimators take three rings)")
    return radii


PARAMS = [
    Param("ring_radii_deg", list(DEFAULT_RING_RADII_DEG), "outer radii of the three rings around the AOA "
          "(thesis 3.1.2: 2.5, 14, 45; the estimators refuse sums of rings their models are not built for)", "deg",
          check=lambda v: check_three_radii("ring_radii_deg", v)),
    Param("window_radius_deg", DEFAULT_WINDOW_RADIUS_DEG, "rho window radius (thesis 4.3.4.1)", "deg",
          low=0.0, high=180.0, low_open=True),
    Param("frames_per_bin", 10, "frames summed per uv/rings bin (thesis 3.1.3: 10 Hz from 100 Hz)",
          "frames", low=1, high=1000),
    Param("aoa_frames", 10, "consecutive frames summed for the AOA estimate (1: each frame alone, as the "
          "thesis; see tti_core.streams.ring_stream)", "frames", low=1, high=1000),
    Param("qos_reliability", "reliable", "reliability of the uv/frame subscription", choices=tuple(qos.RELIABILITY)),
    Param("frame_silence_s", 0.0, "in a process of its own, rebuild the node on a new DDS participant when "
          "uv/frame has a publisher and no frame came for this long of the node's running time "
          "(tti_ros.link_watch; 0: never)", "s",
          low=0.0, high=600.0),
]


class AoaRingsNode(Node):
    """Frames in; per-frame window sums and 10-frame ring bins out."""

    def __init__(self, carried: dict | None = None, **node_kwargs):
        """carried: where a rebuilt node (tti_ros.link_watch) finds its predecessor's last frame and
        counters, so that frames lost across the rebuild are counted like any gap; None (a node
        in a process of several) for no watch."""
        super().__init__("aoa_rings", **node_kwargs)
        self.p = declare_parameters(self, PARAMS)
        self.diag = Diagnostics(self)
        self.integrator = RingIntegrator(tuple(self.p.ring_radii_deg), self.p.window_radius_deg,
                                         self.p.frames_per_bin, self.p.aoa_frames)
        self._carried = carried
        self._last = None  # (frame_index, stamp_ns) of the last frame
        if carried:
            self._last = carried["last"]
            self.diag.counters.update(carried["counters"])
        frame_qos = qos.profile("frames", self.p.qos_reliability)
        self.window_pub = self.create_publisher(RingSums, topics.WINDOW, qos.profile("sums"),
                                                event_callbacks=self.diag.publisher_events(topics.WINDOW))
        self.rings_pub = self.create_publisher(RingSums, topics.RINGS, qos.profile("sums"),
                                               event_callbacks=self.diag.publisher_events(topics.RINGS))
        self.frame_sub = self.create_subscription(UvFrame, topics.FRAME, self._on_frame, frame_qos,
                                                  event_callbacks=self.diag.subscription_events(topics.FRAME))
        # only a node of its own process (main) is rebuilt: in a process of several nodes the
        # frames come in-process, and a rebuild would make every node again
        silence_s = self.p.frame_silence_s
        watch = silence_s > 0 and carried is not None
        self.link = LinkWatch(self, self.diag, topics.FRAME, silence_s) if watch else None
        self.get_logger().info(f"rings {tuple(self.p.ring_radii_deg)} deg, window {self.p.window_radius_deg:g} deg, "
                               f"bins of {self.p.frames_per_bin} frames, AOA over {self.p.aoa_frames} frames; "
                               f"{self.frame_sub.topic_name} {qos.describe(frame_qos)}")

    def destroy_node(self) -> None:
        if self._carried is not None:
            self._carried.update(last=self._last, counters=dict(self.diag.counters))
        super().destroy_node()

    def _on_frame(self, msg: UvFrame) -> None:
        if self.link is not None:
            self.link.arrived()
        try:
            counts = msg_to_frame(msg)
        except BadMessage as err:
            self.diag.problem(f"bad_frame_{err.kind}", f"skipped frame {msg.frame_index}: {err}")
            return
        index, stamp_ns = int(msg.frame_index), stamp_to_ns(msg.header.stamp)
        if self._last is not None and (index <= self._last[0] or stamp_ns <= self._last[1]):
            self.diag.problem("backwards", f"frame {index} at {stamp_ns * 1e-9:.3f} s follows frame {self._last[0]} "
                              f"at {self._last[1] * 1e-9:.3f} s: stamps went backwards (a replay loop?); bins reset")
        elif self._last is not None and index > self._last[0] + 1:
            missed = index - self._last[0] - 1
            self.diag.problem("frames_missed", f"frames {self._last[0] + 1}..{index - 1} never arrived ({missed}): "
                              "lost upstream or while this node lagged; their bins are dropped", count=missed)
        self._last = (index, stamp_ns)
        frame_id = msg.header.frame_id
        full_scale = 2 ** int(msg.bit_depth) - 1 if msg.bit_depth else None
        result = self.integrator.add(index, stamp_ns, counts, full_scale)
        aoa, sums, done = result.aoa, result.sums, result.ring_bin
        geometry = self.integrator.geometry(counts)
        status = RingSums.STATUS_OK if aoa.detected else RingSums.STATUS_NO_SOURCE
        period_s = float(msg.integration_time_s)
        self.window_pub.publish(ring_bin_to_msg(RingBin(
            stamp_ns, index, index, 1, period_s, aoa.azimuth_rad, aoa.elevation_rad, np.array([0.0]),
            np.array([geometry.window_radius_deg]), np.array([sums.window_sum]), np.array([sums.window_pixels]),
            sums.saturated, status), frame_id))
        if not aoa.detected:
            self.diag.problem("no_source", f"frame {index}: no source above the noise")
            return
        self.diag.counters["frames"] += 1
        self.diag.values["dropped_bins"] = str(self.integrator.binner.dropped)
        if done is not None:
            inner = np.array((0.0,) + geometry.radii_deg[:-1])
            self.rings_pub.publish(ring_bin_to_msg(RingBin(
                done.stamp_ns, done.first_frame_index, done.last_frame_index, done.frames, done.frames * period_s,
                done.azimuth_rad, done.elevation_rad, inner, np.array(geometry.radii_deg), done.sums, done.pixels,
                done.saturated, RingSums.STATUS_OK), frame_id))
            self.diag.ok(f"bin {done.first_frame_index}..{done.last_frame_index}, AOA "
                         f"({np.degrees(done.azimuth_rad):.2f}, {np.degrees(done.elevation_rad):.2f}) deg")


def main(args=None) -> int:
    carried: dict = {}  # across rebuilds on a new participant (tti_ros.link_watch)
    return run(lambda: AoaRingsNode(carried=carried), args, executor="events")  # 100 callbacks a second: the C++ executor


if __name__ == "__main__":
    raise SystemExit(main())
