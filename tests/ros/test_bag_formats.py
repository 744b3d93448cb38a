"""Bags of the shapes other tools write (issue 20): metadata.yaml versions 4 to 8 over MCAP and
sqlite3 storage, an MCAP without rosbag2 metadata as a plain mcap writer makes it (chunked or
not, lz4 or none), types that are not installed, a non-ROS encoding; and the recorded QoS.

Every fixture is made here, in the formats as rosbag2's sources define them (rosbag2_storage
yaml.hpp and qos.cpp, rosbag2_storage_sqlite3 sqlite_storage.cpp, rosbag2_storage_mcap
mcap_storage.cpp; jazzy): each bag replays every message exactly, or play refuses it in one line.
"""
import sqlite3

import pytest
import yaml

pytest.importorskip("rclpy")
import rclpy  # noqa: E402
from mcap.writer import CompressionType, Writer as McapWriter  # noqa: E402
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy  # noqa: E402
from rclpy.serialization import serialize_message  # noqa: E402

from pipeline_tools import close, make_node  # noqa: E402
from rostools import ros_context, spin_until  # noqa: E402
from samples import TOPICS, sample_messages  # noqa: E402
from tti_bringup.play import Player  # noqa: E402
from tti_bringup.record import Recorder  # noqa: E402
from tti_ros.bag_qos import Qos, encode_profiles  # noqa: E402
from tti_ros.bagio import BagWriter, open_bag, project_typestore  # noqa: E402
from tti_ros.msgtypes import project_msg_dirs  # noqa: E402
from tti_ros.parameters import ParameterError  # noqa: E402

pytestmark = pytest.mark.ros
STORE = project_typestore(project_msg_dirs())


def messages(n=4):
    """(topic, type, log time ns, CDR bytes) of n messages of each project type."""
    out = []
    for k in range(n):
        for msg in sample_messages(stamp_ns=10**9 + k * 10**7, n_pixels=8):
            name = type(msg).__name__
            out.append((TOPICS[name], f"tti_msgs/msg/{name}", 10**9 + k * 10**7 + len(out), serialize_message(msg)))
    return out


def old_qos_string(depth=4):
    """offered_qos_profiles as versions 4 to 8 store them: a YAML string with rmw enum numbers."""
    return encode_profiles([Qos(history="keep_last", depth=depth, reliability="reliable", durability="transient_local")],
                           version=8)


def old_metadata(version, storage, files, msgs):
    """metadata.yaml of the given version, with exactly the fields yaml.hpp decodes for it."""
    topics = {}
    for topic, msgtype, _t, _d in msgs:
        topics.setdefault(topic, [msgtype, 0])[1] += 1
    start, end = min(m[2] for m in msgs), max(m[2] for m in msgs)
    info = {"version": version, "storage_identifier": storage, "relative_file_paths": files,
            "duration": {"nanoseconds": end - start}, "starting_time": {"nanoseconds_since_epoch": start},
            "message_count": len(msgs), "compression_format": "", "compression_mode": "",
            "topics_with_message_count": [{"topic_metadata": {
                "name": name, "type": msgtype, "serialization_format": "cdr", "offered_qos_profiles": old_qos_string(),
                **({"type_description_hash": ""} if version >= 7 else {})}, "message_count": n}
                for name, (msgtype, n) in topics.items()]}
    if version >= 5:
        info["files"] = [{"path": files[0], "starting_time": {"nanoseconds_since_epoch": start},
                          "duration": {"nanoseconds": end - start}, "message_count": len(msgs)}]
    if version >= 6:
        info["custom_data"] = None
    if version >= 8:
        info["ros_distro"] = "humble"
    return yaml.safe_dump({"rosbag2_bagfile_information": info})


def write_sqlite(path, msgs, with_qos=True):
    """A .db3 as rosbag2_storage_sqlite3 writes it (topics and messages tables; old schemas lack
    offered_qos_profiles)."""
    db = sqlite3.connect(path)
    qos_col = ", offered_qos_profiles TEXT NOT NULL" if with_qos else ""
    db.execute(f"CREATE TABLE topics(id INTEGER PRIMARY KEY, name TEXT NOT NULL, type TEXT NOT NULL, "
               f"serialization_format TEXT NOT NULL{qos_col})")
    db.execute("CREATE TABLE messages(id INTEGER PRIMARY KEY, topic_id INTEGER NOT NULL, timestamp INTEGER NOT NULL, "
               "data BLOB NOT NULL)")
    ids = {}
    for topic, msgtype, _t, _d in msgs:
        if topic not in ids:
            ids[topic] = len(ids) + 1
            values = [ids[topic], topic, msgtype, "cdr"] + ([old_qos_string()] if with_qos else [])
            db.execute(f"INSERT INTO topics VALUES ({','.join('?' * len(values))})", values)
    db.executemany("INSERT INTO messages (topic_id, timestamp, data) VALUES (?, ?, ?)",
                   [(ids[t], stamp, data) for t, _m, stamp, data in msgs])
    db.commit()
    db.close()


