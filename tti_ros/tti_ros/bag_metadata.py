"""metadata.yaml of a rosbag2 bag: decoded for versions 1 to 9, written as version 9.

The fields and the version each appeared in follow rosbag2's own decoder
(rosbag2_storage/include/rosbag2_storage/yaml.hpp, jazzy): compression fields from 3,
offered_qos_profiles from 4 (a YAML string until 8, a list from 9), files from 5, custom_data
from 6, type_description_hash from 7, ros_distro from 8. A field that decoder requires and that
is missing or of the wrong kind is a `BagError` naming it, never a KeyError.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import yaml

from tti_ros.bag_qos import YAML_DUMPER, YAML_LOADER, Qos, QosError, decode_profiles

WRITE_VERSION = 9
NEWEST_VERSION = 9


class BagError(ValueError):
    """A bag (or one of its files) that cannot be read as it claims to be; the text is one line."""


@dataclass
class TopicInfo:
    """One topic as the bag describes it."""

    name: str
    type: str
    serialization_format: str = "cdr"
    offered_qos: list[Qos] = field(default_factory=list)
    type_description_hash: str = ""
    message_count: int = 0
    qos_given: bool = True  # False where the metadata has no offered_qos_profiles at all


@dataclass
class FileInfo:
    path: str
    starting_time_ns: int
    duration_ns: int
    message_count: int


@dataclass
class BagMetadata:
    version: int
    storage_identifier: str
    relative_file_paths: list[str]
    topics: list[TopicInfo]
    message_count: int = 0
    starting_time_ns: int = 0
    duration_ns: int = 0
    files: list[FileInfo] = field(default_factory=list)
    compression_format: str = ""
    compression_mode: str = ""
    custom_data: dict | None = None
    ros_distro: str = ""


def _get(node: dict, key: str, kind, where: str):
    if not isinstance(node, dict) or key not in node:
        raise BagError(f"{where}: {key} is missing")
    value = node[key]
    if kind is int:
        if not isinstance(value, int) or isinstance(value, bool) or value < 0:
            raise BagError(f"{where}: {key} = {value!r} is not a non-negative integer")
    elif kind is str:
        if value is None:
            value = ""
        if not isinstance(value, str):
            raise BagError(f"{where}: {key} = {value!r} is not a string")
    elif not isinstance(value, kind):
        raise BagError(f"{where}: {key} is a {type(value).__name__}, not a {kind.__name__}")
    return value


def _nanoseconds(node: dict, key: str, inner: str, where: str) -> int:
    return _get(_get(node, key, dict, where), inner, int, f"{where}: {key}")


def _topic(node, version: int, where: str) -> TopicInfo:
    meta = _get(node, "topic_metadata", dict, where)
    name = _get(meta, "name", str, where)
    where = f"{where} ({name})"
    qos, given = [], True
    if version >= 4:
        if "offered_qos_profiles" not in meta:
            raise BagError(f"{where}: offered_qos_profiles is missing")
        try:
            qos = decode_profiles(meta["offered_qos_profiles"])
        except QosError as err:
            raise BagError(f"{where}: offered_qos_profiles: {err}") from None
        given = bool(qos)
    else:
        given = False
    return TopicInfo(name=name, type=_get(meta, "type", str, where),
                     serialization_format=_get(meta, "serialization_format", str, where),
                     offered_qos=qos, qos_given=given,
                     type_description_hash=_get(meta, "type_description_hash", str, where) if version >= 7 else "",
                     message_count=_get(node, "message_count", int, where))


def parse_metadata(text: str, where: str = "metadata.yaml", root: bool = True) -> BagMetadata:
    """Decode metadata.yaml text (root: under rosbag2_bagfile_information, as the file has it;
    False for the serialized_metadata rosbag2 embeds in an MCAP file)."""
    try:
        doc = yaml.load(text, Loader=YAML_LOADER)
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        at = f" at line {mark.line + 1}" if mark is not None else ""
        raise BagError(f"{where}: not valid YAML{at}") from None
    node = _get(doc, "rosbag2_bagfile_information", dict, where) if root else doc
    if not isinstance(node, dict):
        raise BagError(f"{where}: not a map of bag fields")
    version = _get(node, "version", int, where)
    if not 1 <= version <= NEWEST_VERSION:
        raise BagError(f"{where}: version {version} is not one this reader knows (1 to {NEWEST_VERSION})")
    topics = [_topic(t, version, f"{where}: topics_with_message_count[{i}]")
              for i, t in enumerate(_get(node, "topics_with_message_count", list, where))]
    paths = _get(node, "relative_file_paths", list, where)
    if not all(isinstance(p, str) and p for p in paths):
        raise BagError(f"{where}: relative_file_paths holds something that is not a file name")
    meta = BagMetadata(version=version, storage_identifier=_get(node, "storage_identifier", str, where),
                       relative_file_paths=paths, topics=topics,
                       message_count=_get(node, "message_count", int, where),
                       starting_time_ns=_nanoseconds(node, "starting_time", "nanoseconds_since_epoch", where),
                       duration_ns=_nanoseconds(node, "duration", "nanoseconds", where))
    if version >= 3:
        meta.compression_format = _get(node, "compression_format", str, where)
        meta.compression_mode = _get(node, "compression_mode", str, where)
    if version >= 5:
        for i, f in enumerate(_get(node, "files", list, where)):
            w = f"{where}: files[{i}]"
            meta.files.append(FileInfo(_get(f, "path", str, w), _nanoseconds(f, "starting_time", "nanoseconds_since_epoch", w),
                                       _nanoseconds(f, "duration", "nanoseconds", w), _get(f, "message_count", int, w)))
    if version >= 6:
        custom = node.get("custom_data")
        if custom is not None and not isinstance(custom, dict):
            raise BagError(f"{where}: custom_data is a {type(custom).__name__}, not a map")
        meta.custom_data = custom
    if version >= 8:
        meta.ros_distro = _get(node, "ros_distro", str, where)
    return meta


def metadata_map(meta: BagMetadata) -> dict:
    """The version 9 map, keys in the order rosbag2's encoder writes them."""
    def ns(value):
        return {"nanoseconds": value}

    def since(value):
        return {"nanoseconds_since_epoch": value}
    return {
        "version": WRITE_VERSION,
        "storage_identifier": meta.storage_identifier,
        "duration": ns(meta.duration_ns),
        "starting_time": since(meta.starting_time_ns),
        "message_count": meta.message_count,
        "topics_with_message_count": [{
            "topic_metadata": {"name": t.name, "type": t.type, "serialization_format": t.serialization_format,
                               "offered_qos_profiles": [q.to_yaml_map() for q in t.offered_qos],
                               "type_description_hash": t.type_description_hash},
            "message_count": t.message_count} for t in meta.topics],
        "compression_format": meta.compression_format,
        "compression_mode": meta.compression_mode,
        "relative_file_paths": list(meta.relative_file_paths),
        "files": [{"path": f.path, "starting_time": since(f.starting_time_ns), "duration": ns(f.duration_ns),
                   "message_count": f.message_count} for f in meta.files],
        "custom_data": meta.custom_data or None,
        "ros_distro": meta.ros_distro,
    }


def dump_metadata(meta: BagMetadata, root: bool = True) -> str:
    """metadata.yaml text (root) or the serialized_metadata of the MCAP "rosbag2" record."""
    node = metadata_map(meta)
    return yaml.dump({"rosbag2_bagfile_information": node} if root else node, Dumper=YAML_DUMPER, sort_keys=False)
