"""The installed nodes, each its own process, over real topics: the messages that killed them
(issue 25: integration_time_s = 1e300, an image of 65536 rows, a TTI of 1e300 s) and a few
hundred hostile messages per input, then good data. Every node is still running, counted the bad
messages on /diagnostics, publishes valid estimates from the good data, and exits 0 on SIGINT.
(test_fuzz_subscribers drives the callbacks with thousands; this checks the processes.)"""
import signal

import pytest

pytest.importorskip("rclpy")
import rclpy  # noqa: E402
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402

import fuzz_messages  # noqa: E402
from rostools import ros_context, spawn, spin_until, stop  # noqa: E402
from samples import T0_NS, both_streams  # noqa: E402
from tti_msgs.msg import RingSums, TtiConfidence, TtiEstimate, UvFrame  # noqa: E402
from tti_ros.conversions import stamp_to_ns  # noqa: E402

pytestmark = pytest.mark.ros
HOSTILE_PER_INPUT = 300
#: node -> its --ros-args: aoa_rings publishes its sums on topics of its own, so that its output
#: does not mix with the good sums this test sends the estimators.
NODES = {
    "aoa_rings": ["-r", "/uv/window:=/aoa_rings_out/window", "-r", "/uv/rings:=/aoa_rings_out/rings"],
    "param_match": [], "curve_fit": [], "fusion": [], "tracker": [],
}
INPUTS = {"/uv/frame": (UvFrame, "frame"), "/uv/rings": (RingSums, "rings"), "/uv/window": (RingSums, "window"),
          "/tti/fusion/estimate": (TtiEstimate, "estimate"), "/tti/fusion/confidence": (TtiConfidence, "confidence")}


def killers() -> list:
    """(topic, message) of the messages issue 25 found fatal."""
    rings, window = fuzz_messages.good_sums(3, 3), fuzz_messages.good_sums(3, 1)
    rings.integration_time_s = window.integration_time_s = 1e300
    frame = fuzz_messages.good_frame(3)
    frame.images[0].height = 65536
    estimate, confidence = fuzz_messages.good_pair(3)
    estimate.tti_s = 1e300
    return [("/uv/rings", rings), ("/uv/window", window), ("/uv/frame", frame),
            ("/tti/fusion/estimate", estimate), ("/tti/fusion/confidence", confidence)]


def test_nodes_survive_hostile_topics_and_estimate_from_good_data():
    procs = {name: spawn("tti_estimator", name, *args) for name, args in NODES.items()}
    with ros_context() as ctx:
        probe = rclpy.create_node("hostile_probe", context=ctx)
        pubs = {topic: probe.create_publisher(cls, topic, 1000) for topic, (cls, _) in INPUTS.items()}
        valid, problems = {}, {}
        for family in ("param_match", "curve_fit", "fusion", "track"):
            probe.create_subscription(
                TtiEstimate, f"/tti/{family}/estimate",
                lambda m, f=family: valid.setdefault(f, []).append(stamp_to_ns(m.header.stamp)) if m.valid else None,
                100)
        rings_out = []
        probe.create_subscription(RingSums, "/aoa_rings_out/rings",
                                  lambda m: rings_out.append(m) if m.status == RingSums.STATUS_OK else None, 100)

        def on_diagnostics(msg):
            for status in msg.status:
                counts = {kv.key: kv.value for kv in status.values}
                problems[status.name.lstrip("/")] = sum(int(v) for k, v in counts.items() if k.startswith("bad_"))
        probe.create_subscription(DiagnosticArray, "/diagnostics", on_diagnostics, 100)
        ready = lambda: all(p.get_subscription_count() for p in pubs.values()) and all(  # noqa: E731
            probe.count_publishers(f"/tti/{f}/estimate") for f in ("param_match", "curve_fit", "fusion", "track"))
        assert spin_until(ready, [probe], timeout_s=120), "the nodes never came up"
        hostile = killers() + [(topic, msg) for topic, (_, kind) in INPUTS.items()
                               for msg in fuzz_messages.hostile(kind, HOSTILE_PER_INPUT, seed=7)]
        good, _, _ = both_streams(n_bins=26)
        good += [("/uv/frame", fuzz_messages.good_frame(k)) for k in range(40)]
        queue = hostile + good
        probe.create_timer(0.002, lambda: pubs[queue[0][0]].publish(queue.pop(0)[1]) if queue else None)
        first_window_ns = T0_NS + 200 * 10**7
        done = lambda: not queue and all(  # noqa: E731
            any(s >= first_window_ns for s in valid.get(f, ())) for f in ("param_match", "curve_fit", "fusion", "track"))
        spin_until(done, [probe], timeout_s=120)
        spin_until(lambda: all(problems.get(n, 0) > 0 for n in NODES), [probe], timeout_s=5)
        probe.destroy_node()
    alive = {name: proc.poll() is None for name, proc in procs.items()}
    codes = {name: stop(proc, signal.SIGINT) for name, proc in procs.items()}
    assert all(alive.values()), {n: codes[n][2][-2000:] for n, up in alive.items() if not up}
    assert {n: c[0] for n, c in codes.items()} == dict.fromkeys(NODES, 0)
    assert all("Traceback" not in err for _, _, err in codes.values())
    for family in ("param_match", "curve_fit", "fusion", "track"):
        assert any(s >= first_window_ns for s in valid.get(family, ())), f"{family}: no valid estimate from good data"
    assert rings_out, "aoa_rings published no ring bin from the good frames"
    assert all(problems.get(n, 0) > 0 for n in NODES), f"bad messages counted on /diagnostics: {problems}"
