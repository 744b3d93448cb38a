"""Every subscriber fuzzed with malformed messages: no crash, and still working after.

Messages are well-typed (DDS delivers nothing else) but their values are anything: wrong image
sizes, steps, encodings and data lengths, NaN, negative and enormous durations, mismatched array
lengths, stamps and frame indices in any order, sums no source gives, flipped bytes. Each
subscription's callback is called directly, as the executor calls it, so thousands of messages
take seconds; an exception out of a callback is what kills a node (exit 1), so none may escape.

- the hypothesis tests shrink a failure to its simplest message;
- test_every_node_survives_hostile_messages drives every node with FUZZ_MESSAGES seeded hostile
  messages per input (fuzz_messages: structured random, hostile continuous runs, byte flips;
  FUZZ_MESSAGES_SLOW under make test-all; the fusion node also gets hostile runs of both
  streams of the same frames), then good data, and checks that a valid estimate comes within
  one window of it, and that the estimators called the hostile windows that reached them MISFIT.
"""
import math
import time

import pytest

pytest.importorskip("rclpy")
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

import fuzz_messages  # noqa: E402
from pipeline_tools import make_node  # noqa: E402
from rostools import ros_context  # noqa: E402
import samples  # noqa: E402
from samples import sample_messages  # noqa: E402
from tti_estimator.aoa_rings import AoaRingsNode  # noqa: E402
from tti_estimator.curve_fit import CurveFitNode  # noqa: E402
from tti_estimator.fusion import FusionNode  # noqa: E402
from tti_estimator.param_match import ParamMatchNode  # noqa: E402
from tti_estimator.tracker import TrackerNode  # noqa: E402
from tti_msgs.msg import RingSums, TtiEstimate, UvFrame  # noqa: E402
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
        node = make_node(CurveFitNode, ctx, method="profile", window_length=20, publish_every_frames=10)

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


FUZZ_MESSAGES = 10_000
FUZZ_MESSAGES_SLOW = 100_000

#: node -> (class, parameters, the inputs fuzzed: topic -> message kind of fuzz_messages.hostile)
#: The estimators on the executor's thread (the preset methods): the harness calls the callbacks
#: itself and takes what they publish at once, where a worker's estimates would come back through
#: the executor; the checks every input passes are the same for every method.
NODES = {
    "aoa_rings": (AoaRingsNode, {}, {"/uv/frame": "frame"}),
    "param_match": (ParamMatchNode, {"method": "poisson"}, {"/uv/rings": "rings"}),
    "curve_fit": (CurveFitNode, {"method": "profile"}, {"/uv/window": "window"}),
    "curve_fit_hybrid": (CurveFitNode, {"method": "hybrid"}, {"/uv/window": "window", "/uv/rings": "rings"}),
    "fusion": (FusionNode, {"method": "joint/poisson"}, {"/uv/rings": "rings", "/uv/window": "window"}),
    "tracker": (TrackerNode, {}, {"/tti/fusion/estimate": "estimate", "/tti/fusion/confidence": "confidence",
                                  "/uv/window": "window"}),
}


def callbacks(node) -> dict:
    """topic -> the callback the executor calls with each message of that subscription."""
    return {sub.topic_name: sub.callback for sub in node.subscriptions}


def capture(node) -> list:
    """Every message the node publishes from now on (its publishers' publish replaced)."""
    published = []
    for pub in node.publishers:
        if pub.topic_name != "/diagnostics":
            pub.publish = lambda msg, topic=pub.topic_name: published.append((topic, msg))
    return published


def feed(node, inputs: dict, count: int, seed: int) -> tuple[int, list[str]]:
    """count hostile messages into each input, interleaved; (messages fed, exceptions raised)."""
    take = callbacks(node)
    streams = [(take[topic], fuzz_messages.hostile(kind, count, seed + i)) for i, (topic, kind) in
               enumerate(sorted(inputs.items()))]
    fed, errors = 0, []
    for k in range(count):
        for callback, msgs in streams:
            fed += 1
            try:
                callback(msgs[k])
            except Exception as err:  # noqa: BLE001 - what would have ended the node
                errors.append(f"{type(err).__name__}: {err}"[:200])
    return fed, errors


#: Statuses the thesis Newton-Raphson ends with on good data it does not converge on
FIT_OUTCOMES = {TtiEstimate.STATUS_DIVERGED, TtiEstimate.STATUS_SINGULAR, TtiEstimate.STATUS_MAX_ITERATIONS}


