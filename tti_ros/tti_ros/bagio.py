"""rosbag2 bags without rosbag2: writing, checked reading and recovery (docs/design.md 7).

Written bags are what `ros2 bag record -s mcap` writes on Jazzy: a directory with metadata.yaml
(version 9, per-topic offered_qos_profiles as a list, the RIHS01 type_description_hash,
ros_distro jazzy) and one `<name>_0.mcap` file (mcap_writer: zstd chunks with CRCs, the full
ROS 2 message definitions as ros2msg schemas, offered_qos_profiles and topic_type_hash in the
channel metadata, the "rosbag2" metadata record). Messages are the serialized CDR bytes exactly
as they came off the wire.

Reading (`open_bag`) takes what other tools write too: metadata.yaml versions 1 to 9, MCAP and
sqlite3 storage, and a bare MCAP file (or a directory holding only one) without rosbag2
metadata. It checks every file (mcap_scan, sqlite_bag) and compares metadata.yaml with what the
files hold; every disagreement or damage is one line in `Bag.problems`. A bag without problems
replays exactly; `Bag.messages(skip_damaged=True)` gives what is intact of one that has them.
"""
from __future__ import annotations

import heapq
import re
import shutil
from collections import Counter, defaultdict
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from tti_ros import mcap_scan, sqlite_bag
from tti_ros.bag_metadata import BagError, BagMetadata, FileInfo, TopicInfo, dump_metadata, parse_metadata
from tti_ros.bag_qos import Qos, QosError, decode_profiles, encode_profiles
from tti_ros.mcap_writer import COMPRESSION, MAGIC, McapFileWriter

__all__ = ["BagError", "BagWriter", "Bag", "BagMessage", "COMPRESSION", "open_bag", "read_bag", "bag_topics",
           "recover_bag", "project_typestore", "split_msgtype"]
_MSG_TYPE = re.compile(r"^([A-Za-z0-9_]+)/msg/([A-Za-z0-9_]+)$")
ROS_DISTRO = "jazzy"
STORAGE_SUFFIX = {"mcap": ".mcap", "sqlite3": ".db3"}


def project_typestore(msg_dirs: Iterable[Path]):
    """A Jazzy typestore with every .msg file of the given package msg/ directories added.

    Each directory is <share>/<package>/msg; types are registered as <package>/msg/<Name>.
    """
    store = get_typestore(Stores.ROS2_JAZZY)
    types = {}
    for msg_dir in msg_dirs:
        package = Path(msg_dir).parent.name
        for path in sorted(Path(msg_dir).glob("*.msg")):
            types.update(get_types_from_msg(path.read_text(), f"{package}/msg/{path.stem}"))
    store.register(types)
    return store


def split_msgtype(msgtype: str) -> tuple[str, str]:
    """('pkg', 'Name') from 'pkg/msg/Name'; ValueError for anything else."""
    match = _MSG_TYPE.match(msgtype)
    if not match:
        raise ValueError(f"message type {msgtype!r} is not of the form <package>/msg/<Name>")
    return match.group(1), match.group(2)


