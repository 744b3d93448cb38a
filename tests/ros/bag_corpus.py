"""A seeded corpus of broken copies of a bag, of the kinds an independent probe used (issue 25):
files cut at many offsets, flipped bytes, metadata.yaml faults, a file listed twice, a wrong
type, name, schema name or encoding. `variants(bag, seed, n_cuts, n_flips)` yields
(kind, name, make) where make(dest) writes the broken copy into the new directory dest.
"""
from __future__ import annotations

import random
import shutil
from pathlib import Path

import yaml

from tti_ros import mcap_scan
from tti_ros.mcap_writer import McapFileWriter


def _copy(bag: Path, dest: Path) -> tuple[Path, Path]:
    shutil.copytree(bag, dest)
    return dest / "metadata.yaml", next(dest.glob("*.mcap"))


def _cut(at: int, keep_metadata: bool):
    def make(bag, dest):
        meta, mcap = _copy(bag, dest)
        mcap.write_bytes(mcap.read_bytes()[:at])
        if not keep_metadata:
            meta.unlink()
    return make


def _flip(at: int, mask: int):
    def make(bag, dest):
        _, mcap = _copy(bag, dest)
        data = bytearray(mcap.read_bytes())
        data[at] ^= mask
        mcap.write_bytes(bytes(data))
    return make


class _Text(str):
    """An edit's result that replaces the whole metadata.yaml text."""


def _edit_metadata(edit):
    def make(bag, dest):
        meta, _ = _copy(bag, dest)
        doc = yaml.safe_load(meta.read_text())
        result = edit(doc["rosbag2_bagfile_information"])
        meta.write_text(result if isinstance(result, _Text) else yaml.safe_dump(doc, sort_keys=False))
    return make


def _topic(info, k=0):
    return info["topics_with_message_count"][k]["topic_metadata"]


def _set(path, value):
    """An edit setting info[path...] = value (value None deletes the key)."""
    def edit(info):
        node = info
        for key in path[:-1]:
            node = node[key]
        if value is None:
            node.pop(path[-1], None)
        else:
            node[path[-1]] = value
    return edit


def _rewrite_mcap(change):
    """A validly written MCAP whose schemas or channels differ from metadata.yaml: the messages
    copied into a new file with change(kind, record) applied to each schema and channel."""
    def make(bag, dest):
        meta, mcap = _copy(bag, dest)
        scan = mcap_scan.scan(mcap)
        messages = list(mcap_scan.iter_messages(scan, set(scan.channels)))
        mcap.unlink()
        writer = McapFileWriter(mcap)
        for schema in scan.schemas.values():
            s = change("schema", schema)
            writer.add_schema(s.name, s.encoding, s.data)
        for channel in scan.channels.values():
            c = change("channel", channel)
            writer.add_channel(c.topic, c.message_encoding, c.schema_id, c.metadata)
        for msg in messages:
            writer.add_message(msg.channel_id, msg.log_time, msg.data, msg.publish_time)
        writer.close()
    return make


def _renamed(kind_wanted, field, value, only_first=True):
    done = []

    def change(kind, record):
        from dataclasses import replace
        if kind == kind_wanted and (not only_first or not done):
            done.append(record.id)
            return replace(record, **{field: value})
        return record
    return change


