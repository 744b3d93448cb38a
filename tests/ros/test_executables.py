"""Each installed executable starts a real node, shows in the ROS graph, and stops on SIGINT.

Also: a refused parameter stops a node at start-up with one line and exit code 2, and the
test session's ROS_DOMAIN_ID keeps other runs' traffic out.
"""
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("rclpy")
import rclpy  # noqa: E402
from ament_index_python.packages import get_package_prefix  # noqa: E402

from rostools import executable, proc_status, ros_context, spawn, spin_until, stop  # noqa: E402

pytestmark = pytest.mark.ros

PROJECT_PACKAGES = ("tti_sensor_sim", "tti_estimator", "tti_bringup")

#: Command-line tools that are not one node (offline bag tools; runners of many nodes): tested
#: where their job is.
OFFLINE_TOOLS = {("tti_bringup", "bag_info"), ("tti_bringup", "bag_recover"), ("tti_bringup", "pipeline"),
                 ("tti_bringup", "demo"), ("tti_bringup", "reference_bags")}


def start_arguments(tmp_path):
    """(package, executable) -> (node name, --ros-args list, plain args)."""
    return {
        ("tti_bringup", "record"): ("record", ["-p", f"output:={tmp_path / 'bag'}"], ()),
        ("tti_bringup", "echo"): ("echo", [], ("/rosout", "--timeout", "30")),
        ("tti_bringup", "play"): ("play", ["-p", f"bag:={REFERENCE_BAG}", "-p", "start_delay_s:=30.0"], ()),
        ("tti_estimator", "curve_fit"): ("curve_fit", ["-p", "method:=thesis"], ()),
        ("tti_estimator", "param_match"): ("param_match", ["-p", "method:=thesis"], ()),
        ("tti_estimator", "aoa_rings"): ("aoa_rings", [], ()),
        ("tti_estimator", "fusion"): ("fusion", [], ()),
        ("tti_estimator", "tracker"): ("tracker", [], ()),
        ("tti_sensor_sim", "uv_imager"): ("uv_imager", ["-p", "wait_for_subscribers:=1", "-p", "wait_timeout_s:=600.0"], ()),
    }


def installed_executables():
    found = []
    for package in PROJECT_PACKAGES:
        try:
            lib = os.path.join(get_package_prefix(package), "lib", package)
        except Exception:  # noqa: BLE001 - package not built yet
            continue
        found += [(package, name) for name in sorted(os.listdir(lib)) if os.access(os.path.join(lib, name), os.X_OK)]
    return found


def test_every_executable_has_a_start_test(tmp_path):
    missing = set(installed_executables()) - set(start_arguments(tmp_path)) - OFFLINE_TOOLS
    assert not missing, f"executables without a start/stop test: {sorted(missing)}"


#: A bag with messages for play to open (an empty one it refuses: it would replay nothing).
REFERENCE_BAG = Path(__file__).resolve().parents[2] / "bags" / "ring_level"


@pytest.mark.parametrize("package,name", [e for e in installed_executables()
                                          if e not in OFFLINE_TOOLS], ids=lambda v: v)
def test_starts_is_visible_and_stops_on_sigint(package, name, tmp_path):
    node_name, ros_args, args = start_arguments(tmp_path)[(package, name)]
    proc = spawn(package, name, *ros_args, args=args)
    with ros_context() as ctx:
        probe = rclpy.create_node("probe", context=ctx)
        seen = spin_until(lambda: node_name in probe.get_node_names() or proc.poll() is not None, [probe])
        visible = node_name in probe.get_node_names()
        probe.destroy_node()
    code, _, err = stop(proc, signal.SIGINT)
    assert seen and visible, f"{package}/{name} never appeared in the graph:\n{err}"
    assert code == 0, f"{package}/{name} exited {code} on SIGINT:\n{err}"


def _children(pid: int) -> set[int]:
    """The live child processes of pid (from /proc)."""
    out = set()
    for entry in os.listdir("/proc"):
        try:
            if entry.isdigit() and open(f"/proc/{entry}/stat").read().rsplit(")", 1)[1].split()[1] == str(pid):
                out.add(int(entry))
        except OSError:
            continue
    return out


def _is_worker(pid: int) -> bool:
    """Whether pid is a multiprocessing worker (not its resource tracker, which ignores signals too)."""
    try:
        return "spawn_main" in open(f"/proc/{pid}/cmdline").read()
    except OSError:
        return False


def _ignores_stop_signals(pid: int) -> bool:
    """Whether pid ignores SIGINT and SIGTERM (the SigIgn mask in /proc)."""
    ignored = proc_status(pid, "SigIgn")
    return ignored is not None and all(int(ignored, 16) >> (sig - 1) & 1 for sig in (signal.SIGINT, signal.SIGTERM))


