"""The bag tools' bad input as a user meets it (issue 25 item 6): each refused in one line with
exit code 2 (bad parameters) or 1 (an unreadable bag), never a traceback; and play's
skip_damaged replays exactly the intact part of a damaged bag and says what it skipped."""
import shutil
import subprocess
from pathlib import Path

import pytest

pytest.importorskip("rclpy")
import rclpy  # noqa: E402

from pipeline_tools import close, make_node  # noqa: E402
from rostools import executable, ros_context, spawn, spin_until, stop  # noqa: E402
from samples import sample_messages  # noqa: E402
from tti_bringup.play import Player  # noqa: E402
from tti_msgs.msg import RingSums  # noqa: E402
from tti_ros.bagio import open_bag  # noqa: E402

pytestmark = pytest.mark.ros
BAG = Path(__file__).resolve().parents[2] / "bags" / "ring_level"


def complaint_lines(err: str) -> list[str]:
    """The lines of stderr that are not ordinary info logs."""
    return [line for line in err.splitlines() if line.strip() and not line.startswith("[INFO]")]


def assert_one_line(code, err, want_code):
    assert "Traceback" not in err, err
    assert code == want_code, err
    assert len(complaint_lines(err)) == 1, err


def run_tool(name, *args):
    proc = subprocess.run([str(executable("tti_bringup", name)), *args], capture_output=True, text=True, timeout=120)
    return proc.returncode, proc.stdout, proc.stderr


@pytest.fixture
def cut_bag(tmp_path):
    """bags/ring_level cut in the middle of its MCAP file (metadata.yaml kept)."""
    bag = tmp_path / "cut"
    shutil.copytree(BAG, bag)
    mcap = next(bag.glob("*.mcap"))
    mcap.write_bytes(mcap.read_bytes()[:mcap.stat().st_size // 2])
    return bag


@pytest.mark.parametrize("param", ["topics:=[]", "topics:=[bad topic!]", "output:=/proc/x"])
def test_record_refuses_bad_parameters(tmp_path, param):
    proc = spawn("tti_bringup", "record", "-p", f"output:={tmp_path / 'bag'}", "-p", param)
    proc.wait(timeout=60)
    _, err = proc.communicate()
    assert_one_line(proc.returncode, err, 2)
    assert not (tmp_path / "bag").exists()


@pytest.mark.parametrize("params,needle", [(["topics:=[/nonexistent]"], "not in the bag"),
                                           (["topics:=[/uv/rings]", "rate:=0.0"], "rate")])
def test_play_refuses_bad_parameters(params, needle):
    proc = spawn("tti_bringup", "play", "-p", f"bag:={BAG}", *[a for p in params for a in ("-p", p)])
    proc.wait(timeout=60)
    _, err = proc.communicate()
    assert_one_line(proc.returncode, err, 2)
    assert needle in err


def test_play_refuses_a_damaged_bag_in_one_line(cut_bag):
    proc = spawn("tti_bringup", "play", "-p", f"bag:={cut_bag}")
    proc.wait(timeout=60)
    _, err = proc.communicate()
    assert_one_line(proc.returncode, err, 2)
    assert "cannot be replayed exactly" in err and "skip_damaged" in err


def test_skip_damaged_replays_exactly_the_intact_part(cut_bag):
    intact = open_bag(cut_bag)
    want = [m.data for m in intact.messages(["/uv/window"], skip_damaged=True)]
    assert 0 < len(want) < open_bag(BAG).topics["/uv/window"].found
    got = []
    with ros_context() as ctx:
        probe = rclpy.create_node("collector", context=ctx)
        probe.create_subscription(RingSums, "/uv/window", lambda m: got.append(m), 1000, raw=True)
        player = make_node(Player, ctx, bag=str(cut_bag), topics=["/uv/window"], fast=True, skip_damaged=True,
                           start_delay_s=0.5)
        assert spin_until(lambda: player.finished and len(got) >= len(want), [probe, player], timeout_s=60)
        report = player._report()
        close([player, probe])
    assert got == want  # the intact messages, each once, unaltered, in order
    assert "skipped" in report and f"replay done: {len(want)} messages" in report


def test_echo_refuses_bad_options():
    msg = next(m for m in sample_messages() if isinstance(m, RingSums))
    with ros_context() as ctx:
        node = rclpy.create_node("echo_source", context=ctx)
        pub = node.create_publisher(RingSums, "/uv/rings", 10)
        node.create_timer(0.05, lambda: pub.publish(msg))
        for args in (("--field", "no.such.field"), ("--count", "-1"), ("--truncate-length", "-5")):
            proc = spawn("tti_bringup", "echo", args=("/uv/rings", *args, "--timeout", "30"))
            spin_until(lambda: proc.poll() is not None, [node], timeout_s=40)
            code, _, err = stop(proc)
            assert_one_line(code, err, 2)
        node.destroy_node()


def test_bag_recover_refuses_an_existing_output_directory(cut_bag, tmp_path):
    existing = tmp_path / "exists"
    existing.mkdir()
    code, _, err = run_tool("bag_recover", str(cut_bag), str(existing))
    assert_one_line(code, err, 2)
    assert not any(existing.iterdir())


def test_bag_recover_reports_what_it_kept_and_lost(cut_bag, tmp_path):
    code, out, err = run_tool("bag_recover", str(cut_bag), str(tmp_path / "new"))
    assert code == 0, err
    recovered = open_bag(tmp_path / "new")
    assert not recovered.problems and f"recovered {recovered.found()} messages" in out
    assert "runs past the end of the file" in out


def test_bag_info_reports_damage_and_unreadable_paths(cut_bag, tmp_path):
    code, out, _ = run_tool("bag_info", str(BAG))
    assert code == 0 and "Problems" not in out
    code, out, _ = run_tool("bag_info", str(cut_bag))
    assert code == 1 and "Problems (" in out and "Where metadata.yaml differs from the files" in out
    code, out, err = run_tool("bag_info", str(tmp_path / "nothing"))
    assert_one_line(code, err, 1)
