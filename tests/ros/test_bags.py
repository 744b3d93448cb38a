"""Bags: record real topics, read them back with two independent readers, survive SIGTERM,
and echo every project message type from a live topic.

Readers: rosbags' AnyReader and, independently, the mcap library with mcap-ros2-support,
both decoding from the schemas embedded in the bag only.
"""
import array
import math
import signal
from pathlib import Path

import numpy as np
import pytest
import yaml

pytest.importorskip("rclpy")
import rclpy  # noqa: E402
from mcap.reader import make_reader  # noqa: E402
from mcap_ros2.decoder import DecoderFactory  # noqa: E402
from rosbags.highlevel import AnyReader  # noqa: E402

from rostools import ros_context, spawn, spin_until, stop  # noqa: E402
from samples import TOPICS, sample_messages  # noqa: E402

pytestmark = pytest.mark.ros
N_EACH = 5


def plain(value):
    """Nested plain Python (dicts, lists, numbers) of an rclpy, rosbags or mcap_ros2 message."""
    if hasattr(value, "get_fields_and_field_types"):
        return {k: plain(getattr(value, k)) for k in value.get_fields_and_field_types()}
    if hasattr(value, "__dataclass_fields__"):
        return {k: plain(getattr(value, k)) for k in value.__dataclass_fields__
                if k != "__msgtype__" and not k.isupper()}  # rosbags lists constants as fields
    if hasattr(value, "__slots__") and not isinstance(value, (int, float, str)):
        return {k: plain(getattr(value, k)) for k in value.__slots__}
    if isinstance(value, (list, tuple, np.ndarray, array.array, bytes, bytearray)):
        return [plain(v) for v in (value.tolist() if isinstance(value, np.ndarray) else value)]
    if isinstance(value, (np.integer, np.floating, np.bool_)):
        return value.item()
    if isinstance(value, float) and math.isinf(value):
        return value
    return value


def expected_messages():
    """(topic, stamp_ns, plain message) for N_EACH messages per type, stamps 1 ms apart."""
    out = []
    for k in range(N_EACH):
        stamp = 1_000_000_000 + k * 1_000_000
        for msg in sample_messages(stamp_ns=stamp, n_pixels=16):
            out.append((TOPICS[type(msg).__name__], stamp, msg))
    return out


def record_samples(path, stop_signal=signal.SIGINT, keep_publishing=False):
    """Record the sample messages on their topics with the recorder process; stop it with stop_signal."""
    proc = spawn("tti_bringup", "record", "-p", f"output:={path}")
    msgs = expected_messages()
    with ros_context() as ctx:
        node = rclpy.create_node("sample_publisher", context=ctx)
        types = {topic: type(m) for topic, _, m in msgs}
        pubs = {topic: node.create_publisher(cls, topic, 100) for topic, cls in types.items()}
        subscribed = lambda: all(p.get_subscription_count() > 0 for p in pubs.values())  # noqa: E731
        assert spin_until(subscribed, [node], timeout_s=30), "recorder never subscribed"
        for topic, _, msg in msgs:
            pubs[topic].publish(msg)
        for pub in pubs.values():
            pub.wait_for_all_acked(rclpy.duration.Duration(seconds=10))
        if keep_publishing:  # SIGTERM lands while messages still arrive
            node.create_timer(0.002, lambda: pubs["/uv/rings"].publish(msgs[1][2]))
            spin_until(lambda: False, [node], timeout_s=0.3)
            proc.send_signal(stop_signal)
            spin_until(lambda: proc.poll() is not None, [node], timeout_s=10)
        node.destroy_node()
    code, _, err = stop(proc, stop_signal)
    assert code == 0, err
    return msgs


def by_topic(items):
    grouped = {}
    for topic, stamp, value in items:
        grouped.setdefault(topic, []).append((stamp, value))
    return grouped


def read_rosbags(path):
    items = []
    with AnyReader([path]) as reader:
        for conn, _log_ns, raw in reader.messages():
            msg = reader.deserialize(raw, conn.msgtype)
            items.append((conn.topic, msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec, plain(msg)))
    return items


