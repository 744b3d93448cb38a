"""A watch on a subscription that a live publisher feeds: silence means a deaf link, and the node
asks to be rebuilt on a new DDS participant.

Why: with ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST, rmw_fastrtps always gives a participant Fast
DDS's shared-memory transport (beside UDPv4 on the loopback; FASTDDS_BUILTIN_TRANSPORTS is then
ignored). When a reading process stalls for a second or more, the writer's port watchdog marks
the reader's shared-memory port as broken and rebuilds it; now and then the reader is left
waiting on the old port and receives nothing ever again, its publisher still matched (Fast DDS
issues #5053 and #6484). Seen with aoa_rings stopped for 3 s at a time beside a 100 Hz imager
(about one stall in 100: after the 13th stall of one run, none in some 120 of five more, after
the 48th of a 60-stall run), and as a CI flake of tests/ros/test_stall.py ("windows ended at
frame 249": nothing came in the 80 s after the stall). A new subscription would share the
participant's port; a new participant opens a new one, which the writer matches like any new
reader's. Measured in that 60-stall run, with the watch: tripped after 2.0 s of running time,
the node rebuilt in 0.33 s and took frames again, the 734 frames lost counted as missed.

The watch counts ticks of running time (a timer), not wall time: a stalled process sees no ticks,
so a stall alone does not trip it; a link that stays silent for silence_s of the node's own
running time, while a publisher of the topic exists, does. It trips once per silence: after a
rebuild it waits for a message again.
"""
from __future__ import annotations

from rclpy.node import Node

from tti_ros.diagnostics import ERROR, Diagnostics

TICK_S = 0.5


class LinkWatch:
    """Trips (node.relink = True; `link_silent` counted on /diagnostics, one log line) when topic
    has a publisher and no message arrived for silence_s seconds of the node's running time; call
    arrived() from the subscription. tti_ros.node_main.run then rebuilds the node."""

    def __init__(self, node: Node, diag: Diagnostics, topic: str, silence_s: float):
        self._node = node
        self._diag = diag
        self._topic = topic
        self._ticks_needed = max(1, round(silence_s / TICK_S))
        self._silent_ticks = 0
        self._heard = False  # a message since the start (or the last rebuild): the link worked once
        self._arrived = False
        node.relink = False
        node.create_timer(TICK_S, self._tick)

    def arrived(self) -> None:
        self._arrived = self._heard = True

    def _tick(self) -> None:
        if self._arrived or not self._heard or self._node.count_publishers(self._topic) == 0:
            self._silent_ticks = 0
            self._arrived = False
            return
        self._silent_ticks += 1
        if self._silent_ticks >= self._ticks_needed and not self._node.relink:
            self._diag.problem("link_silent", f"{self._node.resolve_topic_name(self._topic)}: nothing for "
                               f"{self._silent_ticks * TICK_S:.1f} s of running time while its publisher is there: "
                               "rebuilding this node on a new DDS participant (a stalled reader can be left deaf "
                               "by Fast DDS's shared-memory transport)", level=ERROR)
            self._node.relink = True
