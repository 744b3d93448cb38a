"""QoS profiles of the project's topics (chosen in main(), logged by the node; STYLE.md).

Frames, sums and estimates are RELIABLE by default: a lost frame or bin breaks an
estimator's window (it resets), so on one host, where Fast DDS uses shared memory and keeps
up with 100 Hz frames, reliability costs nothing. Depths give a second or more of slack; frames
get three seconds, because a consumer stalled for over a second by a loaded machine lost a burst
of frames at one second (the 20 s soak, 30 to 51 of 2000 frames, twice). The truth, at the
frame rate, gets the same: with one second, the real-time demo's monitor lost 5 of its 871
truth messages on a loaded machine (a campaign on both cores).
`best_effort` is offered for frames on links where timeliness matters more than
completeness (sensor-data QoS).
"""
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

RELIABILITY = {"reliable": ReliabilityPolicy.RELIABLE, "best_effort": ReliabilityPolicy.BEST_EFFORT}

#: Default history depth per topic family: frames and truth 3 s at 100 Hz, the others a second or more.
DEPTH = {"frames": 300, "sums": 200, "estimates": 50, "truth": 300}


def profile(family: str, reliability: str = "reliable", depth: int | None = None) -> QoSProfile:
    """QoS for a topic family ('frames', 'sums', 'estimates', 'truth')."""
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth or DEPTH[family],
                      reliability=RELIABILITY[reliability], durability=DurabilityPolicy.VOLATILE)


def describe(qos: QoSProfile) -> str:
    """One-line description for the node's start-up log."""
    return f"{qos.reliability.name.lower()}, keep_last {qos.depth}, {qos.durability.name.lower()}"
