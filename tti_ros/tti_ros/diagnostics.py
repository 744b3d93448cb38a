"""/diagnostics for every node (diagnostic_updater is not installable from the wheels).

A `Diagnostics` keeps the node's current level and message plus named counters, publishes a
diagnostic_msgs/DiagnosticArray once a second and at once when the level worsens or a new kind
of problem appears, and logs
each distinct problem once per `log_period_s` so a stream of bad messages gives one clear
line, not a flood (docs/design.md 9).

A QoS mismatch is such a problem: a best-effort publisher beside a reliable subscriber (or a
volatile publisher beside a transient_local one) is matched by nobody, and DDS delivers
nothing between them. `subscription_events(topic)` and `publisher_events(topic)` give the
event callbacks to pass to create_subscription / create_publisher, so that rclpy's
incompatible-QoS event reaches /diagnostics (counter `incompatible_qos`, ERROR) and the log.
"""
from __future__ import annotations

import time
from collections import Counter

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks, qos_policy_name_from_kind
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy

from tti_ros.topics import DIAGNOSTICS

# DiagnosticStatus levels as ints (the message constants are bytes).
OK, WARN, ERROR = (int.from_bytes(level, "little") for level in
                   (DiagnosticStatus.OK, DiagnosticStatus.WARN, DiagnosticStatus.ERROR))


class Diagnostics:
    """Status, counters and rate-limited problem reports of one node."""

    def __init__(self, node: Node, hardware_id: str = "uv_array", period_s: float = 1.0,
                 log_period_s: float = 1.0):
        self._node = node
        self._hardware_id = hardware_id
        self._pub = node.create_publisher(DiagnosticArray, DIAGNOSTICS,
                                          QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
        self._level = OK
        self._message = "starting"
        self.counters: Counter[str] = Counter()
        self.values: dict[str, str] = {}
        self._last_logged: dict[str, float] = {}
        self._log_period_s = log_period_s
        self._timer = node.create_timer(period_s, self.publish)

    def ok(self, message: str) -> None:
        """The node works normally (again); the counters keep the history of problems."""
        self._level, self._message = OK, message

    def problem(self, kind: str, message: str, level: int = WARN, count: int = 1) -> None:
        """Count (by count: e.g. the frames a gap lost) and report a problem of a kind (e.g.
        'bad_image'); log it once per period."""
        self.counters[kind] += count
        worse = level > self._level
        self._level, self._message = max(level, self._level), message
        now = time.monotonic()
        if now - self._last_logged.get(kind, -1e9) >= self._log_period_s:
            self._last_logged[kind] = now
            repeats = self.counters[kind]
            text = f"{message}" + (f" ({repeats} so far)" if repeats > 1 else "")
            # one call site per severity: rclpy refuses a second severity from the same line
            if level >= ERROR:
                self._node.get_logger().error(text)
            else:
                self._node.get_logger().warning(text)
        if worse or self.counters[kind] == count:  # a worse level, or a kind of problem not seen before
            self.publish()

    def subscription_events(self, topic: str) -> SubscriptionEventCallbacks:
        """Event callbacks for a subscription of topic: an incompatible publisher is reported."""
        return SubscriptionEventCallbacks(incompatible_qos=self._incompatible_qos(
            topic, "a publisher offers QoS incompatible with this subscription", "nothing it sends arrives here"))

    def publisher_events(self, topic: str) -> PublisherEventCallbacks:
        """Event callbacks for a publisher of topic: an incompatible subscriber is reported."""
        return PublisherEventCallbacks(incompatible_qos=self._incompatible_qos(
            topic, "a subscriber requests QoS incompatible with this publisher", "it receives nothing from here"))

    def _incompatible_qos(self, topic: str, what: str, effect: str):
        name = self._node.resolve_topic_name(topic)

        def report(event) -> None:
            policy = qos_policy_name_from_kind(event.last_policy_kind)
            self.problem("incompatible_qos", f"{name}: {what} ({policy}): {effect}; give both ends the same "
                         f"{policy.lower()} (e.g. the qos_reliability parameters)", level=ERROR,
                         count=max(1, event.total_count_change))
        return report

    def publish(self) -> None:
        """Send the current status on /diagnostics."""
        status = DiagnosticStatus(level=bytes([self._level]), name=self._node.get_fully_qualified_name(),
                                  message=self._message, hardware_id=self._hardware_id)
        pairs = [(k, str(v)) for k, v in sorted(self.counters.items())] + sorted(self.values.items())
        status.values = [KeyValue(key=k, value=v) for k, v in pairs]
        msg = DiagnosticArray(status=[status])
        msg.header.stamp = self._node.get_clock().now().to_msg()
        self._pub.publish(msg)
