"""What the launch files in tti_bringup/launch/ start, taken from the runner's own table.

The launch files hold no list of nodes: each calls `launch_description(kind)` here, and the nodes,
parameters and remappings come from `tti_bringup.pipeline.node_specs`, the table
`ros2 run tti_bringup pipeline --processes` runs, so the two cannot drift. `launch_nodes` is
the part without `launch`: the launch arguments in, (namespace, node specs) out, as the runner
turns its command line into them; tests call it where `launch` is not installed.

`launch_description` wraps the specs into launch and launch_ros actions, per the Jazzy sources
(ros2/launch 3.4, launch_ros 0.26): DeclareLaunchArgument(name, default_value=, description=,
choices=), OpaqueFunction(function=) reading context.launch_configurations, GroupAction with
PushRosNamespace for the namespace, Node(package=, executable=, name=, parameters=[dict],
remappings=[(from, to)], arguments=, output=, on_exit=), and TimerAction + Shutdown to end the
launch DRAIN_S after the node whose end is the run's end, as the runner does.
"""
from __future__ import annotations

import os
import time

from tti_bringup.pipeline import DRAIN_S, REAL_TIME_ESTIMATORS, NodeSpec, default_scenario_file, estimator_names, \
    node_specs
from tti_core.physics.scenario import load_scenario
from tti_ros.topics import check_namespace

_COMMON = {
    "namespace": ("", "ROS namespace of every node and topic, e.g. pod1 (topics /pod1/uv/frame, ...)"),
    "scenario": ("", "scenario file: a flat YAML of engagement keys (default: share/tti_sensor_sim/scenarios/"
                     "default_engagement.yaml); not a ROS parameters file"),
    "fast": ("false", "true: as fast as the nodes compute, sim time on /clock; false: real time"),
}
#: The arguments of each launch file: name -> (default, description).
ARGUMENTS = {
    "pipeline": {**_COMMON,
                 "estimators": ("none", "comma list of estimators (tti_bringup.pipeline.ESTIMATORS), or none"),
                 "record": ("", "record every project topic into this new bag directory ('' records nothing)")},
    "demo": {**_COMMON,
             "estimators": (",".join(REAL_TIME_ESTIMATORS), "comma list of estimators (add fusion_exact: "
                            "joint/continuous_exact; curve_fit_profile: eq. 4.12's profile likelihood)"),
             "out": ("", "output directory: bag/, estimates.csv, estimates.png (default bags/demo/<date-time>)")},
}
CHOICES = {"fast": ["true", "false"]}
MONITOR = "demo_monitor"


def launch_nodes(kind: str, values: dict[str, str]) -> tuple[str, list[NodeSpec]]:
    """(namespace, node specs) of a launch file for the launch argument values (defaults filled
    in): the nodes of `pipeline --processes` (one process each), for the demo with the monitor
    first. ValueError, in one line, for a namespace, scenario or estimator that is refused."""
    values = {name: values.get(name, default) for name, (default, _) in ARGUMENTS[kind].items()}
    namespace = check_namespace(values["namespace"])
    scenario_file = values["scenario"] or default_scenario_file()
    scenario = load_scenario(scenario_file)
    estimators = estimator_names(values["estimators"])
    fast = values["fast"] == "true"
    if kind == "pipeline":
        return namespace, node_specs(scenario, fast, values["record"] or None, estimators, processes=True,
                                     namespace=namespace)
    out = values["out"] or os.path.join("bags", "demo", time.strftime("%Y%m%d-%H%M%S"))
    monitor = NodeSpec("tti_bringup", "demo", "tti_bringup.demo:Monitor", MONITOR, arguments=(
        "--monitor", "--out", out, "--estimators", ",".join(estimators) or "none", "--scenario", scenario_file,
        *(("--fast",) if fast else ())))
    return namespace, [monitor] + node_specs(scenario, fast, os.path.join(out, "bag"), estimators, processes=True,
                                             namespace=namespace)


def node_action_kwargs(spec: NodeSpec) -> dict:
    """The keyword arguments of launch_ros.actions.Node for one spec."""
    return {"package": spec.package, "executable": spec.executable, "name": spec.name,
            "parameters": [dict(spec.params)] if spec.params else None,
            "remappings": list(spec.remaps.items()) or None,
            "arguments": list(spec.arguments) or None, "output": "screen"}


def ends_the_run(kind: str, spec: NodeSpec) -> bool:
    """The node whose exit ends the launch: the imager (the engagement is over), for the demo the
    monitor (every estimator has caught up with the truth)."""
    return spec.name == (MONITOR if kind == "demo" else "uv_imager")


def launch_description(kind: str):
    """The LaunchDescription of tti_bringup/launch/<kind>.launch.py."""
    from launch import LaunchDescription
    from launch.actions import DeclareLaunchArgument, GroupAction, OpaqueFunction, Shutdown, TimerAction
    from launch_ros.actions import Node, PushRosNamespace

    def nodes(context):
        namespace, specs = launch_nodes(kind, dict(context.launch_configurations))
        actions = []
        for spec in specs:
            kwargs = node_action_kwargs(spec)
            if ends_the_run(kind, spec):
                kwargs["on_exit"] = [TimerAction(period=DRAIN_S, actions=[Shutdown(reason=f"{spec.name} finished")])]
            actions.append(Node(**{k: v for k, v in kwargs.items() if v is not None}))
        return [GroupAction([PushRosNamespace(namespace), *actions])] if namespace != "/" else actions

    arguments = [DeclareLaunchArgument(name, default_value=default, description=text,
                                       **({"choices": CHOICES[name]} if name in CHOICES else {}))
                 for name, (default, text) in ARGUMENTS[kind].items()]
    return LaunchDescription([*arguments, OpaqueFunction(function=nodes)])
