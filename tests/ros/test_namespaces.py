"""Namespaces: every topic name is relative, so two sensor suites run side by side, each in its
own namespace, and neither sees the other's frames; frame_id is a parameter carried from the
frames to the estimates; a namespace ROS refuses stops a node or a runner with one line, exit 2.
"""
import math
import os
import subprocess

import pytest

pytest.importorskip("rclpy")
import rclpy  # noqa: E402
from rclpy.serialization import deserialize_message  # noqa: E402

from pipeline_tools import close, make_node, params, spin_nodes  # noqa: E402
from rostools import SPAWNED, executable, ros_context, spawn, stop  # noqa: E402
from tti_core.physics.scenario import Scenario  # noqa: E402
from tti_estimator.aoa_rings import AoaRingsNode  # noqa: E402
from tti_estimator.curve_fit import CurveFitNode  # noqa: E402
from tti_msgs.msg import RingSums, TtiEstimate, UvFrame  # noqa: E402
from tti_ros.bagio import read_bag  # noqa: E402
from tti_ros.parameters import ParameterError  # noqa: E402
from tti_sensor_sim.uv_imager import UvImagerNode  # noqa: E402
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402

pytestmark = pytest.mark.ros
#: Two suites: different AOA and length, so that each one's windows tell whose frames they came from.
PODS = {"/pod1": {"azimuth_deg": 30.0, "elevation_deg": 10.0, "duration_s": 0.8, "seed": 3},
        "/pod2": {"azimuth_deg": -60.0, "elevation_deg": -20.0, "duration_s": 1.2, "seed": 4}}
COMMON = {"n_pixels": 32, "intensity_mw_sr": 300.0, "start_range_m": 1500.0}


def test_two_pipelines_in_two_namespaces_do_not_see_each_other(tmp_path):
    """Both pipelines run at once on one domain; each ring node gets its own suite's frames only:
    every frame index once, the AOA of its own engagement, nothing on the root namespace."""
    procs = {}
    for ns, values in PODS.items():
        sets = [a for k, v in {**COMMON, **values}.items() for a in ("--set", f"{k}={v}")]
        procs[ns] = subprocess.Popen([str(executable("tti_bringup", "pipeline")), "--fast", "--namespace", ns,
                                      "--record", str(tmp_path / ns.strip("/")), *sets],
                                     stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=dict(os.environ))
        SPAWNED.append(procs[ns])
    for ns, proc in procs.items():
        _, err = proc.communicate(timeout=180)
        assert proc.returncode == 0, err[-2000:]
    for ns, values in PODS.items():
        n_frames = Scenario(**COMMON, **values).n_frames
        bag = tmp_path / ns.strip("/")
        topics = {m.topic for m in read_bag(bag)}
        assert {f"{ns}/uv/frame", f"{ns}/uv/window", f"{ns}/uv/rings", f"{ns}/tti/truth"} <= topics
        assert all(t.startswith(ns + "/") or t == "/diagnostics" for t in topics), topics
        windows = [deserialize_message(m.data, RingSums) for m in read_bag(bag, [f"{ns}/uv/window"])]
        assert sorted(int(w.last_frame_index) for w in windows) == list(range(n_frames))
        found = [w for w in windows if w.status == RingSums.STATUS_OK]
        assert len(found) > n_frames // 2
        assert all(abs(math.degrees(w.aoa_azimuth_rad) - values["azimuth_deg"]) < 3.0 for w in found)
        statuses = [s for m in read_bag(bag, ["/diagnostics"]) for s in deserialize_message(m.data, DiagnosticArray).status
                    if s.name == f"{ns}/aoa_rings"]
        assert statuses and not any(kv.key in ("backwards", "frames_missed") for s in statuses for kv in s.values)