class BagWriter:
    """Write serialized messages into a new rosbag2 MCAP bag directory (it must not exist).

    Chunks close at 1 MiB or when flush_chunk() is called (the recorder's timer), and reach the
    file then: a writer killed without close() leaves every closed chunk readable (see
    `recover_bag`); close() writes the rosbag2 metadata record, the MCAP summary and metadata.yaml.
    """

    def __init__(self, path: str | Path, typestore=None, compression: str = "zstd"):
        if compression not in COMPRESSION:
            raise ValueError(f"compression = {compression!r} is not accepted: choose one of {', '.join(COMPRESSION)}")
        self.path = Path(path)
        self.path.mkdir(parents=True, exist_ok=False)
        self._file_name = f"{self.path.name}_0.mcap"
        self._mcap = McapFileWriter(self.path / self._file_name, compression)
        self._store = typestore
        self._schemas: dict[str, int] = {}
        self._channels: dict[str, int] = {}
        self._topics: dict[str, TopicInfo] = {}
        self.counts: dict[str, int] = {}

    def add_topic(self, topic: str, msgtype: str, offered_qos: Iterable[Qos] = ()) -> None:
        """Register a topic before writing its messages (msgtype like 'tti_msgs/msg/UvFrame');
        offered_qos: one profile per publisher, as the recorder saw them."""
        if topic in self._channels:
            return
        definition, _ = self._store.generate_msgdef(msgtype, ros_version=2)
        self.add_topic_definition(topic, msgtype, "ros2msg", definition.encode(), self._store.hash_rihs01(msgtype),
                                  offered_qos)

    def add_topic_definition(self, topic: str, msgtype: str, encoding: str, definition: bytes, type_hash: str,
                             offered_qos: Iterable[Qos] = (), serialization_format: str = "cdr") -> None:
        """Register a topic with its message definition given (as a bag's schema holds it)."""
        if topic in self._channels:
            return
        if msgtype not in self._schemas:
            self._schemas[msgtype] = self._mcap.add_schema(msgtype, encoding, definition)
        qos = list(offered_qos)
        self._channels[topic] = self._mcap.add_channel(
            topic, serialization_format, self._schemas[msgtype],
            {"offered_qos_profiles": encode_profiles(qos), "topic_type_hash": type_hash})
        self._topics[topic] = TopicInfo(topic, msgtype, serialization_format, qos, type_hash)
        self.counts[topic] = 0

    def has_topic(self, topic: str) -> bool:
        return topic in self._channels

    def write(self, topic: str, log_time_ns: int, data: bytes) -> None:
        """Append one serialized (CDR) message of a registered topic."""
        self._mcap.add_message(self._channels[topic], int(log_time_ns), bytes(data))
        self.counts[topic] += 1

    def flush_chunk(self) -> None:
        """Write the open chunk to the file now (a recorder's timer: what a kill can lose)."""
        if self._mcap is not None:
            self._mcap.flush()

    def metadata(self) -> BagMetadata:
        start, end = self._mcap.time_range_ns
        total = sum(self.counts.values())
        topics = [TopicInfo(t.name, t.type, t.serialization_format, t.offered_qos, t.type_description_hash,
                            self.counts[name]) for name, t in sorted(self._topics.items())]
        return BagMetadata(version=9, storage_identifier="mcap", relative_file_paths=[self._file_name],
                           topics=topics, message_count=total, starting_time_ns=start, duration_ns=end - start,
                           files=[FileInfo(self._file_name, start, end - start, total)], ros_distro=ROS_DISTRO)

    def close(self) -> None:
        """Finish the MCAP file and write metadata.yaml; the bag is then complete."""
        if self._mcap is None:
            return
        meta = self.metadata()
        self._mcap.add_metadata("rosbag2", {"serialized_metadata": dump_metadata(meta, root=False)})
        self._mcap.close()
        self._mcap = None
        (self.path / "metadata.yaml").write_text(dump_metadata(meta))


@dataclass(frozen=True)
class BagMessage:
    """One message read back from a bag: serialized bytes and where they belong."""

    topic: str
    msgtype: str
    log_time_ns: int
    data: bytes


@dataclass
class BagTopic:
    """A topic as the bag describes it, and what its files hold of it."""

    info: TopicInfo
    found: int = 0  # messages that can be read
    lost: int = 0  # messages in damaged chunks (by their indexes)
    qos_source: str = "metadata.yaml"


@dataclass
class StorageFile:
    path: Path
    kind: str  # "mcap", "sqlite3" or "unknown"
    scan: object = None  # mcap_scan.McapScan or sqlite_bag.SqliteScan
    ids: dict[str, list[int]] = field(default_factory=dict)  # topic -> channel / topic ids in the file


