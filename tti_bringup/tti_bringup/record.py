"""record: write topics into a rosbag2 directory with MCAP storage, like `ros2 bag record`.

Subscribes to the requested topics as they appear in the graph, takes the serialized bytes as
they arrive (raw subscriptions: no deserialization) and writes them with the node clock's
receive time (sim time under use_sim_time). As rosbag2 does, it records each publisher's offered
QoS (one offered_qos_profiles entry per publisher, as discovery reports it: reliability and
durability, history unknown and depth 0) and subscribes reliable only if every publisher offers
it, transient_local only if every publisher does. zstd-compressed chunks with CRCs, embedded
message definitions; a chunk reaches the file every `chunk_period_s`, so a recorder killed
outright (SIGKILL, power loss) loses at most that much (bag_recover rescues the rest). SIGINT
or SIGTERM closes the bag cleanly: summary, index and metadata.yaml written.

    ros2 run tti_bringup record --ros-args -p output:=bags/run1
"""
from __future__ import annotations

import os
from pathlib import Path

from rclpy.validate_topic_name import validate_topic_name
from rclpy.exceptions import InvalidTopicNameException

from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy, DurabilityPolicy

from tti_bringup.pipeline import ESTIMATORS
from tti_ros import topics
from tti_ros.bag_qos import qos_from_endpoint
from tti_ros.bagio import COMPRESSION, BagWriter, project_typestore
from tti_ros.diagnostics import Diagnostics
from tti_ros.msgtypes import import_message_type, project_msg_dirs
from tti_ros.node_main import run
from tti_ros.parameters import Param, ParameterError, declare_parameters

#: Every topic the project publishes (docs/design.md 3); the default selection.
ESTIMATE_FAMILIES = tuple(ESTIMATORS)  # each estimator name is its topic family
PROJECT_TOPICS = topics.project_topics(ESTIMATE_FAMILIES)  # relative: they resolve in the recorder's namespace


def _check_output(path: str) -> None:
    if not path:
        raise ValueError("output = '' is not accepted: give a directory path for the new bag")
    if os.path.exists(path):
        raise ValueError(f"output = {path!r} exists already: a bag is written into a new directory")
    parent = os.path.dirname(os.path.abspath(path))
    while not os.path.exists(parent):
        parent = os.path.dirname(parent)
    if not os.path.isdir(parent) or not os.access(parent, os.W_OK | os.X_OK) or parent.startswith(("/proc", "/sys")):
        raise ValueError(f"output = {path!r} cannot be created: {parent} is not a writable directory")


def _check_topics(topics) -> None:
    names = [t for t in topics or [] if t]
    if not names:
        raise ValueError("topics = [] names no topic: list at least one topic to record "
                         "(all_topics:=true records every topic, whatever this list holds)")
    for name in names:
        try:
            validate_topic_name(name)
        except InvalidTopicNameException:
            raise ValueError(f"topics: {name!r} is not a valid ROS topic name") from None


PARAMS = [
    Param("output", "", "directory of the new bag (must not exist)", check=_check_output),
    Param("topics", PROJECT_TOPICS, "topics to record (relative names resolve in the recorder's namespace, as "
          "ros2 bag record resolves them)", check=_check_topics),
    Param("all_topics", False, "record every topic that appears (like ros2 bag record -a)"),
    Param("compression", "zstd", "MCAP chunk compression", choices=COMPRESSION),
    Param("discovery_period_s", 0.2, "how often to look for new topics", "s", low=0.01, high=10.0),
    Param("chunk_period_s", 0.05, "how often the open chunk is written to the file: at most this much is lost "
          "if the recorder is killed outright", "s", low=0.005, high=10.0),
]


class Recorder(Node):
    """Subscribe raw to topics as they appear and write each message into the bag."""

    def __init__(self, **node_kwargs):
        super().__init__("record", **node_kwargs)
        self.p = declare_parameters(self, PARAMS)
        self.diag = Diagnostics(self)
        try:
            self.bag = BagWriter(self.p.output, project_typestore(project_msg_dirs()), self.p.compression)
        except OSError as err:
            raise ParameterError(f"output = {self.p.output!r} cannot be created: {err.strerror or err}") from None
        self._topics = {self.resolve_topic_name(t) for t in self.p.topics if t}
        self._subs = {}
        self._skipped: set[str] = set()
        self._discover()
        # discovery on the steady clock: under use_sim_time the node clock stands still until /clock
        # ticks, and the simulator waits for this recorder before it ticks
        self.create_timer(self.p.discovery_period_s, self._discover, clock=Clock(clock_type=ClockType.STEADY_TIME))
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(self.p.chunk_period_s, self.bag.flush_chunk, clock=steady)
        self.get_logger().info(f"recording to {self.p.output} ({self.p.compression} chunks, "
                               f"written every {self.p.chunk_period_s:g} s)")

    def _wanted(self, topic: str) -> bool:
        return self.p.all_topics or topic in self._topics

    def _discover(self) -> None:
        for topic, types in self.get_topic_names_and_types():
            if topic in self._subs or topic in self._skipped or not self._wanted(topic):
                continue
            try:
                msg_class = import_message_type(types[0])
            except ValueError as err:
                self._skipped.add(topic)
                self.diag.problem("unknown_type", f"not recording {topic}: {err}")
                continue
            pubs = self.get_publishers_info_by_topic(topic)
            if not pubs:
                continue  # the topic's publishers are not fully discovered yet: next round
            qos = self._subscription_qos(pubs)
            self.bag.add_topic(topic, types[0], [qos_from_endpoint(p.qos_profile) for p in pubs])
            self._subs[topic] = self.create_subscription(
                msg_class, topic, lambda data, t=topic: self._write(t, data), qos, raw=True)
            self.get_logger().info(f"recording {topic} [{types[0]}]")
        self.diag.values["topics"] = str(len(self._subs))

    @staticmethod
    def _subscription_qos(pubs) -> QoSProfile:
        """Reliable if every publisher offers it (else best effort), transient_local likewise, as
        rosbag2's Rosbag2QoS::adapt_request_to_offers; a deep queue, so a busy recorder drops nothing."""
        reliable = all(p.qos_profile.reliability == ReliabilityPolicy.RELIABLE for p in pubs)
        transient = all(p.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for p in pubs)
        return QoSProfile(depth=1000,
                          reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
                          durability=DurabilityPolicy.TRANSIENT_LOCAL if transient else DurabilityPolicy.VOLATILE)

    def _write(self, topic: str, data: bytes) -> None:
        self.bag.write(topic, self.get_clock().now().nanoseconds, data)
        self.diag.counters["messages"] += 1

    def destroy_node(self) -> None:
        """Close the bag (summary, index, metadata.yaml) before the node goes."""
        self.bag.close()
        total = sum(self.bag.counts.values())
        self.get_logger().info(f"bag closed: {Path(self.p.output)} with {total} messages")
        super().destroy_node()


def main(args=None) -> int:
    return run(Recorder, args, executor="events")  # a frame, a window and more every 10 ms: the C++ executor


if __name__ == "__main__":
    raise SystemExit(main())
