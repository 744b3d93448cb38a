"""reference_bags: (re)generate the regression bags in bags/ and say how the estimates moved.

    ros2 run tti_bringup reference_bags            # regenerate, print the change per estimator
    ros2 run tti_bringup reference_bags --check    # regenerate into a temporary place, change nothing

Two engagements, each holding the estimates the code produced when it was recorded:
- full_image: frames of six 32 x 32 sensors, 3 s, with the ring sums, the truth and every estimate;
- ring_level: the default demo engagement (128 x 128 sensors, 4500 m to 150 m at 500 m/s),
  recorded from the ring sums on (no frames), so it stays small.
tests/ros/test_regression.py replays each through the nodes and compares every estimate, to the
estimate's own precision (tti_bringup/regression.py).
"""
from __future__ import annotations

import math
import shutil
import sys
import tempfile
from collections import defaultdict
from pathlib import Path

from rclpy.serialization import deserialize_message

from tti_bringup.pipeline import REAL_TIME_ESTIMATORS, OneLineParser, check_new_directory, node_specs, refuse, \
    resolve_scenario, run_composed
from tti_bringup.regression import differences
from tti_core.physics.scenario import Scenario
from tti_msgs.msg import TtiConfidence, TtiEstimate
from tti_ros.bagio import read_bag
from tti_ros import topics
from tti_ros.conversions import stamp_to_ns

FAMILIES = list(REAL_TIME_ESTIMATORS)  # every window estimated: a replay gives the same messages
#: What the bags record, named as in the bags: resolved in the default namespace (/uv/rings, ...).
ESTIMATE_TOPICS = [topics.resolve(t) for t in topics.estimator_topics(FAMILIES)]
SUMS_TOPICS = [topics.resolve(t) for t in (topics.RINGS, topics.WINDOW, topics.TRUTH)]
FRAME_TOPIC = topics.resolve(topics.FRAME)

REFERENCES = {
    "full_image": (Scenario(intensity_mw_sr=150.0, velocity_mps=600.0, start_range_m=2100.0, duration_s=2.995,
                            azimuth_deg=25.0, elevation_deg=-15.0, n_pixels=32, seed=21),
                   [FRAME_TOPIC] + SUMS_TOPICS + ESTIMATE_TOPICS),
    "ring_level": (resolve_scenario("", {}), SUMS_TOPICS + ESTIMATE_TOPICS),
}


def record(name: str, out_dir: Path) -> Path:
    """Run the engagement through every node in one process, recording the reference topics."""
    scenario, wanted = REFERENCES[name]
    bag = out_dir / name
    specs = node_specs(scenario, fast=True, record_dir=str(bag), estimators=FAMILIES, processes=False,
                       record_topics=wanted)
    code = run_composed(specs)
    if code:
        raise SystemExit(f"reference_bags: recording {name} failed with exit code {code}")
    return bag


def recorded(bag: Path) -> dict:
    """(topic, stamp [ns]) -> TtiEstimate or TtiConfidence of every estimate topic in a bag."""
    out = {}
    for msg in read_bag(bag, ESTIMATE_TOPICS):
        m = deserialize_message(msg.data, TtiEstimate if msg.topic.endswith("/estimate") else TtiConfidence)
        out[(msg.topic, stamp_to_ns(m.header.stamp))] = m
    return out


def movement(old: Path, new: Path) -> list[str]:
    """How each estimator's estimates moved between two versions of a bag, and how many of its
    messages the regression test would call different (tti_bringup/regression.py)."""
    lines = []
    before, after = recorded(old), recorded(new)
    beyond = defaultdict(int)
    for line in differences(before, after):
        beyond[line.split("/")[2]] += 1
    for family in sorted({t.split("/")[2] for t, _ in set(before) | set(after)}):
        topic = topics.resolve(topics.estimate(family))
        a = {s: m for (t, s), m in before.items() if t == topic}
        b = {s: m for (t, s), m in after.items() if t == topic}
        common = sorted(set(a) & set(b))
        deltas = [b[s].tti_s - a[s].tti_s for s in common if a[s].valid and b[s].valid]
        status = sum(a[s].status != b[s].status for s in common)
        worst = max((abs(d) for d in deltas if math.isfinite(d)), default=0.0)
        lines.append(f"  {family}: {len(a)} -> {len(b)} estimates, {status} status changes, "
                     f"max |dTTI| {worst:.3g} s over {len(deltas)} both-valid, "
                     f"{beyond[family]} fields beyond the regression tolerance")
    return lines


def main(args=None) -> int:
    parser = OneLineParser(prog="reference_bags", description=__doc__.splitlines()[0])
    parser.add_argument("--bags", default="bags", help="directory of the reference bags")
    parser.add_argument("--check", action="store_true", help="only report how regenerating would move them")
    opts = parser.parse_args(sys.argv[1:] if args is None else args)
    target = Path(opts.bags)
    if target.exists() and not target.is_dir():
        raise refuse(f"reference_bags: --bags {opts.bags!r} is not a directory")
    if not target.exists():
        check_new_directory("--bags", opts.bags, "reference_bags")
    with tempfile.TemporaryDirectory() as tmp:
        for name in REFERENCES:
            fresh = record(name, Path(tmp))
            old = target / name
            print(f"{name}:")
            print("\n".join(movement(old, fresh)) if old.exists() else "  new")
            if not opts.check:
                shutil.rmtree(old, ignore_errors=True)
                shutil.copytree(fresh, old)
    size = sum(f.stat().st_size for f in target.rglob("*") if f.is_file())
    print(f"reference bags in {target}: {size / 1e6:.1f} MB")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
