"""Every tti_msgs type round-trips through rclpy serialization and through real topics."""
import math

import numpy as np
import pytest

pytest.importorskip("rclpy")
from rclpy.serialization import deserialize_message, serialize_message  # noqa: E402

from rostools import ros_context, spin_until  # noqa: E402
from tti_core.estimate import ConfidenceKind, Status  # noqa: E402
from tti_msgs.msg import EngagementTruth, RingSums, TtiConfidence, TtiEstimate, UvFrame  # noqa: E402
from tti_ros.conversions import frame_to_msg, msg_to_frame, ns_to_stamp  # noqa: E402

pytestmark = pytest.mark.ros


def sample_messages():
    """One populated message of each type (every field away from its default)."""
    counts = np.arange(6 * 8 * 8, dtype=np.uint16).reshape(6, 8, 8)
    frame = frame_to_msg(counts, stamp_ns=12_345_678_901, frame_index=42, integration_time_s=0.01,
                         bit_depth=16, saturated_pixels=3)
    rings = RingSums(first_frame_index=10, last_frame_index=19, frames_binned=10, integration_time_s=0.1,
                     aoa_azimuth_rad=0.25, aoa_elevation_rad=-0.5, ring_inner_radius_deg=[0.0, 2.5, 14.0],
                     ring_outer_radius_deg=[2.5, 14.0, 45.0], sums=[1000, 200, 30], pixels=[40, 1200, 9000],
                     saturated=True, status=RingSums.STATUS_INCOMPLETE)
    est = TtiEstimate(method="param_match/poisson", valid=True, status=TtiEstimate.STATUS_AT_BOUND, message="edge",
                      tti_s=4.0, range_m=2000.0, closing_velocity_mps=500.0, intensity_mw_sr=50.0,
                      atmosphere_index=5, iterations=7, compute_time_s=0.001, window_start=ns_to_stamp(10**9),
                      frames_used=20)
    conf = TtiConfidence(method="curve_fit/profile", standard_error_s=0.3, interval_lower_s=3.5,
                         interval_upper_s=math.inf, interval_level=0.9, confidence=0.8,
                         confidence_kind=TtiConfidence.CONFIDENCE_POSTERIOR_20PCT, fit_cost=12.5)
    truth = EngagementTruth(frame_index=5, tti_s=9.0, range_m=4500.0, closing_velocity_mps=500.0,
                            intensity_mw_sr=50.0, aoa_azimuth_rad=0.1, aoa_elevation_rad=0.2,
                            atmosphere_index=5, ozone_ppb=40.0, visibility_km=23.0, arena="rural",
                            altitude_m=1500.0)
    for m in (rings, est, conf, truth):
        m.header.stamp = ns_to_stamp(12_345_678_901)
        m.header.frame_id = "uv_array"
    return [frame, rings, est, conf, truth]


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
