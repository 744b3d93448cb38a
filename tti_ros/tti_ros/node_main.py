"""The main() shared by every node: init, spin, and a clean exit on SIGINT or SIGTERM.

rclpy's own signal handlers shut the context down wherever the signal lands, so a signal
during a node's constructor leaves it half made (a bag writer never closed, RCLError
tracebacks). Here SIGINT and SIGTERM only request a stop; the spin loop sees the request
within 0.1 s, the nodes are destroyed in order (a recorder closes its bag) and then rclpy is
shut down.

Long start-up work (param_match building its canonical set: 35 to 90 s) runs inside
`interruptible()`: there a stop signal ends it at once (StartCancelled), instead of waiting for
the spin loop that has not begun.

Exit codes: 0 after a clean shutdown (a signal, or the nodes finishing their work: a node
that sets its `finished` attribute to True ends the spin), 2 when the command line or a
parameter was refused at start-up (one line on stderr): a namespace ROS refuses, a file given to
--params-file that is no parameters file (tti_ros.ros_args), ROS arguments rcl cannot parse
(such as `-p method:=`), a value outside its range, naming the range (tti_ros.parameters).
"""
from __future__ import annotations

import os
import re
import signal
import sys
import tempfile
import threading
import time
from contextlib import contextmanager
from typing import Callable, Sequence

import rclpy
from rclpy._rclpy_pybind11 import RCLError
from rclpy.executors import SingleThreadedExecutor
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

from tti_ros.parameters import ParameterError
from tti_ros.ros_args import ArgumentError, check_ros_args

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)
#: After a stop, keep taking queued messages this long before the nodes are destroyed.
SHUTDOWN_DRAIN_S = 0.3
#: The executors a node's main can spin on. single_threaded is rclpy's Python executor;
#: events is rclpy's C++ EventsExecutor (experimental in Jazzy), which takes a fraction of the
#: Python executor's time per callback: aoa_rings and the recorder, 100 frames a second, spin on
#: it (measured beside a 100 Hz imager: aoa_rings spent 0.76 ms of CPU a frame outside its
#: callback, against 1.6 ms on single_threaded; bench/bench_pipeline.py --baseline-rev times the
#: nodes before and after). Jazzy's EventsExecutor takes no guard conditions ("Guard conditions
#: not supported"), which the estimator workers hand their results back with: those nodes, and
#: the pipeline that holds them, stay on single_threaded.
EXECUTORS = {"single_threaded": SingleThreadedExecutor, "events": EventsExecutor}
#: A finished node's flush() (a publisher waiting for its subscribers' acknowledgements) waits at
#: most this long: a subscriber that has died must not hold the exit.
FLUSH_TIMEOUT_S = 10.0


def relink_asked(nodes: Sequence[Node]) -> bool:
    """Whether a node asked to be made again on a new DDS participant (tti_ros.link_watch)."""
    return any(getattr(n, "relink", False) for n in nodes)


def spin_until_finished(nodes: Sequence[Node], stop: threading.Event, drain_s: float = 0.0,
                        executor: str = "single_threaded") -> None:
    """Spin the nodes in one executor until stop is set, rclpy shuts down, or all finishing nodes
    have been finished for drain_s seconds (for messages still on their way; a node that is
    unfinished again, such as a monitor that sees new work, restarts the drain). A node whose
    `busy` is True (an estimator worker with windows to do) holds the drain back too. When the
    nodes finish, each finishing node's `flush(timeout_s)`, if it has one, runs before the return.
    executor names one of EXECUTORS."""
    executor = EXECUTORS[executor]()
    for node in nodes:
        executor.add_node(node)
    finishing = [n for n in nodes if hasattr(n, "finished")]
    drain_until = None
    while rclpy.ok() and not stop.is_set() and not relink_asked(nodes):
        if not (finishing and all(n.finished for n in finishing)) or any(getattr(n, "busy", False) for n in nodes):
            drain_until = None
        elif drain_until is None:
            drain_until = time.monotonic() + drain_s
        elif time.monotonic() >= drain_until:
            for node in finishing:
                flush = getattr(node, "flush", None)
                if flush is not None:
                    flush(FLUSH_TIMEOUT_S)
            break
        executor.spin_once(timeout_sec=0.05 if drain_until else 0.1)
    # take what already arrived (a recorder writes messages acknowledged before the signal)
    end = time.monotonic() + SHUTDOWN_DRAIN_S
    while rclpy.ok() and time.monotonic() < end:
        executor.spin_once(timeout_sec=0.01)
    executor.shutdown()  # releases the nodes before they are destroyed (the events executor holds them in C++)