def write_mcap_bag(path, msgs):
    writer = BagWriter(path, STORE)
    for topic, msgtype, stamp, data in msgs:
        writer.add_topic(topic, msgtype)
        writer.write(topic, stamp, data)
    writer.close()


def write_plain_mcap(path, msgs, compression=CompressionType.LZ4, chunked=True, encoding="cdr"):
    """An MCAP as a Go or C++ mcap writer makes it for ROS 2 data: ros2msg schemas, cdr
    messages, no rosbag2 metadata record and no offered_qos_profiles."""
    with open(path, "wb") as f:
        writer = McapWriter(f, compression=compression, use_chunking=chunked)
        writer.start(profile="ros2", library="plain-mcap-writer")
        channels = {}
        for topic, msgtype, _t, _d in msgs:
            if topic not in channels:
                text, _ = STORE.generate_msgdef(msgtype, ros_version=2)
                schema = writer.register_schema(msgtype, "ros2msg", text.encode())
                channels[topic] = writer.register_channel(topic, encoding, schema)
        for topic, _m, stamp, data in msgs:
            writer.add_message(channels[topic], stamp, data, stamp)
        writer.finish()


def replayed(bag):
    return [(m.topic, m.msgtype, m.log_time_ns, m.data) for m in open_bag(bag).messages()]


@pytest.mark.parametrize("version", [4, 5, 6, 7, 8])
@pytest.mark.parametrize("storage", ["sqlite3", "mcap"])
def test_old_metadata_versions_replay_every_message(tmp_path, version, storage):
    msgs = messages()
    bag = tmp_path / "bag"
    if storage == "mcap":
        write_mcap_bag(bag, msgs)
        name = next(bag.glob("*.mcap")).name
    else:
        bag.mkdir()
        name = "bag_0.db3"
        write_sqlite(bag / name, msgs)
    (bag / "metadata.yaml").write_text(old_metadata(version, storage, [name], msgs))
    checked = open_bag(bag)
    assert not checked.problems, checked.problems
    assert replayed(bag) == sorted(msgs, key=lambda m: m[2])
    qos = checked.topics["/uv/rings"].info.offered_qos
    assert [(q.history, q.depth, q.reliability, q.durability) for q in qos] == [("keep_last", 4, "reliable",
                                                                                 "transient_local")]


def test_sqlite_schema_without_qos_column(tmp_path):
    msgs = messages()
    bag = tmp_path / "bag"
    bag.mkdir()
    write_sqlite(bag / "bag_0.db3", msgs, with_qos=False)
    (bag / "metadata.yaml").write_text(old_metadata(5, "sqlite3", ["bag_0.db3"], msgs))
    assert replayed(bag) == sorted(msgs, key=lambda m: m[2])


@pytest.mark.parametrize("compression,chunked", [(CompressionType.LZ4, True), (CompressionType.ZSTD, True),
                                                 (CompressionType.NONE, False)], ids=["lz4", "zstd", "unchunked"])
def test_a_plain_mcap_without_rosbag2_metadata_replays(tmp_path, compression, chunked):
    msgs = messages()
    path = tmp_path / "plain.mcap"
    write_plain_mcap(path, msgs, compression, chunked)
    checked = open_bag(path)
    assert not checked.problems, checked.problems
    assert set(checked.topics) == {m[0] for m in msgs}
    assert replayed(path) == sorted(msgs, key=lambda m: m[2])
    with ros_context() as ctx:  # play offers rosbag2's default QoS where nothing was recorded
        player = make_node(Player, ctx, bag=str(path), fast=True)
        pubs = player.get_publishers_info_by_topic("/uv/rings")
        assert [p.qos_profile.reliability for p in pubs] == [ReliabilityPolicy.RELIABLE]
        close([player])


def refusal(ctx, **params):
    with pytest.raises(ParameterError) as err:
        make_node(Player, ctx, **params)
    text = str(err.value)
    assert "\n" not in text
    probe = rclpy.create_node("refusal_probe", context=ctx)
    assert "play" not in probe.get_node_names()  # a refused player leaves no node behind
    probe.destroy_node()
    return text


