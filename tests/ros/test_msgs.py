"""Every tti_msgs type round-trips through rclpy serialization and through real topics."""
import numpy as np
import pytest

pytest.importorskip("rclpy")
from rclpy.serialization import deserialize_message, serialize_message  # noqa: E402

from rostools import ros_context, spin_until  # noqa: E402
from samples import sample_messages  # noqa: E402
from tti_core.estimate import ConfidenceKind, Status  # noqa: E402
from tti_msgs.msg import TtiConfidence, TtiEstimate, UvFrame  # noqa: E402
from tti_ros.conversions import frame_to_msg, msg_to_frame  # noqa: E402

pytestmark = pytest.mark.ros


@pytest.mark.parametrize("msg", sample_messages(), ids=lambda m: type(m).__name__)
def test_serialization_round_trip(msg):
    back = deserialize_message(serialize_message(msg), type(msg))
    assert back == msg


def test_frame_conversion_round_trip():
    counts = np.random.default_rng(1).integers(0, 65535, size=(6, 16, 16), dtype=np.uint16)
    msg = frame_to_msg(counts, 5, 1, 0.01, 16, 0)
    assert np.array_equal(msg_to_frame(deserialize_message(serialize_message(msg), UvFrame)), counts)


def test_status_constants_mirror_tti_core():
    for status in Status:
        assert getattr(TtiEstimate, f"STATUS_{status.name}") == status.value
    for kind in ConfidenceKind:
        assert getattr(TtiConfidence, f"CONFIDENCE_{kind.name}") == kind.value


def test_every_type_through_a_real_publisher_and_subscriber():
    with ros_context() as ctx:
        import rclpy
        node = rclpy.create_node("roundtrip", context=ctx)
        received = {}
        for msg in sample_messages():
            topic = "/test/" + type(msg).__name__.lower()
            node.create_subscription(type(msg), topic, lambda m, t=topic: received.setdefault(t, m), 10)
            pub = node.create_publisher(type(msg), topic, 10)
            node.create_timer(0.05, lambda p=pub, m=msg: p.publish(m))
        expected = {"/test/" + type(m).__name__.lower(): m for m in sample_messages()}
        assert spin_until(lambda: len(received) == len(expected), [node])
        for topic, msg in expected.items():
            assert received[topic] == msg, topic
        node.destroy_node()
