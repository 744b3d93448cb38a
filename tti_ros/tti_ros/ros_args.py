"""A node's ROS command line checked before rcl reads it, so that a wrong namespace or a wrong
parameters file stops the node with one line naming the problem (exit 2), not an RCLError
traceback (docs/design.md 9).

Two kinds of YAML file are easy to mix up:
- a ROS parameters file (`--ros-args --params-file FILE`): node names (wildcards allowed) down to
  `ros__parameters`, e.g. share/tti_estimator/config/aoa_rings.params.yaml;
- a scenario file (`-p scenario_file:=FILE`, `pipeline --scenario FILE`): a flat mapping of
  engagement keys, e.g. share/tti_sensor_sim/scenarios/default_engagement.yaml.
rcl refuses the second as the first with "Cannot have a value before ros__parameters";
here the refusal says which kind of file it is and where it goes.
"""
from __future__ import annotations

from pathlib import Path
from typing import Sequence

import yaml

from tti_core.physics.scenario import KEYS as SCENARIO_KEYS
from tti_ros.topics import check_namespace

PARAMS_KEY = "ros__parameters"


class ArgumentError(ValueError):
    """A ROS argument that the node refuses before it starts; str() is the one-line reason."""


def ros_arguments(argv: Sequence[str]) -> list[str]:
    """The tokens inside the --ros-args ... [--] sections of argv, as rcl reads them."""
    out, inside = [], False
    for token in argv:
        if token == "--ros-args":
            inside = True
        elif token == "--" and inside:
            inside = False
        elif inside:
            out.append(token)
    return out


def check_ros_args(argv: Sequence[str]) -> None:
    """Raise ArgumentError for a namespace remap ROS refuses or a file that is no parameters file."""
    tokens = ros_arguments(argv)
    for flag, value in zip(tokens, tokens[1:] + [""]):
        if flag in ("-r", "--remap") and value.split(":=", 1)[0] in ("__ns", "__namespace"):
            check_namespace_remap(value.split(":=", 1)[1])
        elif flag == "--params-file":
            check_params_file(value)


def check_namespace_remap(namespace: str) -> None:
    """`-r __ns:=X`: rcl takes an absolute namespace only, of the characters ROS allows."""
    if not namespace.startswith("/"):
        raise ArgumentError(f"-r __ns:={namespace}: a namespace remap must be absolute (write __ns:=/{namespace})")
    try:
        check_namespace(namespace)
    except ValueError as err:
        raise ArgumentError(f"-r __ns:={namespace}: {err}") from None


def check_params_file(path: str) -> None:
    """A ROS parameters file: every top-level entry a node name (or namespace) leading to ros__parameters."""
    try:
        data = yaml.safe_load(Path(path).read_text())
    except (OSError, yaml.YAMLError) as err:
        raise ArgumentError(f"--params-file {path}: cannot read it ({str(err).splitlines()[0]})") from None
    if not isinstance(data, dict) or not data:
        raise ArgumentError(f"--params-file {path}: not a ROS parameters file (expected <node name>: "
                            f"{{{PARAMS_KEY}: {{name: value}}}})")
    scalars = _values_before_parameters(data)
    if scalars and set(scalars) <= set(SCENARIO_KEYS):
        raise ArgumentError(f"--params-file {path}: this is a scenario file ({', '.join(scalars[:3])}, ...), not a "
                            f"ROS parameters file: give it as -p scenario_file:={path}, or use "
                            "share/tti_sensor_sim/config/uv_imager.params.yaml")
    if scalars:
        raise ArgumentError(f"--params-file {path}: not a ROS parameters file: '{scalars[0]}' has a value before "
                            f"any {PARAMS_KEY} (expected <node name>: {{{PARAMS_KEY}: {{name: value}}}})")


def _values_before_parameters(mapping: dict) -> list[str]:
    """Keys of mapping (and of nested node or namespace levels) whose values are not reached
    through ros__parameters: what rcl's parser refuses."""
    found = []
    for key, value in mapping.items():
        if key == PARAMS_KEY:
            continue
        if isinstance(value, dict):
            found += _values_before_parameters(value)
        else:
            found.append(str(key))
    return found