def test_play_refuses_in_one_line_what_it_cannot_replay(tmp_path):
    msgs = messages(2)
    json_mcap = tmp_path / "json.mcap"
    write_plain_mcap(json_mcap, msgs, encoding="json")
    good = tmp_path / "good"
    write_mcap_bag(good, msgs)
    with ros_context() as ctx:
        assert "json encoding" in refusal(ctx, bag=str(json_mcap))
        assert "not in the bag" in refusal(ctx, bag=str(good), topics=["/nonexistent"])
        assert "does not exist" in refusal(ctx, bag=str(tmp_path / "nothing"))


def test_a_bag_of_only_unknown_types_is_refused_in_one_line(tmp_path):
    from rosbags.typesys import get_types_from_msg
    store = project_typestore(project_msg_dirs())
    store.register(get_types_from_msg("int32 value", "fake_msgs/msg/Thing"))
    bag = tmp_path / "fake"
    writer = BagWriter(bag, store)
    writer.add_topic("/fake", "fake_msgs/msg/Thing")
    for k in range(3):
        writer.write("/fake", 10**9 + k, store.serialize_cdr(store.types["fake_msgs/msg/Thing"](value=k),
                                                             "fake_msgs/msg/Thing"))
    writer.close()
    with ros_context() as ctx:
        text = refusal(ctx, bag=str(bag))
    assert "nothing this play can replay" in text and "fake_msgs/msg/Thing not installed" in text


def test_recorder_records_each_publishers_qos_and_play_offers_it(tmp_path):
    """A transient_local publisher and a second, volatile one on another topic: one entry per
    publisher, durability and reliability as offered; play offers them back (transient_local
    included, so a late subscriber still gets the last message), and a recorded depth is kept."""
    from std_msgs.msg import String
    bag = tmp_path / "qos"
    with ros_context() as ctx:
        source = rclpy.create_node("qos_source", context=ctx)
        latched = source.create_publisher(String, "/latched", QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL))
        lossy = [source.create_publisher(String, "/lossy", QoSProfile(depth=5, reliability=ReliabilityPolicy.BEST_EFFORT))
                 for _ in range(2)]
        rec = make_node(Recorder, ctx, output=str(bag), topics=["/latched", "/lossy"])
        assert spin_until(lambda: latched.get_subscription_count() and lossy[0].get_subscription_count(), [source, rec])
        latched.publish(String(data="state"))
        for pub in lossy:
            pub.publish(String(data="x"))
        spin_until(lambda: sum(rec.bag.counts.values()) >= 2, [source, rec], timeout_s=10)
        close([rec, source])
    info = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    topics = {t["topic_metadata"]["name"]: t["topic_metadata"] for t in info["topics_with_message_count"]}
    assert [(q["reliability"], q["durability"]) for q in topics["/latched"]["offered_qos_profiles"]] == [
        ("reliable", "transient_local")]
    assert [(q["reliability"], q["durability"]) for q in topics["/lossy"]["offered_qos_profiles"]] == [
        ("best_effort", "volatile")] * 2
    checked = open_bag(bag)
    assert checked.topics["/latched"].info.offered_qos[0].durability == "transient_local"
    with ros_context() as ctx:
        player = make_node(Player, ctx, bag=str(bag), fast=True)
        (pub,) = player.get_publishers_info_by_topic("/latched")
        assert pub.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL
        assert pub.qos_profile.reliability == ReliabilityPolicy.RELIABLE
        assert all(p.qos_profile.reliability == ReliabilityPolicy.BEST_EFFORT
                   for p in player.get_publishers_info_by_topic("/lossy"))
        close([player])
    assert Player._qos([Qos(history="keep_last", depth=7)]).depth == 7  # a recorded depth is honoured


def test_mcap_metadata_is_rosbag2s(tmp_path):
    """The embedded "rosbag2" metadata record and channel metadata as rosbag2_storage_mcap writes them."""
    from mcap.reader import make_reader
    bag = tmp_path / "bag"
    write_mcap_bag(bag, messages(2))
    with open(next(bag.glob("*.mcap")), "rb") as f:
        reader = make_reader(f)
        header = reader.get_header()
        (record,) = [m for m in reader.iter_metadata() if m.name == "rosbag2"]
        summary = reader.get_summary()
    assert header.profile == "ros2"
    embedded = yaml.safe_load(record.metadata["serialized_metadata"])
    assert embedded["ros_distro"] == "jazzy" and embedded["version"] == 9
    assert embedded == yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    for channel in summary.channels.values():
        assert set(channel.metadata) == {"offered_qos_profiles", "topic_type_hash"}
        assert channel.metadata["topic_type_hash"].startswith("RIHS01_")
    assert all(c.compression == "zstd" for c in summary.chunk_indexes)
