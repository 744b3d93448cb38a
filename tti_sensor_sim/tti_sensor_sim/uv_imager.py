"""uv_imager: the simulated six-sensor UV imager (thesis 1.3, 2.2; docs/design.md 4).

Publishes uv/frame (tti_msgs/UvFrame: six mono16 images, +x, -x, +y, -y, +z, -z; relative names,
so a namespace moves them) at the frame rate and tti/truth (EngagementTruth) for each frame,
in frame_id (the array's body frame, each image in its sensor's frame), until the engagement ends; then the node
finishes (exit code 0). The scenario comes from parameters or from a scenario YAML file
(`scenario_file`, keys as in tti_core.physics.scenario; a key in the file wins over the parameter).

Real time (default): a timer at the frame rate; a consumer that lags more than its queue loses
frames (the ring node counts them). As fast as possible (`realtime:=false`): one frame per
executor turn, /clock published with each frame's stamp, and paced on uv/window so that at most
`max_frames_ahead` frames are in flight downstream (no drops across processes). `lossless:=true`
paces real time the same way: a frame is held back, never lost, while the ring node lags (for
tests and soaks that need every frame; a real sensor cannot wait).
Frame k's noise comes from (seed, k): the same seed gives the same frames at any pace.

    ros2 run tti_sensor_sim uv_imager --ros-args -p scenario_file:=engagement.yaml -p realtime:=false
"""
from __future__ import annotations

import math
import time
from dataclasses import fields

from rclpy.duration import Duration
from rclpy.node import Node
from rosgraph_msgs.msg import Clock

from tti_core.physics.scenario import DESCRIPTIONS, Scenario, load_scenario, scenario_from_mapping
from tti_core.physics.simulation import Simulation
from tti_msgs.msg import EngagementTruth, RingSums, UvFrame
from tti_ros import qos, topics
from tti_ros.conversions import ARRAY_FRAME_ID, SENSOR_FRAME_IDS, BadMessage, frame_to_msg, msg_to_ring_bin, ns_to_stamp
from tti_ros.diagnostics import Diagnostics
from tti_ros.node_main import run
from tti_ros.parameters import Param, ParameterError, declare_parameters

#: Real time: at most this many overdue frames published in one timer tick. A lag is made up
#: 2 frames a tick, so a stall (an estimator building its tables in the same executor) is never
#: followed by a burst that overflows the subscribers' queues (tti_ros.qos.DEPTH).
MAX_CATCH_UP_FRAMES = 3


def _check_frame_id(value: str) -> None:
    if not value or value.startswith("/"):
        raise ValueError(f"frame_id = {value!r} is not accepted: a tf2 frame name, non-empty, without a leading '/'")


def _check_sensor_frame_ids(value: list) -> None:
    if len(value) != 6:
        raise ValueError(f"sensor_frame_ids has {len(value)} names: give six (+x, -x, +y, -y, +z, -z)")
    for name in value:
        _check_frame_id(name)


SCENARIO_PARAMS = [Param(f.name, getattr(Scenario(), f.name), DESCRIPTIONS[f.name]) for f in fields(Scenario)]
RUN_PARAMS = [
    Param("scenario_file", "", "scenario YAML file; its keys override the parameters of the same name"),
    Param("realtime", True, "true: one frame per frame period of wall time; false: as fast as possible, with /clock"),
    Param("stamp_from_clock", False, "stamp frames from the node clock, frame 0 integrating from when it may go out, "
          "instead of from start_time_s"),
    Param("wait_for_subscribers", 0, "wait for this many uv/frame subscribers before the first frame", low=0, high=100),
    Param("wait_timeout_s", 30.0, "longest wait for subscribers before starting anyway", "s", low=0.0, high=3600.0),
    Param("start_delay_s", 0.0, "wait this long after the subscribers matched, before the first frame (lets every "
          "reader finish matching: a recorder must not miss frame 0)", "s", low=0.0, high=60.0),
    Param("max_frames_ahead", 10, "as fast as possible, or lossless in real time: frames ahead of the last "
          "uv/window seen (0: no pacing)", "frames", low=0, high=100000),
    Param("lossless", False, "real time paced on uv/window like as fast as possible: frames are held back while "
          "downstream lags, never lost (tests, soaks)"),
    Param("qos_reliability", "reliable", "reliability of uv/frame", choices=tuple(qos.RELIABILITY)),
    Param("frame_id", ARRAY_FRAME_ID, "frame_id of frames and truth: the sensor array's body frame (REP-103: "
          "x forward, y left, z up), placed on the platform by a static transform", check=_check_frame_id),
    Param("sensor_frame_ids", list(SENSOR_FRAME_IDS), "frame_id of the six images (+x, -x, +y, -y, +z, -z): "
          "each sensor's optical frame (z along its boresight, x toward increasing column, y toward increasing row)",
          check=_check_sensor_frame_ids),
]


