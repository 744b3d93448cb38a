"""Replay the reference bags (bags/) through the nodes and compare every estimate with the one
recorded: a change in any estimator's output fails here (the last test shows it does).

full_image replays frames -> aoa_rings -> every estimator; ring_level replays ring and window
sums -> every estimator. Every estimate and every discrete field must be there as recorded, and
every number must agree to the estimate's own precision (tti_bringup/regression.py says which
tolerance and why: 2 % of the estimate's standard error for the TTI-scale fields), on any CPU,
BLAS kernel and numpy. Regenerate after an intended change: `ros2 run tti_bringup reference_bags`.
"""
import math
from dataclasses import replace
from pathlib import Path

import pytest

pytest.importorskip("rclpy")
import rclpy  # noqa: E402

from pipeline_tools import close, make_node  # noqa: E402
from rostools import ros_context, spin_until  # noqa: E402
from tti_bringup.pipeline import ESTIMATORS, REAL_TIME_ESTIMATORS, every_window  # noqa: E402
from tti_bringup.play import Player  # noqa: E402
from tti_bringup.reference_bags import recorded  # noqa: E402
from tti_bringup.regression import SIGMA_FRACTION, differences  # noqa: E402
from tti_estimator.aoa_rings import AoaRingsNode  # noqa: E402
from tti_estimator.curve_fit import CurveFitNode  # noqa: E402
from tti_estimator.fusion import FusionNode  # noqa: E402
from tti_estimator.tracker import TrackerNode  # noqa: E402
from tti_estimator.param_match import ParamMatchNode  # noqa: E402
from tti_msgs.msg import TtiConfidence, TtiEstimate  # noqa: E402
from tti_ros.conversions import stamp_to_ns  # noqa: E402
from tti_ros.topics import estimator_topics, resolve  # noqa: E402

pytestmark = pytest.mark.ros
BAGS = Path(__file__).resolve().parents[2] / "bags"


def estimator_nodes(ctx, families):
    """The estimators of the reference pipeline (the runner's table: names, methods, remaps)."""
    classes = {"param_match": ParamMatchNode, "curve_fit": CurveFitNode, "fusion": FusionNode, "tracker": TrackerNode}
    specs = [every_window(ESTIMATORS[family]) for family in families]  # a replay: every window
    return [classes[spec.executable](context=ctx, cli_args=spec.ros_args()) for spec in specs]


def estimate_topics_of(families) -> list[str]:
    """The absolute estimate and confidence topics of the families."""
    return [resolve(t) for t in estimator_topics(families)]


def recorded_of(bag, families) -> dict:
    """The recorded estimates of bag on the families' topics."""
    mine = set(estimate_topics_of(families))
    return {key: m for key, m in recorded(bag).items() if key[0] in mine}


def replay(bag, topics, with_rings_node, families=REAL_TIME_ESTIMATORS):
    """Play topics of bag through the families' nodes; return (topic, stamp) -> message of each
    of their estimates."""
    got = {}
    expected = len(recorded_of(bag, families))
    estimate_topics = estimate_topics_of(families)
    with ros_context() as ctx:
        probe = rclpy.create_node("collector", context=ctx)
        for topic in estimate_topics:
            cls = TtiEstimate if topic.endswith("/estimate") else TtiConfidence
            probe.create_subscription(cls, topic, lambda m, t=topic: got.__setitem__((t, stamp_to_ns(m.header.stamp)), m),
                                      1000)
        nodes = [probe] + estimator_nodes(ctx, families) + ([make_node(AoaRingsNode, ctx)] if with_rings_node else [])
        assert spin_until(lambda: all(probe.count_publishers(t) for t in estimate_topics), nodes)
        player = make_node(Player, ctx, bag=str(bag), topics=topics, fast=True, start_delay_s=0.5)
        nodes.append(player)
        assert spin_until(lambda: player.finished, nodes, timeout_s=300)
        # the continuous estimators finish in their worker processes, every window in order
        spin_until(lambda: len(got) >= expected and not any(getattr(n, "busy", False) for n in nodes), nodes,
                   timeout_s=300)
        close(nodes)
    return got


CASES = {"full_image": (["/uv/frame"], True), "ring_level": (["/uv/rings", "/uv/window"], False)}


@pytest.mark.parametrize("name", list(CASES))
def test_replay_reproduces_every_recorded_estimate(name):
    bag = BAGS / name
    topics, with_rings = CASES[name]
    want = recorded(bag)
    assert len(want) >= 20, "the reference bag holds too few estimates to mean anything"
    diffs = differences(want, replay(bag, topics, with_rings))
    assert not diffs, f"{len(diffs)} differences, e.g.:\n" + "\n".join(diffs[:10])


def test_a_perturbed_estimator_fails_the_regression(monkeypatch):
    """A bias of a tenth of each estimate's own standard error (5 x the tolerance) is caught in
    the perturbed estimator (param_match/poisson, on the executor's thread: a worker process's
    estimator cannot be patched from here), in every valid estimate with a finite error and in
    no other field. Only its node replays (the bag's other estimators do not read its topics;
    that they reproduce unperturbed is the test above's): 1.5 s, against 68 s for the whole pipeline."""
    from tti_core.estimators.param_match.dispatch import MATCHERS
    original = MATCHERS["param_match/poisson"]

    def biased(*args, **kwargs):
        fit = original(*args, **kwargs)
        return replace(fit, tti_s=fit.tti_s + (0.1 * fit.standard_error_s if math.isfinite(fit.standard_error_s) else 0.0))

    monkeypatch.setitem(MATCHERS, "param_match/poisson", biased)
    bag = BAGS / "ring_level"
    family = "param_match_presets"
    want = recorded_of(bag, [family])
    diffs = differences(want, replay(bag, *CASES["ring_level"], families=[family]))
    topic = f"/tti/{family}/estimate"
    shifted = [k for k, m in want.items() if k[0] == topic and m.valid
               and math.isfinite(want[(f"/tti/{family}/confidence", k[1])].standard_error_s)]
    assert len(shifted) >= 20
    assert len(diffs) == len(shifted) and all(d.startswith(topic) and "tti_s" in d for d in diffs)


