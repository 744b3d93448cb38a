"""echo: print a topic's messages as YAML, like `ros2 topic echo`, where ros2cli is missing.

    ros2 run tti_bringup echo /uv/rings --once
    ros2 run tti_bringup echo tti/param_match/estimate --count 5 --field tti_s
    ros2 run tti_bringup echo /pod1/uv/frame --once --no-arr
    ros2 run tti_bringup echo uv/frame --once --ros-args -r __ns:=/pod1   # the same topic

A relative name resolves in the echo node's namespace (/ unless --ros-args moves it), as
`ros2 topic echo` resolves it. The type comes from the graph (it waits up to --timeout s for a
publisher). Exit code 0 after printing what was asked, 1 if no publisher or message came in
time, 2 for a bad option (one line: a negative count or length, a --field the topic's type does
not have).
"""
from __future__ import annotations

import argparse
import signal
import sys
import threading
import time

import rclpy
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions
from rclpy.utilities import remove_ros_args
from rclpy.qos import QoSProfile, ReliabilityPolicy

from tti_ros.msgtypes import import_message_type
from tti_ros.node_main import STOP_SIGNALS
from tti_ros.msgyaml import field, message_to_yaml


class _OneLineParser(argparse.ArgumentParser):
    """An argument parser whose errors are one line (and exit code 2), without the usage block."""

    def error(self, message):
        self.exit(2, f"{self.prog}: {message} (--help lists the options)\n")


def parse_args(argv):
    parser = _OneLineParser(prog="echo", description="Print a topic's messages as YAML.")
    parser.add_argument("topic")
    parser.add_argument("--once", action="store_true", help="print one message and exit")
    parser.add_argument("--count", type=int, default=0, help="print this many messages and exit")
    parser.add_argument("--field", default="", help="print only this field, e.g. header.stamp")
    parser.add_argument("--no-arr", action="store_true", help="print arrays as their type and length")
    parser.add_argument("--truncate-length", type=int, default=128, help="array items to print")
    parser.add_argument("--timeout", type=float, default=10.0, help="seconds to wait for a publisher and for each message")
    opts = parser.parse_args(argv)
    for name in ("count", "truncate_length"):
        if getattr(opts, name) < 0:
            parser.error(f"--{name.replace('_', '-')} {getattr(opts, name)} is negative: give 0 or more")
    if not opts.timeout > 0:
        parser.error(f"--timeout {opts.timeout:g} is not a positive number of seconds")
    return opts


def check_field(msg_class, path: str) -> None:
    """ValueError naming the first part of path ('a.b') that msg_class's messages do not have."""
    parts = path.split(".")
    for k, part in enumerate(parts):
        fields = msg_class.get_fields_and_field_types()
        if part not in fields:
            raise ValueError(f"--field {path}: {msg_class.__name__} has no field {part!r} (it has {', '.join(fields)})")
        kind = fields[part]
        if k + 1 < len(parts):
            if "/" not in kind or kind.startswith("sequence<") or "[" in kind:
                raise ValueError(f"--field {path}: {part} is a {kind}, which has no field {parts[k + 1]!r}")
            package, name = kind.split("/")
            msg_class = import_message_type(f"{package}/msg/{name}")


class Echo(Node):
    """Subscribe to one topic and print each message."""

    def __init__(self, opts):
        super().__init__("echo")
        self.opts = opts
        self.topic = self.resolve_topic_name(opts.topic)  # relative names in this node's namespace
        self.printed = 0
        self.limit = 1 if opts.once else opts.count
        self.sub = None

    def find_type(self) -> str | None:
        for topic, types in self.get_topic_names_and_types():
            if topic == self.topic:
                return types[0]
        return None

    def subscribe(self, msgtype: str) -> None:
        pubs = self.get_publishers_info_by_topic(self.topic)
        reliable = bool(pubs) and all(p.qos_profile.reliability == ReliabilityPolicy.RELIABLE for p in pubs)
        qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT)
        self.sub = self.create_subscription(import_message_type(msgtype), self.topic, self.on_message, qos)

    def on_message(self, msg) -> None:
        if self.done:
            return
        value = field(msg, self.opts.field) if self.opts.field else msg
        sys.stdout.write(message_to_yaml(value, self.opts.truncate_length, self.opts.no_arr) + "---\n")
        sys.stdout.flush()
        self.printed += 1

    @property
    def done(self) -> bool:
        return bool(self.limit) and self.printed >= self.limit


def spin_until(node: Node, predicate, timeout_s: float, stop: threading.Event) -> bool:
    """Spin node until predicate() holds, timeout_s passes or a stop is requested; return predicate()."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline and not predicate() and not stop.is_set():
        rclpy.spin_once(node, timeout_sec=0.05)
    return predicate()


def main(args=None) -> int:
    opts = parse_args(remove_ros_args(sys.argv)[1:] if args is None else args)
    stop = threading.Event()  # SIGINT / SIGTERM end the echo cleanly wherever they land
    for sig in STOP_SIGNALS:
        signal.signal(sig, lambda *_: stop.set())
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    node = Echo(opts)
    try:
        if not spin_until(node, lambda: node.find_type() is not None, opts.timeout, stop):
            if stop.is_set():
                return 0
            print(f"echo: no publisher on {node.topic} within {opts.timeout:g} s", file=sys.stderr)
            return 1
        msgtype = node.find_type()
        if opts.field:
            try:
                check_field(import_message_type(msgtype), opts.field)
            except ValueError as err:
                print(f"echo: {err}", file=sys.stderr)
                return 2
        node.subscribe(msgtype)
        if node.limit and not spin_until(node, lambda: node.done, opts.timeout * node.limit, stop):
            if stop.is_set():
                return 0
            print(f"echo: {node.printed} of {node.limit} messages on {node.topic} within the timeout",
                  file=sys.stderr)
            return 1
        while not node.limit and not stop.is_set():
            rclpy.spin_once(node, timeout_sec=0.1)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
