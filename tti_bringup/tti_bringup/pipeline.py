"""pipeline: start the simulator, the ring node, estimators and the recorder with one command.

    ros2 run tti_bringup pipeline --scenario engagement.yaml --record bags/run1
    ros2 run tti_bringup pipeline --fast --estimators param_match,curve_fit --record bags/run2
    ros2 run tti_bringup pipeline --processes            # one process per node, like a launch file
    ros2 run tti_bringup pipeline --namespace /pod1      # topics /pod1/uv/frame, /pod1/tti/...

By default every node runs in this one process on one executor (nothing can be dropped, and
`--fast` runs the engagement as fast as the nodes compute); with --processes each node is its
own process started from install/<package>/lib/<package>/ exactly as `ros2 run` would, and
the simulator paces itself on uv/window. Either way the run ends when the engagement does
(after a short drain so the last estimates go out), or on Ctrl-C, and the bag is closed.
`node_specs` is the one table of nodes, parameters and remappings: the runner's, and the launch
files' (tti_bringup/launch/, through tti_bringup.launch_table).

Nothing starts before every option is checked: a bad option, scenario, namespace or --record
directory (existing, or where no directory can be made) is one line and exit 2. With --processes
a node that exits on its own with an error (a refused parameter) stops the run at once, with its
exit code, and the nodes are stopped in the order the data flow (simulator, ring node,
estimators, tracker, recorder), so that each consumer takes everything its producers published
before it stops.
"""
from __future__ import annotations

import argparse
import importlib
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from dataclasses import dataclass, field, replace

from ament_index_python.packages import get_package_prefix, get_package_share_directory

from tti_core.estimators import registry
from tti_core.physics.scenario import Scenario, load_scenario, scenario_from_mapping
from tti_ros import topics
from tti_ros.parameters import yaml_scalar


@dataclass(frozen=True)
class NodeSpec:
    """One node of the pipeline: where it is installed, its name, parameters, remappings (relative
    names, so that they hold in any namespace) and command-line arguments before --ros-args."""

    package: str
    executable: str
    node_class: str  # module:Class, for composition in one process
    name: str
    params: dict = field(default_factory=dict)
    remaps: dict = field(default_factory=dict)
    arguments: tuple = ()

    def ros_args(self, namespace: str = "/") -> list[str]:
        """--ros-args for the node: name, namespace, remappings and parameters (typed as YAML)."""
        args = ["--ros-args", "-r", f"__node:={self.name}"]
        if namespace != "/":
            args += ["-r", f"__ns:={namespace}"]
        for old, new in self.remaps.items():
            args += ["-r", f"{old}:={new}"]
        for key, value in self.params.items():
            args += ["-p", f"{key}:={yaml_scalar(value)}"]
        return args


#: The node that runs each estimator family: executable, module:Class, and whether its method
#: parameter takes the variant ("continuous") or the whole method name ("joint/continuous").
FAMILY_NODES = {
    "param_match": ("param_match", "tti_estimator.param_match:ParamMatchNode", True),
    "curve_fit": ("curve_fit", "tti_estimator.curve_fit:CurveFitNode", True),
    "joint": ("fusion", "tti_estimator.fusion:FusionNode", False),
}


def estimator_spec(entry: registry.Entry) -> NodeSpec:
    """The node of a registry entry, named by its pipeline name and publishing on
    tti/<pipeline name>/...: its family's default under the node's own name and topics, any
    other method remapped to its own topics."""
    executable, node_class, takes_variant = FAMILY_NODES[entry.family]
    params = {"method": entry.variant if takes_variant else entry.method}
    remaps = {} if entry.pipeline_name == executable else \
        dict(zip(topics.estimator_topics([executable]), topics.estimator_topics([entry.pipeline_name])))
    return NodeSpec("tti_estimator", executable, node_class, entry.pipeline_name, params, remaps)


#: The estimators a pipeline can run, by pipeline name (tti_core.estimators.registry), and the
#: tracker. Each name is also its topic family: the improved variants publish on the topics of
#: docs/design.md 3 (tti/param_match/..., tti/curve_fit/..., tti/fusion/...: the atmosphere
#: continuous), the preset-only ones on tti/<family>_presets/..., the thesis variants on
#: tti/<family>_thesis/..., curve_fit_hybrid (the thesis's proposal 5.5) on tti/curve_fit_hybrid/...
ESTIMATORS = {name: estimator_spec(entry) for name, entry in registry.BY_PIPELINE_NAME.items()}
ESTIMATORS["track"] = NodeSpec("tti_estimator", "tracker", "tti_estimator.tracker:TrackerNode", "tracker")
#: The demo's and the reference bags' default estimators: all but the registry's optional ones
#: (fusion_exact, about a second a window, would make a --fast run or a replay last about a
#: second a window; curve_fit_profile is the fit that curve_fit's continuous method replaced as
#: the node's default).
REAL_TIME_ESTIMATORS = [name for name in ESTIMATORS
                        if name not in registry.BY_PIPELINE_NAME or not registry.BY_PIPELINE_NAME[name].optional]