def read_mcap(path):
    items = []
    (mcap_file,) = path.glob("*.mcap")
    with open(mcap_file, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _schema, channel, _message, msg in reader.iter_decoded_messages():
            items.append((channel.topic, msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec, plain(msg)))
    return items


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    path = tmp_path_factory.mktemp("rec") / "bag"
    return path, record_samples(path)


@pytest.mark.parametrize("reader", [read_rosbags, read_mcap], ids=["rosbags", "mcap"])
def test_every_message_stamp_and_field_reads_back(recorded, reader):
    path, sent = recorded
    got = by_topic(reader(path))
    want = by_topic((t, s, plain(m)) for t, s, m in sent)
    for topic, items in want.items():
        assert got.get(topic) == items, topic  # same messages, same order, every field


def test_metadata_is_rosbag2_jazzy_mcap(recorded):
    """Every field rosbag2 (Jazzy) decodes from a version 9 metadata.yaml, with its type.

    The field list follows rosbag2_storage/yaml.hpp (ros2/rosbag2) and a metadata.yaml written
    by `ros2 bag record` on Jazzy (offered_qos_profiles a list, custom_data ~, ros_distro jazzy);
    the type hashes must be the RIHS01 that rosidl generated for the installed interfaces.
    """
    import json
    from ament_index_python.packages import get_package_share_directory
    path, _ = recorded
    info = yaml.safe_load((path / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert info["version"] == 9 and info["storage_identifier"] == "mcap" and info["ros_distro"] == "jazzy"
    assert isinstance(info["duration"]["nanoseconds"], int)
    assert isinstance(info["starting_time"]["nanoseconds_since_epoch"], int)
    assert info["message_count"] == sum(t["message_count"] for t in info["topics_with_message_count"])
    assert info["custom_data"] in (None, {})
    assert info["compression_format"] == "" and info["compression_mode"] == ""  # MCAP compresses chunks itself
    assert [f["path"] for f in info["files"]] == info["relative_file_paths"]
    assert all(set(f) == {"path", "starting_time", "duration", "message_count"} for f in info["files"])
    topics = {t["topic_metadata"]["name"]: t for t in info["topics_with_message_count"]}
    share = Path(get_package_share_directory("tti_msgs")) / "msg"
    for type_name, topic in TOPICS.items():
        meta = topics[topic]["topic_metadata"]
        assert topics[topic]["message_count"] == N_EACH and meta["type"] == f"tti_msgs/msg/{type_name}"
        rosidl_hash = json.loads((share / f"{type_name}.json").read_text())["type_hashes"][0]["hash_string"]
        assert meta["serialization_format"] == "cdr" and meta["type_description_hash"] == rosidl_hash
        (qos,) = meta["offered_qos_profiles"]  # one publisher, one entry
        assert list(qos) == ["history", "depth", "reliability", "durability", "deadline", "lifespan", "liveliness",
                             "liveliness_lease_duration", "avoid_ros_namespace_conventions"]
        # as discovery reports a remote publisher, and rosbag2 records it: history and depth unknown
        assert qos["reliability"] == "reliable" and qos["durability"] == "volatile"
        assert qos["history"] == "unknown" and qos["depth"] == 0
    assert (path / info["relative_file_paths"][0]).is_file()


def test_chunks_are_compressed(recorded):
    path, _ = recorded
    (mcap_file,) = path.glob("*.mcap")
    with open(mcap_file, "rb") as f:
        summary = make_reader(f).get_summary()
    assert summary.chunk_indexes and all(c.compression == "zstd" for c in summary.chunk_indexes)


def test_sigterm_mid_run_leaves_a_bag_both_readers_open(tmp_path):
    path = tmp_path / "bag"
    record_samples(path, stop_signal=signal.SIGTERM, keep_publishing=True)
    from_rosbags, from_mcap = read_rosbags(path), read_mcap(path)
    assert len(from_rosbags) == len(from_mcap) >= N_EACH * len(TOPICS)


@pytest.mark.parametrize("type_name", list(TOPICS))
def test_echo_prints_a_live_message_of_each_type(type_name):
    msg = next(m for m in sample_messages(n_pixels=8) if type(m).__name__ == type_name)
    topic = TOPICS[type_name]
    with ros_context() as ctx:
        node = rclpy.create_node("echo_source", context=ctx)
        pub = node.create_publisher(type(msg), topic, 10)
        node.create_timer(0.05, lambda: pub.publish(msg))
        proc = spawn("tti_bringup", "echo", args=(topic, "--once", "--truncate-length", "100000"))
        spin_until(lambda: proc.poll() is not None, [node], timeout_s=30)
        node.destroy_node()
    code, out, err = stop(proc)
    assert code == 0, err
    docs = [d for d in yaml.safe_load_all(out) if d is not None]
    assert len(docs) == 1
    assert docs[0] == plain(msg)


def wait_until_file_settles(path, quiet_s=1.0, timeout_s=30.0):
    """Wait until path has not grown for quiet_s (or timeout_s passes)."""
    import time
    deadline, size, since = time.monotonic() + timeout_s, -1, time.monotonic()
    while time.monotonic() < deadline:
        now_size = path.stat().st_size
        if now_size != size:
            size, since = now_size, time.monotonic()
        elif time.monotonic() - since >= quiet_s:
            return
        time.sleep(0.05)


def test_sigkill_leaves_completed_chunks_that_recover(tmp_path):
    """Chunks reach the file every chunk_period_s (and at 1 MiB): a recorder killed after the last
    frame was written loses nothing, and bag_recover rewrites all 40 frames as a complete bag."""
    from tti_ros.bagio import recover_bag

    path = tmp_path / "killed"
    proc = spawn("tti_bringup", "record", "-p", f"output:={path}", "-p", "topics:=[/uv/frame]")
    frames = [sample_messages(stamp_ns=10**9 + k * 10**7, n_pixels=128)[0] for k in range(40)]
    with ros_context() as ctx:
        node = rclpy.create_node("frame_source", context=ctx)
        pub = node.create_publisher(type(frames[0]), "/uv/frame", 100)
        assert spin_until(lambda: pub.get_subscription_count() > 0, [node], timeout_s=30)
        for msg in frames:
            pub.publish(msg)
        pub.wait_for_all_acked(rclpy.duration.Duration(seconds=10))
        node.destroy_node()
    wait_until_file_settles(next(path.glob("*.mcap")))  # the recorder has written what it got
    proc.kill()
    proc.communicate()
    assert not (path / "metadata.yaml").exists()
    result = recover_bag(path, tmp_path / "recovered")
    assert result.counts == {"/uv/frame": 40} and not result.lost
    got = read_rosbags(tmp_path / "recovered")
    assert got == read_mcap(tmp_path / "recovered")
    assert got == [("/uv/frame", 10**9 + k * 10**7, plain(m)) for k, m in enumerate(frames)]


def test_bag_info_summarizes_like_ros2_bag_info(recorded):
    from tti_bringup.bag_info import describe
    path, _ = recorded
    text = describe(path)
    assert "Storage id:        mcap" in text and "ROS Distro:        jazzy" in text
    for topic in TOPICS.values():
        assert f"Topic: {topic} |" in text and f"Count: {N_EACH} |" in text