def _message(cls, **fields):
    msg = cls()
    for name, value in fields.items():
        setattr(msg, name, value)
    return msg


@pytest.mark.parametrize("se_s, change", [(700.0, 0.01), (0.05, 0.01)])
def test_a_wobble_within_the_precision_passes(se_s, change):
    """A 1 % wobble of the standard error (700 s on a flat window, or 50 ms) and a shift of 1 %
    of sigma pass; discrete fields must still agree exactly."""
    key_e, key_c = ("/tti/f/estimate", 1), ("/tti/f/confidence", 1)
    want = {key_e: _message(TtiEstimate, tti_s=5.0, range_m=2500.0, iterations=58),
            key_c: _message(TtiConfidence, standard_error_s=se_s, interval_lower_s=5.0 - 1.6 * se_s)}
    got = {key_e: _message(TtiEstimate, tti_s=5.0 + change * se_s, range_m=2500.0 * (1 + change * se_s / 5.0),
                           iterations=60),
           key_c: _message(TtiConfidence, standard_error_s=se_s * (1 + change),
                           interval_lower_s=5.0 - 1.6 * se_s * (1 + change))}
    assert differences(want, got) == []
    got[key_e].status = 8
    assert differences(want, got) == ["/tti/f/estimate @1: status 0 -> 8"]


@pytest.mark.parametrize("field, factor", [("tti_s", 0.1), ("standard_error_s", 0.1)])
def test_a_change_a_user_cares_about_fails(field, factor):
    """A tenth of sigma in the estimate, or a 10 % wider interval, is beyond the tolerance."""
    se_s = 0.4
    want = {("/tti/f/estimate", 1): _message(TtiEstimate, tti_s=5.0),
            ("/tti/f/confidence", 1): _message(TtiConfidence, standard_error_s=se_s)}
    got = {k: _message(type(m), **{n: getattr(m, n) for n in m.get_fields_and_field_types()}) for k, m in want.items()}
    topic = "/tti/f/estimate" if field == "tti_s" else "/tti/f/confidence"
    setattr(got[(topic, 1)], field, getattr(want[(topic, 1)], field) + factor * se_s)
    assert len(differences(want, got)) == 1 and factor > 2 * SIGMA_FRACTION


def test_the_continuous_estimators_are_held_to_their_quadrature_precision():
    """joint/continuous: a 19 % standard-error move and a 0.6 sigma interval end (what Ubuntu
    24.04's numpy made of the reference bags) pass; a status change or a 2 sigma bias fails."""
    key_e, key_c = ("/tti/fusion/estimate", 1), ("/tti/fusion/confidence", 1)
    want = {key_e: _message(TtiEstimate, method="joint/continuous", valid=True, tti_s=3.16, message="O3 36.5 ppb", iterations=4),
            key_c: _message(TtiConfidence, standard_error_s=0.0085, interval_upper_s=3.1753, confidence=0.70)}
    got = {key_e: _message(TtiEstimate, method="joint/continuous", valid=True, tti_s=3.16, message="O3 36.6 ppb", iterations=9),
           key_c: _message(TtiConfidence, standard_error_s=0.0101, interval_upper_s=3.1807, confidence=0.63)}
    got[key_e].range_m, want[key_e].range_m = 1261.6, 1335.8  # another arena peak's best point
    assert differences(want, got) == []
    got[key_e].tti_s = 3.16 + 2 * 0.0085
    got[key_e].status = 11
    assert differences(want, got) == ["/tti/fusion/estimate @1: status 0 -> 11", "/tti/fusion/estimate @1: tti_s 3.16 -> 3.177"]


def test_the_tracker_is_held_to_its_continuous_inputs_precision():
    """The tracker fuses joint/continuous estimates: a TTI 3 % of its sigma apart (measured
    between the reference bag and a CI replay) passes; its message (the windows fused) and a 2 sigma bias do not."""
    key_e, key_c = ("/tti/track/estimate", 1), ("/tti/track/confidence", 1)
    want = {key_e: _message(TtiEstimate, method="tracker", valid=True, tti_s=5.0936, message="3 disjoint windows fused",
                            iterations=3),
            key_c: _message(TtiConfidence, standard_error_s=0.70, interval_upper_s=6.2405)}
    got = {key_e: _message(TtiEstimate, method="tracker", valid=True, tti_s=5.0725, message="3 disjoint windows fused",
                           iterations=3),
           key_c: _message(TtiConfidence, standard_error_s=0.70, interval_upper_s=6.2012)}
    assert differences(want, got) == []
    got[key_e].tti_s = 6.4936  # 2 sigma later
    got[key_e].message = "4 disjoint windows fused"
    assert differences(want, got) == ["/tti/track/estimate @1: message '3 disjoint windows fused' -> "
                                      "'4 disjoint windows fused'", "/tti/track/estimate @1: tti_s 5.0936 -> 6.4936"]
