"""play: publish a bag's messages onto their topics, like `ros2 bag play`.

Messages go out as the serialized bytes stored in the bag (no deserialization), in log-time
order, with the original spacing divided by `rate`, or as fast as the executor turns over
(`fast`: one message per turn, so nodes composed in the same process never fall behind).
With `clock` it publishes /clock from the bag's log times, for nodes on use_sim_time.

Each topic is offered the QoS its publishers offered when it was recorded (rosbag2's
adapt_offer_to_recorded_offers: the recorded profile when all publishers agreed, durability and
reliability included; the recorded depth where the bag knows it, else 100).

Before the first message the whole bag is checked (tti_ros.bagio.open_bag: CRCs, counts,
metadata.yaml against the files). A bag that cannot be replayed exactly is refused with one
line and exit code 2; `skip_damaged:=true` replays what is intact instead and reports what it
skipped. Topics whose type is not installed are skipped with one log line (docs/design.md 9); a bag
with nothing to replay is refused. Reads metadata.yaml versions 1 to 9, MCAP and sqlite3
storage, and a bare .mcap file as other writers make it.

    ros2 run tti_bringup play --ros-args -p bag:=bags/run1 -p rate:=2.0
"""
from __future__ import annotations

import os
import time

from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, LivelinessPolicy, QoSProfile, ReliabilityPolicy
from rclpy.duration import Duration
from rosgraph_msgs.msg import Clock

from tti_ros.bag_qos import INFINITE, Qos, offer_for_replay
from tti_ros.bagio import BagError, open_bag
from tti_ros.conversions import ns_to_stamp
from tti_ros.diagnostics import Diagnostics
from tti_ros.msgtypes import import_message_type
from tti_ros.node_main import run
from tti_ros.parameters import Param, ParameterError, declare_parameters

#: Depth offered where the bag does not know the publisher's (discovery reports 0): slack for a
#: slow subscriber when replaying as fast as the executor turns (rosbag2's default is 10).
UNKNOWN_DEPTH = 100


def _check_bag(path: str) -> None:
    if not path or not os.path.exists(path):
        raise ValueError(f"bag = {path!r} does not exist: give a rosbag2 directory or an .mcap / .db3 file")


PARAMS = [
    Param("bag", "", "rosbag2 directory to replay", check=_check_bag),
    Param("rate", 1.0, "replay speed factor (2.0 = twice as fast)", low=1e-3, high=1e3),
    Param("fast", False, "ignore the recorded spacing: publish as fast as possible"),
    Param("clock", False, "publish /clock from the bag's log times"),
    Param("topics", [""], "topics to replay (empty: all)"),
    Param("skip_damaged", False, "replay what is intact of a damaged bag (and report what is skipped) "
          "instead of refusing it"),
    Param("start_delay_s", 0.5, "wait before the first message, for subscribers to match", "s",
          low=0.0, high=60.0),
]


