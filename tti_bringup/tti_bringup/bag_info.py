"""bag_info: summarize a rosbag2 directory, like `ros2 bag info` (no ROS needed).

    ros2 run tti_bringup bag_info bags/run1
"""
from __future__ import annotations

import sys
from pathlib import Path

import yaml
from rosbags.rosbag2 import Reader


def describe(path: str | Path) -> str:
    """The summary text of the bag at path."""
    path = Path(path)
    meta = yaml.safe_load((path / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    with Reader(path) as reader:
        size = sum(f.stat().st_size for f in path.iterdir() if f.is_file())
        lines = [
            f"Files:             {', '.join(str(p) for p in meta['relative_file_paths'])}",
            f"Bag size:          {size / 2**20:.1f} MiB",
            f"Storage id:        {meta['storage_identifier']}",
            f"ROS Distro:        {meta.get('ros_distro', '')}",
            f"Duration:          {reader.duration * 1e-9:.3f}s",
            f"Start:             {reader.start_time * 1e-9:.9f}",
            f"End:               {reader.end_time * 1e-9:.9f}",
            f"Messages:          {reader.message_count}",
            "Topic information:",
        ]
        for c in reader.connections:
            lines.append(f"  Topic: {c.topic} | Type: {c.msgtype} | Count: {c.msgcount} | "
                         f"Serialization Format: {c.ext.serialization_format}")
    return "\n".join(lines)


def main(args=None) -> int:
    argv = sys.argv[1:] if args is None else args
    if len(argv) != 1:
        print("usage: bag_info <bag directory>", file=sys.stderr)
        return 2
    try:
        print(describe(argv[0]))
    except Exception as err:  # noqa: BLE001 - any unreadable bag: one line, no trace
        print(f"bag_info: cannot read {argv[0]}: {err}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