@dataclass
class Bag:
    """A bag, checked: what metadata.yaml says, what its files hold, and every disagreement."""

    path: Path
    metadata: BagMetadata | None
    files: list[StorageFile]
    topics: dict[str, BagTopic]
    problems: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)

    @property
    def storage(self) -> str:
        kinds = sorted({f.kind for f in self.files})
        return "+".join(kinds) if kinds else ""

    def found(self) -> int:
        return sum(t.found for t in self.topics.values())

    def messages(self, topics: Iterable[str] | None = None, skip_damaged: bool = False) -> Iterator[BagMessage]:
        """The messages of the given topics (all by default) in log-time order; BagError if the bag
        has problems, unless skip_damaged (then only what is intact and checked, each once)."""
        if self.problems and not skip_damaged:
            raise BagError(self.problems[0])
        wanted = set(self.topics) if topics is None else set(topics) & set(self.topics)
        streams = [_file_messages(f, self.topics, wanted) for f in self.files if f.scan is not None]
        yield from heapq.merge(*streams, key=lambda m: m.log_time_ns)


def _file_messages(storage: StorageFile, topics: dict[str, BagTopic], wanted: set[str]) -> Iterator[BagMessage]:
    by_id = {i: t for t, ids in storage.ids.items() if t in wanted for i in ids}
    if storage.kind == "mcap":
        for m in mcap_scan.iter_messages(storage.scan, set(by_id)):
            topic = by_id[m.channel_id]
            yield BagMessage(topic, topics[topic].info.type, m.log_time, m.data)
    elif storage.kind == "sqlite3":
        for topic_id, stamp, data in sqlite_bag.iter_messages(storage.scan, set(by_id)):
            topic = by_id[topic_id]
            yield BagMessage(topic, topics[topic].info.type, int(stamp), bytes(data))


def _storage_kind(path: Path) -> str:
    with open(path, "rb") as f:
        head = f.read(16)
    if head.startswith(MAGIC):
        return "mcap"
    if head.startswith(sqlite_bag.SQLITE_MAGIC):
        return "sqlite3"
    return "unknown"


def _storage_paths(path: Path) -> list[Path]:
    return sorted(p for p in path.iterdir() if p.is_file() and p.suffix in (".mcap", ".db3"))


def open_bag(path: str | Path) -> Bag:
    """Check a bag: a rosbag2 directory, or a bare .mcap / .db3 file (or a directory holding such
    files without metadata.yaml). BagError only if there is nothing bag-like at path at all."""
    path = Path(path)
    problems: list[str] = []
    notes: list[str] = []
    meta = None
    if path.is_file():
        paths = [path]
        notes.append(f"{path.name}: a storage file without metadata.yaml: topics and counts from the file")
    elif path.is_dir():
        meta_file = path / "metadata.yaml"
        if meta_file.is_file():
            try:
                meta = parse_metadata(meta_file.read_text(errors="replace"))
            except (BagError, OSError) as err:
                problems.append(str(err))
        else:
            notes.append("no metadata.yaml: topics and counts from the storage files")
        if meta is not None:
            paths = _listed_paths(path, meta, problems)
        else:
            paths = _storage_paths(path)
            if not paths:
                raise BagError(f"{path} holds no metadata.yaml and no .mcap or .db3 file: not a bag")
    else:
        raise BagError(f"{path} does not exist")
    files = [_scan_file(p, problems, notes) for p in paths]
    if meta is not None and meta.storage_identifier in STORAGE_SUFFIX:
        for f in files:
            if f.kind not in (meta.storage_identifier, "unknown"):
                problems.append(f"metadata.yaml says storage {meta.storage_identifier}, {f.path.name} is {f.kind}")
    from_metadata = meta is not None
    if meta is None:  # a bare MCAP may carry rosbag2's own metadata record
        meta = _embedded_metadata(files, notes)
    bag = Bag(path, meta, files, {}, problems, notes)
    _collect_topics(bag, trust_counts=from_metadata)
    return bag


