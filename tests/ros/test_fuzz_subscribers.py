"""Every subscriber fuzzed with malformed messages (hypothesis): no crash, and still working after.

Messages are well-typed (DDS delivers nothing else) but their values are anything: wrong image
sizes, steps, encodings and data lengths, NaN and negative durations, mismatched array lengths,
stamps and frame indices in any order. Each callback is called directly, so hundreds of
examples take seconds; a good message afterwards must still be processed normally.
"""
import math

import pytest

pytest.importorskip("rclpy")
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from pipeline_tools import make_node  # noqa: E402
from rostools import ros_context  # noqa: E402
from samples import sample_messages  # noqa: E402
from tti_estimator.aoa_rings import AoaRingsNode  # noqa: E402
from tti_estimator.curve_fit import CurveFitNode  # noqa: E402
from tti_msgs.msg import RingSums, UvFrame  # noqa: E402
from tti_ros.conversions import ns_to_stamp  # noqa: E402

pytestmark = pytest.mark.ros
FUZZ = settings(max_examples=150, deadline=None, derandomize=True,
                suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])

floats = st.one_of(st.floats(allow_nan=True, allow_infinity=True, width=64), st.sampled_from([0.0, -1.0, 0.01, 0.1]))
stamps = st.integers(min_value=0, max_value=2**40)
indices = st.integers(min_value=0, max_value=2**40)


@st.composite
def uv_frames(draw):
    msg = UvFrame(frame_index=draw(indices), integration_time_s=draw(floats),
                  bit_depth=draw(st.integers(0, 255)), saturated_pixels=draw(st.integers(0, 2**32 - 1)))
    msg.header.stamp = ns_to_stamp(draw(stamps))
    n = draw(st.sampled_from([0, 1, 7, 8, 9, 16]))
    for img in msg.images:
        img.height = draw(st.sampled_from([n, n + 1, 0]))
        img.width = draw(st.sampled_from([n, n - 1 if n else 0]))
        img.encoding = draw(st.sampled_from(["mono16", "mono8", "rgb8", ""]))
        img.step = draw(st.sampled_from([2 * n, n, 0, 3]))
        img.is_bigendian = draw(st.integers(0, 1))
        img.data = bytes(draw(st.sampled_from([2 * n * n, 0, 5, 2 * n * n + 2])))
    return msg


@st.composite
def ring_sums(draw, n_rings):
    n = draw(st.sampled_from([n_rings, 0, n_rings + 1]))
    msg = RingSums(first_frame_index=draw(indices), last_frame_index=draw(indices),
                   frames_binned=draw(st.integers(0, 20)), integration_time_s=draw(floats),
                   aoa_azimuth_rad=draw(floats), aoa_elevation_rad=draw(floats),
                   ring_inner_radius_deg=[draw(floats) for _ in range(draw(st.sampled_from([n, 1])))],
                   ring_outer_radius_deg=[draw(floats) for _ in range(n)],
                   sums=[draw(st.integers(0, 2**63 - 1)) for _ in range(n)],
                   pixels=[draw(st.integers(0, 2**32 - 1)) for _ in range(draw(st.sampled_from([n, 0])))],
                   saturated=draw(st.booleans()), status=draw(st.integers(0, 255)))
    msg.header.stamp = ns_to_stamp(draw(stamps))
    return msg


def window_msgs(count, start_index=0):
    """A continuous run of plausible /uv/window messages (rising counts)."""
    out = []
    for k in range(count):
        i = start_index + k
        m = RingSums(first_frame_index=i, last_frame_index=i, frames_binned=1, integration_time_s=0.01,
                     ring_inner_radius_deg=[0.0], ring_outer_radius_deg=[10.0], sums=[200 + 3 * k], pixels=[300])
        m.header.stamp = ns_to_stamp(10**9 + (i + 1) * 10**7)
        out.append(m)
    return out


def test_aoa_rings_survives_any_frame():
    with ros_context() as ctx:
        node = make_node(AoaRingsNode, ctx)

        @FUZZ
        @given(uv_frames())
        def feed(msg):
            node._on_frame(msg)

        feed()
        before = node.diag.counters["frames"]
        node._on_frame(sample_messages(stamp_ns=2**41, n_pixels=8)[0])  # later stamp, sane frame
        assert node.diag.counters["frames"] == before + 1 or node.diag.counters["no_source"] > 0
        node.destroy_node()


def test_curve_fit_survives_any_sums_and_still_estimates():
    with ros_context() as ctx:
        node = make_node(CurveFitNode, ctx, window_length=20, publish_every_frames=10)

        @FUZZ
        @given(ring_sums(1))
        def feed(msg):
            node._on_sums(msg)

        feed()
        before = node.diag.counters["estimates"]
        for msg in window_msgs(40, start_index=2 * 10**5):  # stamps after any fuzzed one
            node._on_sums(msg)
        assert node.diag.counters["estimates"] >= before + 2
        assert math.isfinite(float(node.diag.values["last_tti_s"]))
        node.destroy_node()