def good_data(name: str):
    """(topic, message) of good data for the node, and the stamp (ns) of its first full window."""
    if name == "aoa_rings":
        return [("/uv/frame", fuzz_messages.good_frame(k)) for k in range(40)], None
    if name == "param_match":
        msgs, _ = samples.bins_msgs()
        return [("/uv/rings", m) for m in msgs], samples.T0_NS + 20 * 10**8
    if name == "curve_fit":
        msgs, _ = samples.window_msgs()
        return [("/uv/window", m) for m in msgs], samples.T0_NS + 200 * 10**7
    msgs, _, _ = samples.both_streams()
    if name in ("fusion", "curve_fit_hybrid"):
        return msgs, samples.T0_NS + 200 * 10**7
    pairs = [m for k in range(40) for m in fuzz_messages.good_pair(k)]
    return [(f"/tti/fusion/{'estimate' if i % 2 == 0 else 'confidence'}", m) for i, m in enumerate(pairs)], None


def first_valid(name: str, published: list) -> int | None:
    """Index among the node's outputs of its first valid estimate (aoa_rings: ring bin)."""
    for i, (topic, msg) in enumerate(published):
        if (topic == "/uv/rings" and msg.status == RingSums.STATUS_OK) or getattr(msg, "valid", False):
            return i
    return None


def fuzz_node(name: str, count: int, seed: int = 25) -> dict:
    """The fuzz run of one node: messages fed, exceptions, seconds, and its outputs on good data."""
    cls, params, inputs = NODES[name]
    with ros_context() as ctx:
        node = make_node(cls, ctx, **params)
        try:
            start = time.perf_counter()
            fed, errors = feed(node, inputs, count, seed)
            if name == "fusion":  # and both streams of the same frames, for its joint estimator
                take = callbacks(node)
                for topic, msg in fuzz_messages.hostile_joint(count // 500, seed):
                    try:
                        take[topic](msg)
                    except Exception as err:  # noqa: BLE001 - what would have ended the node
                        errors.append(f"{type(err).__name__}: {err}"[:200])
            seconds = time.perf_counter() - start
            published = capture(node)
            take = callbacks(node)
            good, window_end_ns = good_data(name)
            for topic, msg in good:
                take[topic](msg)
            diag = dict(node.diag.counters)
        finally:
            node.destroy_node()
    return {"fed": fed, "errors": errors, "seconds": seconds, "published": published, "diag": diag,
            "window_end_ns": window_end_ns}


@pytest.mark.parametrize("count", [FUZZ_MESSAGES, pytest.param(FUZZ_MESSAGES_SLOW, marks=pytest.mark.slow)])
@pytest.mark.parametrize("name", list(NODES))
def test_every_node_survives_hostile_messages(name, count):
    run = fuzz_node(name, count)
    assert run["fed"] == count * len(NODES[name][2])
    assert not run["errors"], f"{len(run['errors'])} of {run['fed']} messages raised, e.g. {run['errors'][:3]}"
    published = run["published"]
    first = first_valid(name, published)
    assert first is not None, f"no valid output after good data: {[m for _, m in published][:3]}"
    if run["window_end_ns"] is not None:  # the first full window of good data is estimated: valid, or
        # for the hybrid (the thesis Newton-Raphson, which converges on a share of windows: table 4.1)
        # the fit's own outcome, not a data problem
        at_end = [msg for topic, msg in published if topic.endswith("/estimate")
                  and msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec == run["window_end_ns"]]
        assert at_end, "no estimate of the first full window of good data"
        outcomes = FIT_OUTCOMES if name == "curve_fit_hybrid" else set()
        assert at_end[0].valid or at_end[0].status in outcomes, (at_end[0].status, at_end[0].message)
    else:  # aoa_rings: a bin of the first 20 frames; tracker: a track from the first estimates
        assert first < 20
    problems = sum(v for k, v in run["diag"].items() if k not in ("frames", "estimates", "published"))
    assert problems > 0, "hostile messages went uncounted on /diagnostics"
    if name in ("param_match", "curve_fit", "fusion"):  # hostile windows reached the estimator: not valid
        assert run["diag"].get("status_misfit", 0) > 0, run["diag"]


@pytest.mark.parametrize("name", ["param_match", "fusion"])
def test_sums_of_rings_the_model_is_not_built_for_are_refused(name):
    """Ring bins of radii (3, 14, 45) deg (an aoa_rings started with other radii): param_match's
    canonical set and the fusion node's joint model hold the (2.5, 14, 45) deg rings, so every bin
    is refused and counted, and no estimate is made from templates of other rings."""
    cls, params, _ = NODES[name]
    msgs, _ = samples.bins_msgs()
    for msg in msgs:
        msg.ring_outer_radius_deg = [3.0, 14.0, 45.0]
        msg.ring_inner_radius_deg = [0.0, 3.0, 14.0]
    with ros_context() as ctx:
        node = make_node(cls, ctx, **params)
        published = capture(node)
        take = callbacks(node)
        for msg in msgs:
            take["/uv/rings"](msg)
        diag = dict(node.diag.counters)
        node.destroy_node()
    assert not published and diag["bad_message_geometry"] == len(msgs)