class UvImagerNode(Node):
    """Render and publish the frames of one simulated engagement."""

    def __init__(self, **node_kwargs):
        super().__init__("uv_imager", **node_kwargs)
        self.p = declare_parameters(self, SCENARIO_PARAMS + RUN_PARAMS)
        self.sim = self._simulation()
        scenario = self.sim.scenario
        self.period_ns = int(round(scenario.frame_period_s * 1e9))
        self.stamp_offset_ns = 0  # added to the simulation's stamps; with stamp_from_clock set when frame 0 goes out
        self.diag = Diagnostics(self)
        frame_qos = qos.profile("frames", self.p.qos_reliability)
        self.frame_pub = self.create_publisher(UvFrame, topics.FRAME, frame_qos,
                                               event_callbacks=self.diag.publisher_events(topics.FRAME))
        self.truth_pub = self.create_publisher(EngagementTruth, topics.TRUTH, qos.profile("truth"),
                                               event_callbacks=self.diag.publisher_events(topics.TRUTH))
        self.clock_pub = None if self.p.realtime else self.create_publisher(Clock, topics.CLOCK, 10)
        self.last_window_index = -1
        self.pacing = (not self.p.realtime or self.p.lossless) and self.p.max_frames_ahead > 0
        self.window_topic = self.resolve_topic_name(topics.WINDOW)
        if self.pacing:
            self.create_subscription(RingSums, topics.WINDOW, self._on_window, qos.profile("sums"),
                                     event_callbacks=self.diag.subscription_events(topics.WINDOW))
        self.next_frame = 0
        self.finished = False
        self._wait_started = time.monotonic()
        self._matched_at = None
        self._started_ns = None  # clock time when frame 0 began integrating
        self._stalled_since = None
        period = scenario.frame_period_s if self.p.realtime else 0.0
        self.timer = self.create_timer(period, self._tick)
        self.get_logger().info(
            f"{scenario.intensity_mw_sr:g} mW/sr at {scenario.velocity_mps:g} m/s from "
            f"{scenario.start_range_m_effective:g} m, atmosphere {self.sim.atmosphere_index or 'explicit'}, "
            f"AOA ({scenario.azimuth_deg:g}, {scenario.elevation_deg:g}) deg: {self.sim.n_frames} frames "
            f"{'in real time' if self.p.realtime else 'as fast as possible'}; {self.frame_pub.topic_name} "
            f"{qos.describe(frame_qos)}, frame_id {self.p.frame_id}")

    def _simulation(self) -> Simulation:
        """The scenario from the parameters, overridden by the scenario file's keys, ready to play."""
        try:
            base = scenario_from_mapping({f.name: getattr(self.p, f.name) for f in fields(Scenario)})
            return Simulation(load_scenario(self.p.scenario_file, base) if self.p.scenario_file else base)
        except ValueError as err:
            raise ParameterError(f"scenario refused: {err}") from None

    def _on_window(self, msg: RingSums) -> None:
        try:
            item = msg_to_ring_bin(msg, 1)
        except BadMessage as err:  # a frame index from it could switch the pacing off for good
            self.diag.problem(f"bad_window_{err.kind}", f"pacing ignores a malformed /uv/window message ({err})")
            return
        self.last_window_index = max(self.last_window_index, item.last_frame_index)

    def _ready(self) -> bool:
        """Whether the next frame may go out: subscribers present, downstream keeping up."""
        if self._started_ns is None and not self._start_allowed():
            return False
        if not self.pacing or self.count_publishers(self.window_topic) == 0:
            return True
        if self.next_frame - self.last_window_index <= self.p.max_frames_ahead:
            self._stalled_since = None
            return True
        self._stalled_since = self._stalled_since or time.monotonic()
        if time.monotonic() - self._stalled_since > 5.0:  # downstream gone: do not hang
            self.diag.problem("downstream_stalled", f"{self.window_topic} stopped advancing for 5 s; pacing off")
            self.pacing = False
        return False

    def _start_allowed(self) -> bool:
        """Before frame 0: enough subscribers (or the wait timed out), then start_delay_s more."""
        now = time.monotonic()
        if self._matched_at is None:
            if self.frame_pub.get_subscription_count() >= self.p.wait_for_subscribers:
                self._matched_at = now
            elif now - self._wait_started >= self.p.wait_timeout_s:
                self.diag.problem("no_subscribers", f"starting without {self.p.wait_for_subscribers} subscribers "
                                  f"after {self.p.wait_timeout_s:g} s")
                self._matched_at = now
            else:
                return False
        if now - self._matched_at < self.p.start_delay_s:
            return False
        self._started_ns = self.get_clock().now().nanoseconds
        if self.p.stamp_from_clock:  # frame 0 integrates from now: the wait is not latency
            self.stamp_offset_ns = self._started_ns - int(round(self.sim.start_time_s * 1e9))
        return True

    def _tick(self) -> None:
        if self.finished or not self._ready():
            return
        if not self.p.realtime:
            self._publish_next()
            return
        # real time: every frame whose integration has ended goes out, so a slow first frame (tables
        # built on first use) or a stall is caught up instead of delaying every later frame
        due = min(self.sim.n_frames, (self.get_clock().now().nanoseconds - self._started_ns) // self.period_ns)
        for _ in range(min(due - self.next_frame, MAX_CATCH_UP_FRAMES)):
            self._publish_next()

    def _publish_next(self) -> None:
        """Render, stamp and publish the next frame and its truth."""
        k = self.next_frame
        frame = self.sim.frame(k)
        stamp_ns = int(round(self.sim.frame_end_s(k) * 1e9)) + self.stamp_offset_ns
        if self.clock_pub is not None:
            self.clock_pub.publish(Clock(clock=ns_to_stamp(stamp_ns)))
        self.frame_pub.publish(frame_to_msg(frame.counts, stamp_ns, k, self.sim.scenario.frame_period_s,
                                            self.sim.scenario.bit_depth, frame.saturated_pixels,
                                            self.p.frame_id, self.p.sensor_frame_ids))
        self.truth_pub.publish(self._truth_msg(k, stamp_ns))
        if frame.saturated_pixels:
            self.diag.problem("saturated", f"frame {k}: {frame.saturated_pixels} saturated pixels")
        else:
            self.diag.ok(f"frame {k} of {self.sim.n_frames}")
        self.diag.counters["frames"] += 1
        self.next_frame += 1
        if self.next_frame >= self.sim.n_frames:
            self.timer.cancel()
            self.finished = True
            self.get_logger().info(f"engagement done: {self.next_frame} frames")

    def flush(self, timeout_s: float) -> None:
        """Wait, at most timeout_s, until every subscriber has acknowledged the frames and truths
        published (reliable QoS): the samples a lagging subscriber has not yet taken leave with this
        process otherwise, and no node downstream can count them as lost."""
        for pub in (self.frame_pub, self.truth_pub):
            if not pub.wait_for_all_acked(Duration(seconds=timeout_s)):
                self.get_logger().warning(f"{pub.topic_name}: not every subscriber acknowledged the last "
                                          f"messages within {timeout_s:g} s; exiting without them")

    def _truth_msg(self, k: int, stamp_ns: int) -> EngagementTruth:
        truth, sc, atm = self.sim.truth(k), self.sim.scenario, self.sim.atmosphere
        msg = EngagementTruth(frame_index=k, tti_s=truth.tti_s, range_m=truth.range_m,
                              closing_velocity_mps=sc.velocity_mps, intensity_mw_sr=sc.intensity_mw_sr,
                              aoa_azimuth_rad=math.radians(sc.azimuth_deg),
                              aoa_elevation_rad=math.radians(sc.elevation_deg),
                              atmosphere_index=self.sim.atmosphere_index, ozone_ppb=atm.ozone_ppb,
                              visibility_km=atm.visibility_km, arena=atm.arena, altitude_m=atm.altitude_m)
        msg.header.stamp = ns_to_stamp(stamp_ns)
        msg.header.frame_id = self.p.frame_id
        return msg


def main(args=None) -> int:
    return run(UvImagerNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
