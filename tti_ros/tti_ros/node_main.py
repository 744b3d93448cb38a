"""The main() shared by every node: init, spin, and a clean exit on SIGINT or SIGTERM.

Exit codes: 0 after a clean shutdown (SIGINT, SIGTERM, or the nodes finishing their work:
a node that sets its `finished` attribute to True ends the spin), 2 when a parameter was
refused at start-up (one log line names it and its accepted range).
"""
from __future__ import annotations

import sys
from typing import Callable, Sequence

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node

from tti_ros.parameters import ParameterError


def spin_until_finished(nodes: Sequence[Node], executor=None) -> None:
    """Spin the nodes in one executor until shutdown or until every node that can finish has."""
    executor = executor or SingleThreadedExecutor()
    for node in nodes:
        executor.add_node(node)
    finishing = [n for n in nodes if hasattr(n, "finished")]
    while rclpy.ok():
        if finishing and all(n.finished for n in finishing):
            break
        executor.spin_once(timeout_sec=0.1)


def run(make_nodes: Callable[[], Node | Sequence[Node]], args: list[str] | None = None) -> int:
    """Create the node(s) with make_nodes() and spin them until shutdown; return the exit code."""
    code = 0
    nodes: list[Node] = []
    rclpy.init(args=args)
    try:
        made = make_nodes()
        nodes = list(made) if isinstance(made, (list, tuple)) else [made]
        spin_until_finished(nodes)
    except ParameterError as err:
        print(f"[ERROR] {err}", file=sys.stderr)
        code = 2
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        for node in nodes:
            node.destroy_node()
        rclpy.try_shutdown()
    return code