class StartCancelled(Exception):
    """A stop signal arrived during interruptible start-up work."""


_stop = threading.Event()  # set by a stop signal while run() is in charge
_interruptible = 0  # depth of interruptible() blocks on the main thread


def _on_stop_signal(*_) -> None:
    _stop.set()
    if _interruptible:
        raise StartCancelled()


@contextmanager
def interruptible():
    """A block of start-up work that a stop signal ends at once (StartCancelled; run() then exits 0)."""
    global _interruptible
    if _stop.is_set():
        raise StartCancelled()
    _interruptible += 1
    try:
        yield
    finally:
        _interruptible -= 1


def _init(args: list[str] | None) -> None:
    """rclpy.init; ROS arguments rcl cannot parse raise ParameterError with rcl's reason as one line
    (rcl also logs a line of its own: it is held back, and let through only if init succeeds)."""
    held = tempfile.TemporaryFile(mode="w+b")
    saved = os.dup(2)
    os.dup2(held.fileno(), 2)
    try:
        rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
        failure = None
    except RCLError as err:
        failure = err
    finally:
        os.dup2(saved, 2)
        os.close(saved)
    if failure is None:
        held.seek(0)
        os.write(2, held.read())
        held.close()
        return
    held.close()
    reason = re.sub(r",? at /\S+:\d+", "", str(failure)).replace("failed to initialize rcl: ", "")
    reason = " ".join(reason.split()).replace("Error: error not set", "").strip(" .")
    raise ParameterError(f"ROS arguments refused: {reason} (a parameter is -p name:=value)")


def run(make_nodes: Callable[[], Node | Sequence[Node]], args: list[str] | None = None, drain_s: float = 0.0,
        executor: str = "single_threaded") -> int:
    """Create the node(s) with make_nodes() and spin them on the named executor (EXECUTORS) until
    a stop; return the exit code. A node that sets its `relink` attribute (tti_ros.link_watch)
    ends the spin, and the nodes are destroyed and made again on a new rclpy context."""
    _stop.clear()
    previous = {sig: signal.signal(sig, _on_stop_signal) for sig in STOP_SIGNALS}
    try:
        check_ros_args(sys.argv if args is None else args)
    except ArgumentError as err:
        return _refused(str(err), previous)
    nodes: list[Node] = []
    code = 0
    try:
        _init(args)
        while True:
            made = make_nodes()
            nodes = list(made) if isinstance(made, (list, tuple)) else [made]
            spin_until_finished(nodes, _stop, drain_s, executor)
            if _stop.is_set() or not relink_asked(nodes):
                break
            # a node asked for a new DDS participant (tti_ros.link_watch): the same nodes, made again
            for node in reversed(nodes):
                node.destroy_node()
            nodes = []
            rclpy.try_shutdown()
            _init(args)
    except ParameterError as err:
        print(f"[ERROR] {' '.join(str(err).split())}", file=sys.stderr)  # one line, whatever the reason holds
        code = 2
    except (KeyboardInterrupt, StartCancelled):
        pass
    finally:
        for node in reversed(nodes):
            node.destroy_node()
        rclpy.try_shutdown()
        _restore(previous)
    return code


def _restore(handlers: dict) -> None:
    for sig, handler in handlers.items():
        signal.signal(sig, handler)


def _refused(reason: str, handlers: dict) -> int:
    """One line on stderr, the signal handlers back, exit code 2."""
    print(f"[ERROR] {reason}", file=sys.stderr)
    _restore(handlers)
    return 2
