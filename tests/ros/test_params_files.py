"""ROS parameters files (share/<package>/config/<node>.params.yaml) and scenario files
(share/tti_sensor_sim/scenarios/): each works where it belongs, through this rclpy's
`--params-file`, and a file of either kind in the other's place, or a parameters file with a
name the node does not have, stops the node with one line and exit code 2.
"""
import os
import signal
import subprocess
from pathlib import Path

import pytest
import yaml

pytest.importorskip("rclpy")
import rclpy  # noqa: E402
from ament_index_python.packages import get_package_share_directory  # noqa: E402

from rostools import executable, ros_context, spawn, spin_until, stop  # noqa: E402
from tti_bringup import params_files  # noqa: E402
from tti_bringup.pipeline import default_scenario_file  # noqa: E402
from tti_ros.parameters import declare_parameters  # noqa: E402

pytestmark = pytest.mark.ros
BAGS = Path(__file__).resolve().parents[2] / "bags"
TABLES = params_files.node_tables()


def installed(package: str, executable_name: str) -> Path:
    return Path(get_package_share_directory(package)) / "config" / params_files.file_name(executable_name)


def test_params_files_are_current_and_installed():
    stale = [str(p) for p, text in params_files.expected_files().items() if not p.is_file() or p.read_text() != text]
    assert not stale, f"regenerate with: python -m tti_bringup.params_files ({stale})"
    for package, name in TABLES:
        assert installed(package, name).read_text() == params_files.expected_files()[
            params_files.REPOSITORY / package / "config" / params_files.file_name(name)]


def required_values(name: str, tmp_path: Path) -> dict:
    """What a node cannot start without (its file leaves them empty): a new bag, a bag to play."""
    return {"record": {"output": str(tmp_path / "new_bag")}, "play": {"bag": str(BAGS / "ring_level")}}.get(name, {})


@pytest.mark.parametrize("package,name", list(TABLES), ids=lambda v: v)
def test_params_file_sets_every_parameter_through_rcl(package, name, tmp_path):
    """rcl parses the installed file; the node declares every value of it, of the same type; a
    changed value in a copy reaches the node."""
    data = yaml.safe_load(installed(package, name).read_text())
    values = data["/**"]["ros__parameters"]
    assert list(values) == [row.name for row in TABLES[(package, name)]]
    values.update(required_values(name, tmp_path))
    changed = next((row for row in TABLES[(package, name)] if isinstance(row.default, float) and row.high is not None
                    and row.default < row.high), None)
    if changed is not None:
        values[changed.name] = (changed.default + changed.high) / 2 if changed.high < 1e6 else changed.default + 1.0
    copy = tmp_path / "copy.params.yaml"
    copy.write_text(yaml.safe_dump(data))
    with ros_context() as ctx:
        node = rclpy.create_node(name, context=ctx, cli_args=["--ros-args", "--params-file", str(copy)])
        got = vars(declare_parameters(node, TABLES[(package, name)]))
        node.destroy_node()
    assert got == values
    assert all(type(got[k]) is type(v) for k, v in values.items())


@pytest.mark.parametrize("package,name,extra", [
    ("tti_estimator", "aoa_rings", []),
    ("tti_sensor_sim", "uv_imager", ["-p", "wait_for_subscribers:=1", "-p", "wait_timeout_s:=600.0"]),
])
def test_node_starts_with_its_installed_params_file(package, name, extra):
    """The node comes up with its file (and stops cleanly on SIGINT). It runs under a name of its
    own: a node of the same name that an earlier test stopped may linger in the DDS graph until its
    lease runs out, and SIGINT sent to a process still importing is not a clean stop."""
    own_name = f"{name}_{os.getpid()}"
    proc = spawn(package, name, "--params-file", str(installed(package, name)), *extra, "-r", f"__node:={own_name}")
    with ros_context() as ctx:
        probe = rclpy.create_node("probe", context=ctx)
        seen = spin_until(lambda: own_name in probe.get_node_names() or proc.poll() is not None, [probe])
        probe.destroy_node()
    code, _, err = stop(proc, signal.SIGINT)
    assert seen and code == 0, err


def run_refused(package: str, name: str, *ros_args: str) -> str:
    """Run the executable, expect exit code 2 and one line on stderr; return the line."""
    proc = subprocess.run([str(executable(package, name)), "--ros-args", *ros_args], capture_output=True, text=True,
                          timeout=60, env=dict(os.environ))
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert proc.returncode == 2 and len(lines) == 1, proc.stderr
    return lines[0]


def test_scenario_file_as_params_file_is_refused_in_one_line():
    line = run_refused("tti_sensor_sim", "uv_imager", "--params-file", default_scenario_file())
    assert "scenario file" in line and f"-p scenario_file:={default_scenario_file()}" in line
    assert "Traceback" not in line and "ros__parameters" not in line.split(":", 1)[0]


def test_params_file_with_an_unknown_key_is_refused_in_one_line(tmp_path):
    bad = tmp_path / "typo.params.yaml"
    bad.write_text("/**:\n  ros__parameters:\n    frames_per_bin: 10\n    ring_radius_deg: [2.5, 14.0, 45.0]\n")
    line = run_refused("tti_estimator", "aoa_rings", "--params-file", str(bad))
    assert "aoa_rings has no parameter 'ring_radius_deg'" in line and "ring_radii_deg" in line


def test_another_nodes_params_file_is_refused_in_one_line():
    line = run_refused("tti_estimator", "aoa_rings", "--params-file", str(installed("tti_estimator", "param_match")))
    assert "aoa_rings has no parameter" in line and "'method'" in line


def test_params_file_as_scenario_file_is_refused_in_one_line():
    params = installed("tti_sensor_sim", "uv_imager")
    line = run_refused("tti_sensor_sim", "uv_imager", "-p", f"scenario_file:={params}")
    assert "ROS parameters file" in line and f"--params-file {params}" in line


def test_pipeline_refuses_a_params_file_as_scenario_in_one_line():
    params = installed("tti_sensor_sim", "uv_imager")
    proc = subprocess.run([str(executable("tti_bringup", "pipeline")), "--scenario", str(params)],
                          capture_output=True, text=True, timeout=60, env=dict(os.environ))
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert proc.returncode == 2 and len(lines) == 1 and "ROS parameters file" in lines[0], proc.stderr


def test_a_file_that_is_not_yaml_is_refused_in_one_line(tmp_path):
    bad = tmp_path / "broken.yaml"
    bad.write_text("/**:\n  ros__parameters: [unclosed\n")
    line = run_refused("tti_estimator", "aoa_rings", "--params-file", str(bad))
    assert "cannot read it" in line


def test_the_scenario_files_are_installed_apart_from_the_params_files():
    share = Path(get_package_share_directory("tti_sensor_sim"))
    assert Path(default_scenario_file()) == share / "scenarios" / "default_engagement.yaml"
    assert sorted(p.name for p in (share / "config").iterdir()) == ["uv_imager.params.yaml"]
    assert "not a ROS parameters file" in Path(default_scenario_file()).read_text()