def test_frame_id_is_a_parameter_carried_to_the_estimates():
    scenario = Scenario(n_pixels=32, intensity_mw_sr=300.0, start_range_m=1500.0, duration_s=2.5, seed=5)
    sensors = [f"pod1/uv_sensor_{s}_optical" for s in ("px", "nx", "py", "ny", "pz", "nz")]
    got = {"frame": [], "images": [], "window": [], "estimate": []}
    with ros_context() as ctx:
        probe = rclpy.create_node("probe", context=ctx)
        probe.create_subscription(UvFrame, "/pod1/uv/frame", lambda m: (got["frame"].append(m.header.frame_id),
                                  got["images"].append(tuple(i.header.frame_id for i in m.images))), 400)
        probe.create_subscription(RingSums, "/pod1/uv/window", lambda m: got["window"].append(m.header.frame_id), 400)
        probe.create_subscription(TtiEstimate, "/pod1/tti/curve_fit/estimate",
                                  lambda m: got["estimate"].append(m.header.frame_id), 100)
        ns = {"context": ctx, "namespace": "/pod1"}
        # every window: the curve_fit worker is still starting when the 2.5 s engagement ends
        nodes = [probe, CurveFitNode(**ns, parameter_overrides=params(every_window=True)), AoaRingsNode(**ns),
                 UvImagerNode(**ns, parameter_overrides=params(**scenario.to_dict(), realtime=False,
                              frame_id="pod1/uv_array", sensor_frame_ids=sensors, wait_for_subscribers=2))]
        assert spin_nodes(nodes, lambda: nodes[-1].finished and len(got["estimate"]) >= 5, timeout_s=120)
        close(nodes)
    assert set(got["frame"]) == {"pod1/uv_array"} and set(got["images"]) == {tuple(sensors)}
    assert set(got["window"]) == {"pod1/uv_array"} and set(got["estimate"]) == {"pod1/uv_array"}


@pytest.mark.parametrize("values, words", [({"frame_id": "/uv_array"}, ("frame_id", "leading '/'")),
                                           ({"sensor_frame_ids": ["a", "b"]}, ("sensor_frame_ids", "six"))])
def test_bad_frame_id_is_refused(values, words):
    with ros_context() as ctx:
        with pytest.raises(ParameterError) as refused:
            make_node(UvImagerNode, ctx, **values)
    assert all(w in str(refused.value) for w in words)


@pytest.mark.parametrize("namespace, words", [("/pod-1", ("'/pod-1'", "alphanumerics")),
                                              ("pod1", ("must be absolute", "__ns:=/pod1")),
                                              ("/1pod", ("starts with a number",))])
def test_node_refuses_a_bad_namespace_in_one_line(namespace, words):
    proc = subprocess.run([str(executable("tti_estimator", "aoa_rings")), "--ros-args", "-r", f"__ns:={namespace}"],
                          capture_output=True, text=True, timeout=60, env=dict(os.environ))
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert proc.returncode == 2 and len(lines) == 1 and all(w in lines[0] for w in words), proc.stderr


@pytest.mark.parametrize("runner", ["pipeline", "demo"])
def test_runner_refuses_a_bad_namespace_in_one_line(runner):
    proc = subprocess.run([str(executable("tti_bringup", runner)), "--namespace", "/pod 1"],
                          capture_output=True, text=True, timeout=60, env=dict(os.environ))
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert proc.returncode == 2 and len(lines) == 1 and "namespace '/pod 1' refused" in lines[0], proc.stderr


def test_echo_resolves_a_relative_name_in_its_namespace():
    echo = spawn("tti_bringup", "echo", "-r", "__ns:=/pod3", args=("uv/window", "--once", "--field", "last_frame_index"))
    with ros_context() as ctx:
        node = rclpy.create_node("publisher", context=ctx, namespace="/pod3")
        pub = node.create_publisher(RingSums, "uv/window", 10)
        node.create_timer(0.05, lambda: pub.publish(RingSums(last_frame_index=7)))
        spin_nodes([node], lambda: echo.poll() is not None, timeout_s=30)
        node.destroy_node()
    code, out, err = stop(echo)
    assert code == 0 and out.split()[0] == "7", (out, err)
