"""node_main.run: the spin ends once every finishing node has been finished for the drain."""
import time

import pytest

pytest.importorskip("rclpy")
from rclpy.node import Node  # noqa: E402

from tti_ros.node_main import SHUTDOWN_DRAIN_S, run  # noqa: E402

pytestmark = pytest.mark.ros


class Flickering(Node):
    """finished from 0.2 to 0.5 s after it is made, and again from 0.8 s on (the demo's monitor
    is like this: caught up with the truth, then behind again when more arrives)."""

    def __init__(self):
        super().__init__("flickering")
        self.t0 = time.monotonic()

    @property
    def finished(self) -> bool:
        elapsed = time.monotonic() - self.t0
        return 0.2 <= elapsed < 0.5 or elapsed >= 0.8


def test_a_node_unfinished_again_restarts_the_drain():
    made = []
    assert run(lambda: made.append(Flickering()) or made, drain_s=0.5) == 0
    elapsed = time.monotonic() - made[0].t0
    # the first spell (0.3 s) is shorter than the drain: the spin ends 0.5 s into the second
    assert elapsed >= 0.8 + 0.5 + SHUTDOWN_DRAIN_S - 0.05
