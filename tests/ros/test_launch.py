"""The launch files start the runner's nodes, with the runner's parameters and remappings.

`launch` and `launch_ros` are not installable here, so the launch files are evaluated with
stand-ins of the Jazzy API (launch_stubs.py: the real constructor signatures) and their nodes
compared with `tti_bringup.pipeline.node_specs`, the table `pipeline --processes` runs. The demo
topology is then run from that evaluation as launch_ros would run it (one process per node, the
parameters in a params file as launch_ros writes it, the namespace pushed, the end on the
monitor's exit), and with the real `launch` wherever it is installed.
"""
import importlib.util
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

pytest.importorskip("rclpy")
import rclpy  # noqa: E402
from ament_index_python.packages import get_package_share_directory  # noqa: E402

import launch_stubs  # noqa: E402
from rostools import executable, ros_context, start, stop  # noqa: E402
from tti_bringup import launch_table  # noqa: E402
from tti_bringup.pipeline import DRAIN_S, REAL_TIME_ESTIMATORS, default_scenario_file, node_specs  # noqa: E402
from tti_core.physics.scenario import load_scenario  # noqa: E402
from tti_ros.bagio import bag_topics  # noqa: E402

pytestmark = pytest.mark.ros
LAUNCH_DIR = Path(__file__).resolve().parents[2] / "tti_bringup" / "launch"
#: A short engagement every estimator estimates (the full_image reference bag's: 3 s, 32 x 32 pixels).
SMALL_SCENARIO = {"intensity_mw_sr": 150.0, "velocity_mps": 600.0, "start_range_m": 2100.0, "duration_s": 2.995,
                  "azimuth_deg": 25.0, "elevation_deg": -15.0, "seed": 21}


def real_launch_installed() -> bool:
    """The ROS launch packages, not PyPI's unrelated `launch`."""
    try:
        import launch
        import launch_ros.actions  # noqa: F401
    except ImportError:
        return False
    return hasattr(launch, "LaunchDescription")


def evaluated(kind: str, arguments: dict, directory: Path = LAUNCH_DIR):
    """(declared arguments, [(namespace, Node)]) of <kind>.launch.py for the arguments."""
    path = directory / f"{kind}.launch.py"
    with launch_stubs.installed():
        spec = importlib.util.spec_from_file_location(f"launch_file_{kind}", path)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        description = module.generate_launch_description()
        nodes = launch_stubs.nodes_of(launch_stubs.evaluate(description, arguments))
    declared = {e.name: e.default_value for e in description.entities
                if isinstance(e, launch_stubs.DeclareLaunchArgument)}
    return declared, nodes


def node_fields(node) -> tuple:
    return (node.package, node.executable, node.name, dict((node.parameters or [{}])[0]),
            dict(node.remappings or []), tuple(node.arguments or ()))


def spec_fields(spec) -> tuple:
    return spec.package, spec.executable, spec.name, dict(spec.params), dict(spec.remaps), tuple(spec.arguments)


def monitor_fields(out: str, estimators: list[str], fast: bool = False, scenario: str = "") -> tuple:
    args = ("--monitor", "--out", out, "--estimators", ",".join(estimators), "--scenario",
            scenario or default_scenario_file()) + (("--fast",) if fast else ())
    return "tti_bringup", "demo", "demo_monitor", {}, {}, args


DEFAULT = load_scenario(default_scenario_file())
CASES = {
    "pipeline defaults": ("pipeline", {}, "/", [spec_fields(s) for s in node_specs(DEFAULT, False, None, [], True)]),
    "pipeline in a namespace": (
        "pipeline", {"namespace": "pod1", "estimators": "param_match,curve_fit_thesis,track", "fast": "true",
                     "record": "bags/run1"}, "/pod1",
        [spec_fields(s) for s in node_specs(DEFAULT, True, "bags/run1", ["param_match", "curve_fit_thesis", "track"],
                                            True, namespace="/pod1")]),
    "demo": ("demo", {"out": "bags/demo/x", "namespace": "/pod2"}, "/pod2",
             [monitor_fields("bags/demo/x", REAL_TIME_ESTIMATORS)] + [spec_fields(s) for s in node_specs(
                 DEFAULT, False, "bags/demo/x/bag", REAL_TIME_ESTIMATORS, True, namespace="/pod2")]),
}