def _listed_paths(path: Path, meta: BagMetadata, problems: list[str]) -> list[Path]:
    if meta.compression_mode:
        problems.append(f"metadata.yaml: compressed by rosbag2_compression (mode {meta.compression_mode}, "
                        f"{meta.compression_format}), which these tools do not decompress")
        return []
    if meta.storage_identifier not in STORAGE_SUFFIX:
        problems.append(f"metadata.yaml: storage_identifier {meta.storage_identifier!r} is not mcap or sqlite3")
    if not meta.relative_file_paths:
        problems.append("metadata.yaml: relative_file_paths is empty: it lists no storage file")
    for name, n in Counter(meta.relative_file_paths).items():
        if n > 1:
            problems.append(f"metadata.yaml: relative_file_paths lists {name} {n} times")
    paths = []
    for name in dict.fromkeys(meta.relative_file_paths):
        p = path / name
        if not p.is_file():
            problems.append(f"metadata.yaml lists {name}, which is not in {path}")
        else:
            paths.append(p)
    return paths


def _scan_file(path: Path, problems: list[str], notes: list[str]) -> StorageFile:
    try:
        kind = _storage_kind(path)
        if kind == "mcap":
            scan = mcap_scan.scan(path)
            if scan.unverified_chunks():
                notes.append(f"{path.name}: {scan.unverified_chunks()} chunks carry no CRC (as rosbag2 writes them "
                             "by default): damage inside them cannot be detected")
        elif kind == "sqlite3":
            scan = sqlite_bag.scan(path)
        else:
            problems.append(f"{path.name}: neither an MCAP nor an sqlite3 file")
            return StorageFile(path, kind)
    except OSError as err:
        problems.append(f"{path.name}: cannot be read ({err.strerror or err})")
        return StorageFile(path, "unknown")
    problems.extend(scan.problems)
    notes.extend(scan.notes)
    return StorageFile(path, kind, scan)


def _embedded_metadata(files: list[StorageFile], notes: list[str]) -> BagMetadata | None:
    for f in files:
        text = getattr(f.scan, "rosbag2_metadata", None)
        if text:
            try:
                return parse_metadata(text, where=f"{f.path.name} (rosbag2 metadata record)", root=False)
            except BagError as err:
                notes.append(str(err))
    return None


def _file_topics(storage: StorageFile) -> dict[str, list[tuple[int, TopicInfo, int, int]]]:
    """topic -> [(id, what the file says, readable count, lost count)] for one storage file."""
    out = defaultdict(list)
    scan = storage.scan
    if storage.kind == "mcap":
        counts, lost = scan.counts(), scan.lost()
        for cid in sorted(set(counts) | set(lost) | set(scan.channels)):
            channel = scan.channels.get(cid)
            if channel is None:
                continue
            schema = scan.schemas.get(channel.schema_id)
            info = TopicInfo(channel.topic, schema.name if schema else "", channel.message_encoding,
                             type_description_hash=channel.metadata.get("topic_type_hash", ""))
            try:
                info.offered_qos = decode_profiles(channel.metadata.get("offered_qos_profiles", ""))
            except QosError:
                info.offered_qos = []
            out[channel.topic].append((cid, info, counts.get(cid, 0), lost.get(cid, 0)))
    elif storage.kind == "sqlite3":
        for tid, t in scan.topics.items():
            info = TopicInfo(t.name, t.type, t.serialization_format, type_description_hash=t.type_description_hash)
            try:
                info.offered_qos = decode_profiles(t.offered_qos_profiles)
            except QosError:
                info.offered_qos = []
            out[t.name].append((tid, info, scan.counts.get(tid, 0), 0))
    return out