#: The nodes whose estimators may run in a worker process (the every_window parameter).
WORKER_NODES = ("param_match", "curve_fit", "fusion")


def every_window(spec: NodeSpec) -> NodeSpec:
    """spec with every window estimated, in order, where its node has a worker (--fast runs and
    replays: what they publish must not depend on the machine's speed)."""
    if spec.executable not in WORKER_NODES:
        return spec
    return replace(spec, params={**spec.params, "every_window": True})


#: After the engagement ends, the nodes run this much longer so that the last estimates go out [s].
DRAIN_S = 1.5


def default_scenario_file() -> str:
    """The default engagement of the demo: a scenario file (not a ROS parameters file)."""
    return os.path.join(get_package_share_directory("tti_sensor_sim"), "scenarios", "default_engagement.yaml")


def node_specs(scenario: Scenario, fast: bool, record_dir: str | None, estimators: list[str],
               processes: bool, record_topics: list[str] | None = None, namespace: str = "/") -> list[NodeSpec]:
    """The pipeline's nodes, consumers first so that they are listening when frames start.
    The recorder takes every project topic, or record_topics, resolved in namespace (the names
    the bag records)."""
    specs = []
    if record_dir:
        wanted = record_topics or topics.project_topics(ESTIMATORS)
        params = {"output": record_dir, "use_sim_time": fast, "topics": [topics.resolve(t, namespace) for t in wanted]}
        specs.append(NodeSpec("tti_bringup", "record", "tti_bringup.record:Recorder", "record", params))
    specs += [every_window(ESTIMATORS[name]) if fast else ESTIMATORS[name] for name in estimators]
    specs.append(NodeSpec("tti_estimator", "aoa_rings", "tti_estimator.aoa_rings:AoaRingsNode", "aoa_rings"))
    sim_params = {**scenario.to_dict(), "realtime": not fast, "wait_for_subscribers": 1 + bool(record_dir),
                  "start_delay_s": 0.5, "max_frames_ahead": 10 if processes else 0}
    specs.append(NodeSpec("tti_sensor_sim", "uv_imager", "tti_sensor_sim.uv_imager:UvImagerNode", "uv_imager",
                          sim_params))
    return specs


def make_node(spec: NodeSpec, namespace: str = "/"):
    """Instantiate the node class of spec in this process (rclpy already initialised)."""
    module, cls = spec.node_class.split(":")
    return getattr(importlib.import_module(module), cls)(cli_args=spec.ros_args(namespace), use_global_arguments=False)


def run_composed(specs: list[NodeSpec], extra_nodes=(), drain_s: float = DRAIN_S, namespace: str = "/") -> int:
    """All nodes in this process on one executor, until the simulator finishes (+ drain) or a signal."""
    from tti_ros.node_main import run

    return run(lambda: [make_node(s, namespace) for s in specs] + [make() for make in extra_nodes], drain_s=drain_s)


#: The order run_processes stops the nodes in: the data flow, producers first.
STOP_ORDER = ("uv_imager", "aoa_rings", "param_match", "curve_fit", "fusion", "tracker", "record")


def stop_rank(spec: NodeSpec) -> int:
    """Where spec's node stops in STOP_ORDER: an estimator only after the ring node, the tracker only
    after the estimators (it stopped before them, and a lagging fusion node's last estimate reached
    the recorder but not the tracker: issue 25 item 7), the recorder (and any other node) last."""
    return STOP_ORDER.index(spec.executable) if spec.executable in STOP_ORDER else len(STOP_ORDER)