@pytest.mark.parametrize("case", CASES)
def test_launch_nodes_are_the_runners(case):
    kind, arguments, namespace, expected = CASES[case]
    declared, nodes = evaluated(kind, arguments)
    assert declared == {name: default for name, (default, _) in launch_table.ARGUMENTS[kind].items()}
    assert [node_fields(n) for _, n in nodes] == expected
    assert {ns for ns, _ in nodes} == {namespace}
    ending = [n for _, n in nodes if "on_exit" in n.extra]
    assert [n.name for n in ending] == ["demo_monitor" if kind == "demo" else "uv_imager"]
    timer = ending[0].extra["on_exit"][0]
    assert timer.period == DRAIN_S and isinstance(timer.actions[0], launch_stubs.Shutdown)
    assert all(n.extra.get("output") == "screen" for _, n in nodes)


def test_installed_launch_files_are_the_sources():
    share = Path(get_package_share_directory("tti_bringup")) / "launch"
    for kind in launch_table.ARGUMENTS:
        assert (share / f"{kind}.launch.py").read_text() == (LAUNCH_DIR / f"{kind}.launch.py").read_text()
        assert evaluated(kind, {}, share)[1], kind


def params_file_of(executable: str) -> str:
    return str(Path(get_package_share_directory("tti_estimator")) / "config" / f"{executable}.params.yaml")


@pytest.mark.parametrize("arguments, words", [
    ({"namespace": "pod-1"}, ("namespace 'pod-1'", "alphanumerics")),
    ({"estimators": "param_match,nope"}, ("unknown estimator", "nope")),
    ({"scenario": params_file_of("aoa_rings")}, ("ROS parameters file", "--params-file")),
], ids=["namespace", "estimator", "params file as scenario"])
def test_refused_launch_argument_names_the_problem(arguments, words):
    with pytest.raises(ValueError) as refused:
        evaluated("pipeline", arguments)
    assert all(w in str(refused.value) for w in words) and "\n" not in str(refused.value), str(refused.value)


def launch_params_file(tmp_path: Path, namespace: str, node) -> str | None:
    """The parameters file launch_ros writes from a Node's dict (actions/node.py,
    _create_params_file_from_dict: the fully qualified node name, or /** when the node's
    namespace is unspecified; yaml.dump, block style)."""
    if not node.parameters:
        return None
    key = f"{namespace}/{node.name}" if namespace != "/" else "/**"
    path = tmp_path / f"launch_params_{node.name}.yaml"
    path.write_text(yaml.dump({key: {"ros__parameters": dict(node.parameters[0])}}, default_flow_style=False))
    return str(path)


@pytest.mark.parametrize("case", ["pipeline defaults", "pipeline in a namespace"])
def test_launch_parameters_reach_a_node_as_the_runners_do(case, tmp_path):
    """The same values, of the same types, by launch's params file as by the runner's -p."""
    kind, arguments, namespace, _ = CASES[case]
    _, nodes = evaluated(kind, arguments)
    specs = {s.name: s for s in launch_table.launch_nodes(kind, arguments)[1]}
    with ros_context() as ctx:
        for ns, node in nodes:
            if not node.parameters:
                continue
            by_launch = rclpy.create_node("x", context=ctx, use_global_arguments=False, cli_args=launch_stubs.command_line(
                ns, node, "", launch_params_file(tmp_path, ns, node))[1:])
            by_runner = rclpy.create_node("x", context=ctx, use_global_arguments=False,
                                          cli_args=specs[node.name].ros_args(ns))
            got = {k: (type(p.value), p.value) for k, p in by_launch._parameter_overrides.items()}
            assert got == {k: (type(p.value), p.value) for k, p in by_runner._parameter_overrides.items()}
            assert got and (by_launch.get_fully_qualified_name() == by_runner.get_fully_qualified_name())
            by_launch.destroy_node()
            by_runner.destroy_node()