def _collect_topics(bag: Bag, trust_counts: bool) -> None:
    """Fill bag.topics from metadata (if any) and files; every disagreement is a problem."""
    in_files: dict[str, list] = defaultdict(list)
    for f in bag.files:
        if f.scan is None:
            continue
        for topic, entries in _file_topics(f).items():
            f.ids[topic] = [e[0] for e in entries]
            in_files[topic].extend(entries)
        if f.kind == "mcap":
            orphans = sum(n for cid, n in f.scan.counts().items() if cid not in f.scan.channels)
            if orphans:
                bag.problems.append(f"{f.path.name}: {orphans} messages on channels the file does not define")
    meta = bag.metadata
    listed = meta.topics if meta is not None else []
    for name, n in Counter(t.name for t in listed).items():
        if n > 1:
            bag.problems.append(f"metadata: topic {name} is listed {n} times")
    for info in listed:
        entries = in_files.get(info.name, [])
        topic = BagTopic(info, found=sum(e[2] for e in entries), lost=sum(e[3] for e in entries))
        for _id, file_info, _n, _lost in entries:
            if file_info.type != info.type:
                bag.problems.append(f"{info.name}: the metadata says type {info.type}, the file's schema says "
                                    f"{file_info.type or 'none'}")
            if info.type_description_hash and file_info.type_description_hash and (
                    info.type_description_hash != file_info.type_description_hash):
                bag.problems.append(f"{info.name}: the metadata says type hash {info.type_description_hash}, the "
                                    f"file's channel says {file_info.type_description_hash}")
            if file_info.serialization_format != info.serialization_format:
                bag.problems.append(f"{info.name}: the metadata says serialization {info.serialization_format!r}, "
                                    f"the file's channel says {file_info.serialization_format!r}")
        if not info.offered_qos and entries and entries[0][1].offered_qos:
            info.offered_qos = entries[0][1].offered_qos
            topic.qos_source = "the file's channel metadata"
        elif not info.offered_qos:
            topic.qos_source = "none recorded (rosbag2's default offer)"
        if trust_counts and info.message_count != topic.found:
            what = f"{topic.found} readable" + (f" and {topic.lost} in damaged chunks" if topic.lost else "")
            bag.problems.append(f"{info.name}: the metadata counts {info.message_count} messages, the files hold {what}")
        elif topic.lost:
            bag.problems.append(f"{info.name}: {topic.lost} messages are in damaged chunks")
        bag.topics.setdefault(info.name, topic)
    for name, entries in in_files.items():
        if name in bag.topics:
            continue
        if meta is not None:
            bag.problems.append(f"{name}: the files hold {sum(e[2] for e in entries)} messages of this topic, which "
                                "the metadata does not list")
            continue
        first = entries[0][1]
        first.message_count = sum(e[2] for e in entries)
        bag.topics[name] = BagTopic(first, found=first.message_count, lost=sum(e[3] for e in entries),
                                    qos_source="the file's channel metadata" if first.offered_qos else
                                    "none recorded (rosbag2's default offer)")
        if bag.topics[name].lost:
            bag.problems.append(f"{name}: {bag.topics[name].lost} messages are in damaged chunks")
    if meta is not None and trust_counts:
        found = bag.found()
        if meta.message_count != found and not any("the metadata counts" in p for p in bag.problems):
            bag.problems.append(f"metadata.yaml: message_count is {meta.message_count}, the files hold {found}")
        for f_info in meta.files:
            storage = next((f for f in bag.files if f.path.name == f_info.path), None)
            if storage is not None and storage.scan is not None:
                held = sum(_held(storage, ids) for ids in storage.ids.values())
                if held != f_info.message_count:
                    bag.problems.append(f"metadata.yaml: files lists {f_info.message_count} messages in "
                                        f"{f_info.path}, it holds {held}")


def _held(storage: StorageFile, ids: list[int]) -> int:
    if storage.kind == "mcap":
        counts = storage.scan.counts()
    else:
        counts = storage.scan.counts
    return sum(counts.get(i, 0) for i in ids)


def read_bag(path: str | Path, topics: Iterable[str] | None = None) -> Iterator[BagMessage]:
    """Yield the bag's messages in log-time order (optionally only some topics); BagError if the
    bag has any problem (see open_bag)."""
    yield from open_bag(path).messages(topics)


def bag_topics(path: str | Path) -> dict[str, tuple[str, int, list[Qos]]]:
    """Topic -> (message type, readable message count, offered QoS profiles)."""
    bag = open_bag(path)
    return {name: (t.info.type, t.found, list(t.info.offered_qos)) for name, t in bag.topics.items()}