def metadata_edits():
    """(name, edit) for every metadata.yaml fault: missing or empty fields, wrong values."""
    twice = lambda info: (info["relative_file_paths"].append(info["relative_file_paths"][0]),  # noqa: E731
                          info["files"].append(dict(info["files"][0])))
    dup_topic = lambda info: info["topics_with_message_count"].append(info["topics_with_message_count"][0])  # noqa: E731
    edits = {
        "qos_missing": lambda info: _topic(info).pop("offered_qos_profiles"),
        "qos_empty_list": lambda info: _topic(info).__setitem__("offered_qos_profiles", []),
        "qos_empty_string": lambda info: _topic(info).__setitem__("offered_qos_profiles", ""),
        "qos_all_empty": lambda info: [t["topic_metadata"].__setitem__("offered_qos_profiles", [])
                                       for t in info["topics_with_message_count"]],
        "qos_bad_policy": lambda info: _topic(info)["offered_qos_profiles"][0].__setitem__("reliability", "sometimes"),
        "qos_not_list": lambda info: _topic(info).__setitem__("offered_qos_profiles", {"a": 1}),
        "paths_missing": _set(["relative_file_paths"], None),
        "paths_empty": _set(["relative_file_paths"], []),
        "paths_wrong_file": _set(["relative_file_paths"], ["nothere.mcap"]),
        "topics_missing": _set(["topics_with_message_count"], None),
        "topics_empty": _set(["topics_with_message_count"], []),
        "topics_one_dropped": lambda info: info["topics_with_message_count"].pop(0),
        "file_listed_twice": twice,
        "topic_listed_twice": dup_topic,
        "type_swapped": lambda info: _topic(info).__setitem__(
            "type", "tti_msgs/msg/TtiEstimate" if _topic(info)["type"] != "tti_msgs/msg/TtiEstimate" else "tti_msgs/msg/RingSums"),
        "type_unknown": lambda info: _topic(info).__setitem__("type", "nope_msgs/msg/Nope"),
        "type_garbage": lambda info: _topic(info).__setitem__("type", "garbage"),
        "type_missing": lambda info: _topic(info).pop("type"),
        "name_changed": lambda info: _topic(info).__setitem__("name", "/renamed"),
        "name_missing": lambda info: _topic(info).pop("name"),
        "encoding_changed": lambda info: _topic(info).__setitem__("serialization_format", "json"),
        "encoding_empty": lambda info: _topic(info).__setitem__("serialization_format", ""),
        "hash_changed": lambda info: _topic(info).__setitem__("type_description_hash", "RIHS01_" + "0" * 64),
        "count_plus_one": lambda info: info["topics_with_message_count"][0].__setitem__(
            "message_count", info["topics_with_message_count"][0]["message_count"] + 1),
        "count_minus_one": lambda info: info["topics_with_message_count"][0].__setitem__(
            "message_count", info["topics_with_message_count"][0]["message_count"] - 1),
        "count_negative": lambda info: info["topics_with_message_count"][0].__setitem__("message_count", -1),
        "count_string": lambda info: info["topics_with_message_count"][0].__setitem__("message_count", "many"),
        "total_plus_one": lambda info: info.__setitem__("message_count", info["message_count"] + 1),
        "total_negative": _set(["message_count"], -1),
        "files_count_wrong": lambda info: info["files"][0].__setitem__("message_count", 1),
        "version_missing": _set(["version"], None),
        "version_zero": _set(["version"], 0),
        "version_future": _set(["version"], 10),
        "version_string": _set(["version"], "nine"),
        "storage_sqlite3": _set(["storage_identifier"], "sqlite3"),
        "storage_unknown": _set(["storage_identifier"], "rosbag"),
        "storage_missing": _set(["storage_identifier"], None),
        "compressed_file_mode": lambda info: (info.__setitem__("compression_mode", "file"),
                                              info.__setitem__("compression_format", "zstd")),
        "start_time_shifted": lambda info: info["starting_time"].__setitem__(
            "nanoseconds_since_epoch", info["starting_time"]["nanoseconds_since_epoch"] + 10**9),
        "duration_wrong": lambda info: info["duration"].__setitem__("nanoseconds", 1),
        "duration_missing": _set(["duration"], None),
        "custom_data_list": _set(["custom_data"], [1, 2]),
        "distro_missing": _set(["ros_distro"], None),
        "root_missing": lambda info: _Text("version: 9\n"),
        "not_yaml": lambda info: _Text("rosbag2_bagfile_information: [unclosed\n"),
        "empty_file": lambda info: _Text(""),
        "binary_garbage": lambda info: _Text("\x00\x01\x02 garbage"),
    }
    return edits


def variants(bag: Path, seed: int, n_cuts: int, n_flips: int):
    """(kind, name, make) for the seeded corpus; make(bag, dest) writes one broken copy."""
    rng = random.Random(seed)
    mcap = next(bag.glob("*.mcap"))
    size = mcap.stat().st_size
    scan = mcap_scan.scan(mcap)
    boundaries = [c.offset for c in scan.chunks]
    cuts = sorted(set(rng.sample(range(1, size), min(n_cuts, size - 1))
                      + [8, 9, size - 1] + [b + d for b in boundaries[1:4] for d in (-1, 0, 1)]))
    out = []
    for at in cuts:
        out.append(("cut", f"cut_{at}", _cut(at, keep_metadata=rng.random() < 0.5)))
    for at in sorted(rng.sample(range(size), min(n_flips, size))):
        out.append(("flip", f"flip_{at}", _flip(at, rng.randrange(1, 256))))
    for name, edit in metadata_edits().items():
        out.append(("metadata", name, _edit_metadata(edit)))
    out.append(("metadata", "metadata_deleted", lambda b, d: (_copy(b, d)[0].unlink())))
    first_schema = next(iter(scan.schemas.values()))
    out += [
        ("schema", "schema_name_changed", _rewrite_mcap(_renamed("schema", "name", first_schema.name + "X"))),
        ("schema", "schema_encoding_changed", _rewrite_mcap(_renamed("schema", "encoding", "ros1msg"))),
        ("schema", "channel_encoding_changed", _rewrite_mcap(_renamed("channel", "message_encoding", "json"))),
        ("schema", "channel_topic_changed", _rewrite_mcap(_renamed("channel", "topic", "/elsewhere"))),
        ("schema", "channel_qos_dropped", _rewrite_mcap(_renamed("channel", "metadata", {}))),
    ]
    return out