def small_scenario_file(tmp_path: Path) -> str:
    path = tmp_path / "small_engagement.yaml"
    path.write_text(yaml.safe_dump(SMALL_SCENARIO))
    return str(path)


def run_as_launch(nodes, tmp_path: Path, ending: str, timeout_s: float = 240.0) -> dict[str, tuple[int, str]]:
    """Start every Node as launch_ros would, wait for the one that ends the run, DRAIN_S later
    SIGINT the rest (launch's Shutdown); return name -> (exit code, stderr)."""
    procs = {}
    for ns, node in nodes:
        cmd = launch_stubs.command_line(ns, node, str(executable(node.package, node.executable)),
                                        launch_params_file(tmp_path, ns, node))
        procs[node.name] = start(cmd)
    try:
        procs[ending].wait(timeout=timeout_s)
    except subprocess.TimeoutExpired:
        pass
    time.sleep(DRAIN_S)
    results = {}
    for name, proc in procs.items():
        code, out, err = stop(proc, signal.SIGINT, timeout_s=30)
        results[name] = (code, out, err)
    return results


def test_demo_launch_topology_runs_one_process_per_node(tmp_path):
    """demo.launch.py in a namespace, as fast as possible: every node its own process, the monitor
    printing and writing the estimates, the recorder writing the namespace's topics."""
    out = tmp_path / "demo"
    _, nodes = evaluated("demo", {"namespace": "pod1", "fast": "true", "out": str(out),
                                  "estimators": "param_match,curve_fit", "scenario": small_scenario_file(tmp_path)})
    results = run_as_launch(nodes, tmp_path, "demo_monitor")
    assert all(code == 0 for code, _, _ in results.values()), {n: r[2][-1500:] for n, r in results.items() if r[0]}
    rows = [line.split(",") for line in (out / "estimates.csv").read_text().splitlines()[1:]]
    families = {r[1] for r in rows if r[3] == "True"}
    # on failure, every node's stderr too: a CI run once had the monitor see no curve_fit estimate
    # in its 60 s, cause not found (the worker's build, a lost window, or a deaf link)
    assert families == {"param_match", "curve_fit"}, (results["demo_monitor"][1][-2000:],
                                                      {n: r[2][-1200:] for n, r in results.items()})
    assert (out / "estimates.png").stat().st_size > 0
    recorded = bag_topics(out / "bag")
    assert {"/pod1/uv/frame", "/pod1/uv/window", "/pod1/tti/param_match/estimate"} <= set(recorded)
    assert not [t for t in recorded if t.startswith(("/uv", "/tti"))], sorted(recorded)


LAUNCH_RUNNER = """
import sys
from launch import LaunchService
from launch.actions import IncludeLaunchDescription
from launch.launch_description_sources import PythonLaunchDescriptionSource
service = LaunchService()
service.include_launch_description(IncludeLaunchDescription(
    PythonLaunchDescriptionSource(sys.argv[1]), launch_arguments=[tuple(a.split(':=', 1)) for a in sys.argv[2:]]))
sys.exit(service.run())
"""


@pytest.mark.skipif(not real_launch_installed(), reason="ROS 2 launch / launch_ros not installed (not on PyPI)")
def test_pipeline_launch_file_runs_under_real_launch(tmp_path):
    bag = tmp_path / "bag"
    path = Path(get_package_share_directory("tti_bringup")) / "launch" / "pipeline.launch.py"
    proc = subprocess.run([sys.executable, "-c", LAUNCH_RUNNER, str(path), "namespace:=pod1", "fast:=true",
                           f"record:={bag}", f"scenario:={small_scenario_file(tmp_path)}"],
                          capture_output=True, text=True, timeout=240, env=dict(os.environ))
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert {"/pod1/uv/frame", "/pod1/uv/window", "/pod1/tti/truth"} <= set(bag_topics(bag))