class Player(Node):
    """Publish the bag's messages in order, paced by their log times."""

    def __init__(self, **node_kwargs):
        super().__init__("play", **node_kwargs)
        try:
            self.p = declare_parameters(self, PARAMS)
            self.diag = Diagnostics(self)
            self.finished = False
            self.bag = self._open()
            self._pubs = {}
            for topic in self._replayable(wanted=[t for t in self.p.topics or [] if t]):
                msg_class = import_message_type(self.bag.topics[topic].info.type)
                self._pubs[topic] = self.create_publisher(msg_class, topic,
                                                          self._qos(self.bag.topics[topic].info.offered_qos))
        except ParameterError:
            self.destroy_node()  # refused: no half-made node left in the graph of a process that goes on
            raise
        self._clock_pub = self.create_publisher(Clock, "/clock", 10) if self.p.clock else None
        self._messages = self.bag.messages(list(self._pubs), skip_damaged=self.p.skip_damaged)
        self._first_log_ns = None
        self._wall_start = None
        self._pending = None
        self.published = 0
        self._timer = self.create_timer(self.p.start_delay_s or 1e-3, self._start)
        self.get_logger().info(f"replaying {self.p.bag}: {len(self._pubs)} topics, "
                               f"{'as fast as possible' if self.p.fast else f'rate {self.p.rate:g}'}")

    def _open(self):
        try:
            return open_bag(self.p.bag)
        except (BagError, OSError) as err:
            raise ParameterError(f"bag = {self.p.bag!r} cannot be read: {err}") from None

    def _replayable(self, wanted: list[str]) -> list[str]:
        """The topics to replay; ParameterError (one line, exit 2) if the bag cannot be replayed
        exactly (unless skip_damaged), a wanted topic is not in it, or nothing is left to replay."""
        bag, log = self.bag, self.get_logger()
        for note in bag.notes:
            log.info(note)
        if bag.problems and not self.p.skip_damaged:
            more = f" (and {len(bag.problems) - 1} more: bag_info lists them)" if len(bag.problems) > 1 else ""
            raise ParameterError(f"bag = {self.p.bag!r} cannot be replayed exactly: {bag.problems[0]}{more}; "
                                 "skip_damaged:=true replays what is intact")
        for problem in bag.problems:
            self.diag.problem("damaged", f"skipping: {problem}")
        missing = [t for t in wanted if t not in bag.topics]
        if missing:
            raise ParameterError(f"topics: {', '.join(missing)} not in the bag, which holds "
                                 f"{', '.join(sorted(bag.topics)) or 'no topic'}")
        topics, unknown = [], []
        for name in wanted or sorted(bag.topics):
            info = bag.topics[name].info
            if bag.topics[name].found == 0:
                continue
            if info.serialization_format != "cdr":
                unknown.append(f"{name} ({info.serialization_format or 'no'} encoding, not cdr)")
                continue
            try:
                import_message_type(info.type)
            except ValueError:
                unknown.append(f"{name} ({info.type or 'no type'} not installed)")
                continue
            topics.append(name)
        if unknown:
            self.diag.problem("unknown_type", f"not replaying {len(unknown)} topics: {'; '.join(unknown)}")
        if not topics:
            why = "; ".join(unknown) if unknown else "it holds no message"
            raise ParameterError(f"bag = {self.p.bag!r} has nothing this play can replay: {why}")
        return topics

    @staticmethod
    def _qos(recorded: list[Qos]) -> QoSProfile:
        """The QoS to offer: the recorded publishers' (bag_qos.offer_for_replay) as an rclpy profile."""
        q = offer_for_replay(recorded, unknown_depth=UNKNOWN_DEPTH)

        def duration(pair):
            return Duration() if pair == INFINITE else Duration(seconds=pair[0], nanoseconds=pair[1])
        return QoSProfile(history=HistoryPolicy[q.history.upper()], depth=q.depth,
                          reliability=ReliabilityPolicy[q.reliability.upper()],
                          durability=DurabilityPolicy[q.durability.upper()],
                          deadline=duration(q.deadline), lifespan=duration(q.lifespan),
                          liveliness=LivelinessPolicy[q.liveliness.upper()],
                          liveliness_lease_duration=duration(q.liveliness_lease_duration),
                          avoid_ros_namespace_conventions=q.avoid_ros_namespace_conventions)

    def _start(self) -> None:
        self._timer.cancel()
        self._wall_start = time.monotonic()
        self._timer = self.create_timer(0.0 if self.p.fast else 0.001, self._tick)

    def _tick(self) -> None:
        """Publish what is due: one message per turn when fast, else all whose time has come."""
        while True:
            if self._pending is None:
                try:
                    self._pending = next(self._messages, None)
                except (BagError, OSError) as err:  # the file changed under the replay
                    self.get_logger().error(f"replay stopped: {err}")
                    self._pending = None
                    self.bag.problems.append(str(err))
                if self._pending is None:
                    self._timer.cancel()
                    self.finished = True
                    self.get_logger().info(self._report())
                    return
            msg = self._pending
            if self._first_log_ns is None:
                self._first_log_ns = msg.log_time_ns
            if not self.p.fast:
                due = self._wall_start + (msg.log_time_ns - self._first_log_ns) * 1e-9 / self.p.rate
                if time.monotonic() < due:
                    return
            if self._clock_pub is not None:
                self._clock_pub.publish(Clock(clock=ns_to_stamp(msg.log_time_ns)))
            self._pubs[msg.topic].publish(msg.data)
            self.published += 1
            self._pending = None
            if self.p.fast:
                return


    def _report(self) -> str:
        """The closing line: what was published and, for a damaged bag, what was skipped."""
        held = sum(t.info.message_count for name, t in self.bag.topics.items() if name in self._pubs)
        text = f"replay done: {self.published} messages"
        if self.bag.problems:
            text += (f"; skipped {max(held - self.published, 0)} of the {held} the metadata counts on these topics "
                     f"({len(self.bag.problems)} problems: {self.bag.problems[0]})")
        return text


def main(args=None) -> int:
    return run(Player, args)


if __name__ == "__main__":
    raise SystemExit(main())