@dataclass
class Recovery:
    """What recover_bag wrote and what it could not."""

    counts: dict[str, int]  # topic -> messages written
    lost: dict[str, int]  # topic -> messages not written (damaged chunks, by their indexes)
    from_torn_chunk: int  # of the written, how many came from the cut chunk's intact prefix
    findings: list[str]  # what the broken bag's check found

    @property
    def stopped_at(self) -> str:
        return "; ".join(self.findings) if self.findings else "the bag was intact"


def recover_bag(broken: str | Path, output: str | Path, compression: str = "zstd") -> Recovery:
    """Rewrite every message of a broken MCAP bag that can be trusted as a new, complete bag:
    every good chunk, and the complete messages at the start of a chunk the file is cut in
    (a recorder killed by SIGKILL or power loss). A chunk that fails its CRC or does not
    decompress is not written; its messages are reported lost, as are those of a channel whose
    topic or type the bag's metadata contradicts. Types come from the schemas in the file itself,
    QoS from metadata.yaml where it is readable, else from the channels."""
    output = Path(output)
    if output.exists():
        raise BagError(f"output {output} exists already: bag_recover writes a new directory")
    bag = open_bag(broken)
    mcaps = [f for f in bag.files if f.kind == "mcap" and f.scan is not None]
    if not mcaps:
        raise BagError(f"{broken}: no readable MCAP file to recover from ({bag.problems[0] if bag.problems else 'none'})")
    qos = {name: t.info.offered_qos for name, t in bag.topics.items()}
    writer = BagWriter(output, compression=compression)
    lost: dict[str, int] = defaultdict(int)
    torn = 0
    try:
        streams = []
        for f in mcaps:
            scan = f.scan
            ids = {}
            for cid, channel in scan.channels.items():
                schema = scan.schemas.get(channel.schema_id)
                if schema is None or not _agrees_with_metadata(bag, channel.topic, schema.name):
                    lost[channel.topic] += scan.counts().get(cid, 0)
                    continue
                ids[cid] = channel.topic
                writer.add_topic_definition(channel.topic, schema.name, schema.encoding, schema.data,
                                            channel.metadata.get("topic_type_hash", ""),
                                            qos.get(channel.topic) or _channel_qos(channel),
                                            channel.message_encoding)
            for cid, n in scan.lost().items():
                lost[scan.channels[cid].topic if cid in scan.channels else f"channel {cid}"] += n
            streams.append(((ids[m.channel_id], m.log_time, m.data)
                            for m in mcap_scan.iter_messages(scan, set(ids))))
            if scan.torn_at is not None and not scan.resumed_from_summary:  # cut short, not a damaged length
                prefix = [(ids[m.channel_id], m.log_time, m.data) for m in mcap_scan.torn_prefix(f.path, scan.torn_at)
                          if m.channel_id in ids]
                torn += len(prefix)
                streams.append(iter(prefix))
        for topic, log_ns, data in heapq.merge(*streams, key=lambda m: m[1]):
            writer.write(topic, log_ns, data)
    finally:
        writer.close()
    if not sum(writer.counts.values()):
        shutil.rmtree(output)
        raise BagError(f"no message can be trusted ({bag.problems[0] if bag.problems else 'the bag holds none'})")
    return Recovery(dict(writer.counts), dict(lost), torn, list(bag.problems))


def _agrees_with_metadata(bag: Bag, topic: str, msgtype: str) -> bool:
    """Whether the bag's metadata (if it has any) lists topic with this type: a channel it does
    not is not trusted by recover_bag (one of the two is damaged, and nothing says which)."""
    if bag.metadata is None:
        return True
    listed = bag.topics.get(topic)
    return listed is not None and listed.info.type == msgtype


def _channel_qos(channel) -> list[Qos]:
    try:
        return decode_profiles(channel.metadata.get("offered_qos_profiles", ""))
    except QosError:
        return []

