"""bag_info: what a bag's files hold, like `ros2 bag info` (no ROS needed), and where that
differs from its metadata.yaml.

    ros2 run tti_bringup bag_info bags/run1

Counts, times and types come from reading every file (tti_ros.bagio.open_bag: each chunk
decompressed and checked against its CRC), not from metadata.yaml; every disagreement and every
damaged part is listed under "Problems". Exit code 0 for a bag that replays exactly, 1 for one
with problems (or that cannot be read at all: one line), 2 for a wrong command line.
"""
from __future__ import annotations

import sys
from pathlib import Path

from tti_ros.bagio import Bag, BagError, open_bag


def _time_range(bag: Bag) -> tuple[int, int]:
    starts, ends = [], []
    for f in bag.files:
        scan = f.scan
        for chunk in getattr(scan, "good_chunks", []):
            starts.append(chunk.start_ns)
            ends.append(chunk.end_ns)
        for msg in getattr(scan, "loose", []):
            starts.append(msg.log_time)
            ends.append(msg.log_time)
    if bag.storage == "sqlite3" and bag.metadata is not None:  # sqlite files carry no time summary
        return bag.metadata.starting_time_ns, bag.metadata.starting_time_ns + bag.metadata.duration_ns
    return (min(starts), max(ends)) if starts else (0, 0)


def describe(path: str | Path, bag: Bag | None = None) -> str:
    """The summary text of the bag at path (from its files), then its problems and notes."""
    bag = bag or open_bag(path)
    meta = bag.metadata
    start, end = _time_range(bag)
    size = sum(f.path.stat().st_size for f in bag.files)
    lines = [
        f"Files:             {', '.join(f.path.name for f in bag.files) or '(none readable)'}",
        f"Bag size:          {size / 2**20:.1f} MiB",
        f"Storage id:        {bag.storage or '(none)'}",
        f"ROS Distro:        {meta.ros_distro if meta else ''}",
        f"Metadata version:  {meta.version if meta else '(no metadata)'}",
        f"Duration:          {(end - start) * 1e-9:.3f}s",
        f"Start:             {start * 1e-9:.9f}",
        f"End:               {end * 1e-9:.9f}",
        f"Messages:          {bag.found()}",
        f"Checked:           {_checked(bag)}",
        "Topic information:",
    ]
    for name, topic in sorted(bag.topics.items()):
        info = topic.info
        qos = ", ".join(f"{q.reliability}/{q.durability}" for q in info.offered_qos) or "none"
        lines.append(f"  Topic: {name} | Type: {info.type} | Count: {topic.found} | "
                     f"Serialization Format: {info.serialization_format} | Offered QoS: {qos}")
    if meta is not None:
        differences = _differences(bag, start, end)
        if differences:
            lines.append("Where metadata.yaml differs from the files:")
            lines.extend(f"  {d}" for d in differences)
    if bag.problems:
        lines.append(f"Problems ({len(bag.problems)}): play refuses this bag (skip_damaged:=true replays what is intact)")
        lines.extend(f"  {p}" for p in bag.problems)
    if bag.notes:
        lines.append("Notes:")
        lines.extend(f"  {n}" for n in bag.notes)
    return "\n".join(lines)


def _checked(bag: Bag) -> str:
    parts = []
    for f in bag.files:
        scan = f.scan
        if f.kind == "mcap" and scan is not None:
            verified = sum(1 for c in scan.good_chunks if c.verified)
            parts.append(f"{f.path.name} (MCAP profile {scan.profile or 'none'}, written by {scan.library or 'unknown'}): "
                         f"{verified} of {len(scan.chunks)} chunks by CRC, data section CRC "
                         f"{'yes' if scan.data_crc_checked else 'none'}, summary CRC "
                         f"{'yes' if scan.summary_crc_checked else 'none'}")
        elif f.kind == "sqlite3" and scan is not None:
            parts.append(f"{f.path.name}: sqlite integrity check")
    return "; ".join(parts) or "nothing readable"


def _differences(bag: Bag, start: int, end: int) -> list[str]:
    meta = bag.metadata
    out = []
    if meta.message_count != bag.found():
        out.append(f"message_count: {meta.message_count} in metadata.yaml, {bag.found()} in the files")
    if bag.storage != "sqlite3" and bag.found():
        if meta.starting_time_ns != start:
            out.append(f"starting_time: {meta.starting_time_ns} ns in metadata.yaml, {start} ns in the files")
        if meta.duration_ns != end - start:
            out.append(f"duration: {meta.duration_ns} ns in metadata.yaml, {end - start} ns in the files")
    for name, topic in sorted(bag.topics.items()):
        if topic.info.message_count != topic.found:
            out.append(f"{name}: {topic.info.message_count} messages in metadata.yaml, {topic.found} in the files")
        if topic.qos_source != "metadata.yaml":
            out.append(f"{name}: no offered_qos_profiles in metadata.yaml (QoS: {topic.qos_source})")
    return out


def main(args=None) -> int:
    argv = sys.argv[1:] if args is None else args
    if len(argv) != 1 or argv[0].startswith("-"):
        print("usage: bag_info <bag directory or .mcap/.db3 file>", file=sys.stderr)
        return 2
    try:
        bag = open_bag(argv[0])
        print(describe(argv[0], bag))
    except (BagError, OSError) as err:
        print(f"bag_info: cannot read {argv[0]}: {err}", file=sys.stderr)
        return 1
    return 1 if bag.problems else 0


if __name__ == "__main__":
    raise SystemExit(main())