@pytest.mark.parametrize("name, method, sig", [("fusion", "joint/continuous_exact", signal.SIGINT),
                                               ("fusion", "joint/continuous_exact", signal.SIGTERM),
                                               ("curve_fit", "continuous", signal.SIGINT)])
def test_a_worker_method_stops_cleanly_with_its_worker_process(name, method, sig):
    """fusion's joint/continuous_exact and curve_fit's continuous method start a worker process;
    once it is up, a stop signal to the whole process group (as Ctrl-C sends) ends both, exit 0,
    no traceback."""
    proc = spawn("tti_estimator", name, "-p", f"method:={method}", start_new_session=True)
    with ros_context() as ctx:
        probe = rclpy.create_node("probe", context=ctx)
        assert spin_until(lambda: name in probe.get_node_names() or proc.poll() is not None, [probe])
        assert spin_until(lambda: any(_is_worker(c) and _ignores_stop_signals(c) for c in _children(proc.pid))
                          or proc.poll() is not None, [probe])  # the worker is up (its initializer ran)
        probe.destroy_node()
    workers = {c for c in _children(proc.pid) if _is_worker(c)}
    os.killpg(proc.pid, sig)  # the group: the worker gets the signal too, and must leave it to the node
    code, _, err = stop(proc, sig)
    assert code == 0 and "Traceback" not in err, err
    assert workers and not any(os.path.exists(f"/proc/{c}") for c in workers), "the worker outlived the node"


@pytest.mark.parametrize("package, name, params, words", [
    ("tti_bringup", "record", ["output:={existing}"], ("output", "exists already")),
    # 12.6 km is beyond ATM 1's scattering table (5 km visibility): refused at start, not in the first frame
    ("tti_sensor_sim", "uv_imager", ["atmosphere:=1", "velocity_mps:=20.0", "start_range_m:=12600.0"],
     ("start_range_m", "10000 m")),
])
def test_refused_parameter_exits_with_one_line(tmp_path, package, name, params, words):
    existing = tmp_path / "exists"
    existing.mkdir()
    args = [a for p in params for a in ("-p", p.format(existing=existing))]
    proc = subprocess.run([str(executable(package, name)), "--ros-args", *args],
                          capture_output=True, text=True, timeout=30, env=dict(os.environ))
    assert proc.returncode == 2
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and all(w in lines[0] for w in words), proc.stderr


PUBLISHER = """
import sys, rclpy
from std_msgs.msg import String
rclpy.init()
node = rclpy.create_node('other_run')
pub = node.create_publisher(String, '/isolation_probe', 10)
node.create_timer(0.05, lambda: pub.publish(String(data='x')))
rclpy.spin(node)
"""


def test_session_domain_keeps_other_runs_out():
    """A publisher on another domain id is invisible; the same publisher on ours is seen."""
    import domain_coordinator
    ours = os.environ["ROS_DOMAIN_ID"]
    with domain_coordinator.domain_id() as other:
        assert str(other) != ours
        results = {}
        for label, domain in (("other", str(other)), ("ours", ours)):
            env = dict(os.environ, ROS_DOMAIN_ID=domain)
            proc = subprocess.Popen([sys.executable, "-c", PUBLISHER], env=env, stderr=subprocess.PIPE, text=True)
            with ros_context() as ctx:
                node = rclpy.create_node("listener", context=ctx)
                results[label] = spin_until(lambda: "other_run" in node.get_node_names(), [node],
                                            timeout_s=3.0 if label == "other" else 15.0)
                node.destroy_node()
            stop(proc)
    assert results == {"other": False, "ours": True}


def test_sigint_ends_a_canonical_set_build_at_once(tmp_path):
    """param_match building its canonical set (35 to 90 s) into a new file stops on SIGINT within
    seconds, exit 0, no traceback, and leaves no set behind (issue 25: it ran on until killed)."""
    import time

    target = tmp_path / "new_set.npz"
    proc = spawn("tti_estimator", "param_match", "-p", "method:=poisson", "-p", f"canonical_set_path:={target}")
    with ros_context() as ctx:
        probe = rclpy.create_node("probe", context=ctx)
        assert spin_until(lambda: "param_match" in probe.get_node_names() or proc.poll() is not None, [probe],
                          timeout_s=60)
        probe.destroy_node()
    time.sleep(2.0)  # well into the build (the node joins the graph before it starts)
    assert proc.poll() is None, proc.communicate()[1]
    sent = time.monotonic()
    code, _, err = stop(proc, signal.SIGINT, timeout_s=20)
    assert code == 0 and "Traceback" not in err, err
    assert time.monotonic() - sent < 5.0, f"{time.monotonic() - sent:.1f} s after SIGINT"
    assert "rebuilding" in err and not target.exists()