def run_processes(specs: list[NodeSpec], drain_s: float = DRAIN_S, namespace: str = "/") -> int:
    """One process per node; stop them all once the simulator exits (or on SIGINT / SIGTERM, or
    when another node exits with an error: its code is the run's)."""
    procs = []
    stopping = []
    handler = lambda *_: stopping.append(True)  # noqa: E731
    previous = {sig: signal.signal(sig, handler) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        for spec in specs:
            exe = os.path.join(get_package_prefix(spec.package), "lib", spec.package, spec.executable)
            procs.append((spec, subprocess.Popen([exe, *spec.arguments, *spec.ros_args(namespace)])))
        sim = procs[-1][1]
        failed = None
        while sim.poll() is None and not stopping and failed is None:
            time.sleep(0.1)
            failed = next((proc for _, proc in procs[:-1] if proc.poll() not in (None, 0)), None)
        if not stopping and failed is None:
            time.sleep(drain_s)
        codes = [] if failed is None else [failed.returncode]
        for _, proc in sorted(procs, key=lambda item: stop_rank(item[0])):
            if proc.poll() is None:
                proc.send_signal(signal.SIGINT)
            try:
                codes.append(proc.wait(timeout=20))
            except subprocess.TimeoutExpired:
                proc.kill()
                codes.append(proc.wait())
        return max(codes, default=0)
    finally:
        for sig, old in previous.items():
            signal.signal(sig, old)


def refuse(message: str) -> SystemExit:
    """Print message as the one line of a refused command line; the SystemExit (code 2) to raise."""
    print(message, file=sys.stderr)
    return SystemExit(2)


class OneLineParser(argparse.ArgumentParser):
    """argparse whose refusals are one line and exit 2 (argparse's own prints the usage first)."""

    def error(self, message: str):
        raise refuse(f"{self.prog}: {message} (--help lists the options)")


def parse_overrides(pairs: list[str]) -> dict:
    """--set key=value pairs as scenario overrides (values parsed as YAML scalars)."""
    import yaml
    out = {}
    for pair in pairs:
        key, sep, value = pair.partition("=")
        if not sep or not key:
            raise refuse(f"pipeline: --set {pair!r}: expected key=value")
        try:
            out[key] = yaml.safe_load(value)
        except yaml.YAMLError as err:
            raise refuse(f"pipeline: --set {pair!r}: the value is not YAML ({' '.join(str(err).split())})") from None
    return out


def check_new_directory(option: str, path: str, prog: str = "pipeline") -> str:
    """path if a new directory can be made there (it does not exist; its nearest existing parent is
    a directory this process can create in: tried, then removed), else SystemExit(2) with one line."""
    where = Path(path).expanduser()
    if not path or where.exists():
        raise refuse(f"{prog}: {option} {path!r}: " + ("give a directory for the new bag" if not path else
                                                        "exists already: a bag is written into a new directory"))
    parent = where.parent
    while not parent.exists():
        parent = parent.parent
    try:
        os.rmdir(tempfile.mkdtemp(dir=parent))
    except OSError as err:
        raise refuse(f"{prog}: {option} {path!r}: no directory can be made in {parent} ({err.strerror})") from None
    return path


def argument_parser(prog: str, description: str, default_estimators: str, processes: bool = True) -> argparse.ArgumentParser:
    parser = OneLineParser(prog=prog, description=description)
    parser.add_argument("--scenario", default="", help="scenario file (flat YAML of engagement keys; default: "
                        "share/tti_sensor_sim/scenarios/default_engagement.yaml)")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                        help="override one scenario key, e.g. --set seed=3 (repeatable)")
    parser.add_argument("--fast", action="store_true", help="as fast as possible (sim time on /clock), not real time")
    parser.add_argument("--estimators", default=default_estimators,
                        help=f"comma list of {', '.join(ESTIMATORS)}, or none")
    parser.add_argument("--namespace", default="/", help="ROS namespace of every node and topic, e.g. /pod1")
    if processes:
        parser.add_argument("--processes", action="store_true", help="one process per node instead of one process")
    return parser


def checked_namespace(prog: str, namespace: str) -> str:
    """The namespace made absolute, or one line and exit 2 when ROS refuses it."""
    try:
        return topics.check_namespace(namespace)
    except ValueError as err:
        raise refuse(f"{prog}: {err}") from None


def estimator_names(text: str) -> list[str]:
    """The estimators of a comma list ('none' or '' for none); ValueError naming unknown ones."""
    names = [n for n in text.split(",") if n and n != "none"]
    unknown = [n for n in names if n not in ESTIMATORS]
    if unknown:
        raise ValueError(f"unknown estimator(s) {', '.join(unknown)}; choose from {', '.join(ESTIMATORS)}")
    return names


def selected_estimators(text: str) -> list[str]:
    try:
        return estimator_names(text)
    except ValueError as err:
        raise refuse(f"pipeline: {err}") from None


def resolve_scenario(path: str, overrides: dict) -> Scenario:
    """The scenario file (default: the package's) with --set overrides; refused before any node starts."""
    try:
        return scenario_from_mapping(overrides, load_scenario(path or default_scenario_file()))
    except (ValueError, OSError) as err:
        raise refuse(f"pipeline: {' '.join(str(err).split())}") from None


def main(args=None) -> int:
    parser = argument_parser("pipeline", "Simulator, ring node, estimators and recorder, with one command.", "none")
    parser.add_argument("--record", default=None, help="record every project topic into this new bag directory")
    opts = parser.parse_args(sys.argv[1:] if args is None else args)
    namespace = checked_namespace("pipeline", opts.namespace)
    overrides = parse_overrides(opts.set)
    if opts.record is not None:
        check_new_directory("--record", opts.record)
    specs = node_specs(resolve_scenario(opts.scenario, overrides), opts.fast, opts.record or None,
                       selected_estimators(opts.estimators), opts.processes, namespace=namespace)
    if opts.processes:
        return run_processes(specs, namespace=namespace)
    return run_composed(specs, namespace=namespace)


if __name__ == "__main__":
    raise SystemExit(main())
