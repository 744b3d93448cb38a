"""The tracker node pairs each input estimate with its confidence whichever arrives first (issue
25, item 7: a confidence taken before its estimate was dropped, silently), and counts on
/diagnostics a half whose other half never came."""
import numpy as np
import pytest

pytest.importorskip("rclpy")

import fuzz_messages  # noqa: E402
from pipeline_tools import make_node  # noqa: E402
from rostools import ros_context  # noqa: E402
from tti_estimator.tracker import TrackerNode  # noqa: E402
from tti_ros.conversions import stamp_to_ns  # noqa: E402
from tti_ros.pairing import EstimatePairs  # noqa: E402

pytestmark = pytest.mark.ros


def test_pairs_whichever_half_comes_first_and_counts_the_lost():
    pairs = EstimatePairs(keep=3)
    e, c = fuzz_messages.good_pair(0)
    assert pairs.add(1, c) is None and pairs.add(1, e) == (e, c)
    assert pairs.add(2, e) is None and pairs.add(2, c) == (e, c)
    for stamp in range(10, 14):  # four estimates whose confidences never come: one is given up
        assert pairs.add(stamp, e) is None
    assert pairs.unpaired == 1
    assert pairs.add(13, c) == (e, c)


def test_every_input_is_tracked_in_any_arrival_order():
    order = np.random.default_rng(3).random(60) < 0.5  # True: the confidence is taken first
    with ros_context() as ctx:
        node = make_node(TrackerNode, ctx)
        published = []
        node.est_pub.publish = lambda msg: published.append(stamp_to_ns(msg.header.stamp))
        take = {sub.topic_name: sub.callback for sub in node.subscriptions}
        for k, confidence_first in enumerate(order):
            e, c = fuzz_messages.good_pair(k)
            for topic, msg in ((("/tti/fusion/confidence", c), ("/tti/fusion/estimate", e)) if confidence_first
                               else (("/tti/fusion/estimate", e), ("/tti/fusion/confidence", c))):
                take[topic](msg)
        e, _ = fuzz_messages.good_pair(1000)
        take["/tti/fusion/estimate"](e)  # its confidence never comes
        for k in range(1001, 1101):
            take["/tti/fusion/estimate"](fuzz_messages.good_pair(k)[0])
        unpaired = node.diag.values["unpaired_inputs"]
        node.destroy_node()
    assert published == [stamp_to_ns(fuzz_messages.good_pair(k)[0].header.stamp) for k in range(60)]
    assert unpaired == "1"
