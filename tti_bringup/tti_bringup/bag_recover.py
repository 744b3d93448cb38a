"""bag_recover: rescue what can be trusted of a broken bag (a recorder killed by SIGKILL or a
power loss, a file cut short or damaged) into a new, complete bag.

    ros2 run tti_bringup bag_recover <broken bag dir or .mcap> <new bag dir>

A recorder stopped by SIGINT or SIGTERM closes its bag itself. One killed outright leaves the
.mcap without its summary, footer and metadata.yaml, and loses the chunk it was filling (at most
its chunk_period_s, 0.05 s by default). This writes every chunk that passes its CRC, and the
complete messages at the start of the chunk the file is cut in where the compression allows,
as a complete bag (like `ros2 bag reindex`, which needs rosbag2); a chunk that fails its CRC
is not written and its messages are reported lost. Types come from the schemas in the file.

Exit code 0 when something was recovered (what was lost is listed), 1 when nothing could be,
2 for a wrong command line or an existing output directory.
"""
from __future__ import annotations

import sys
from pathlib import Path

from tti_ros.bagio import BagError, recover_bag


def main(args=None) -> int:
    argv = sys.argv[1:] if args is None else args
    if len(argv) != 2 or any(a.startswith("-") for a in argv):
        print("usage: bag_recover <broken bag dir or .mcap> <new bag dir>", file=sys.stderr)
        return 2
    if Path(argv[1]).exists():
        print(f"bag_recover: {argv[1]} exists already: give a new directory for the recovered bag", file=sys.stderr)
        return 2
    try:
        result = recover_bag(argv[0], argv[1])
    except (BagError, OSError) as err:
        print(f"bag_recover: nothing recovered from {argv[0]}: {err}", file=sys.stderr)
        return 1
    total = sum(result.counts.values())
    lost = sum(result.lost.values())
    torn = f", {result.from_torn_chunk} of them from the intact start of the cut chunk" if result.from_torn_chunk else ""
    print(f"recovered {total} messages into {argv[1]}{torn}; lost {lost} in damaged chunks (by their indexes)")
    for topic in sorted(set(result.counts) | set(result.lost)):
        extra = f" (lost {result.lost[topic]})" if result.lost.get(topic) else ""
        print(f"  {topic}: {result.counts.get(topic, 0)}{extra}")
    for finding in result.findings:
        print(f"  found: {finding}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
