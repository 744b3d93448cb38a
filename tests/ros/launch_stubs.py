"""Stand-ins for the parts of `launch` and `launch_ros` the project's launch files use, where those
packages are not installed (PyPI's `launch` is an unrelated project).

Each stand-in has the constructor signature of the Jazzy original (ros2/launch branch jazzy,
commit 09403fcebedb; ros2/launch_ros branch jazzy, commit 62c56e53e868), keyword-only where the
original is, and keeps its arguments: a launch file calling one with a keyword the real class
does not take fails here as it would under `ros2 launch`. Node also takes the keywords its bases
ExecuteProcess, ExecuteLocal and Action accept. `installed()` puts them in sys.modules.
"""
from __future__ import annotations

import sys
import types
from contextlib import contextmanager

#: Keywords launch_ros Node passes on to ExecuteProcess -> ExecuteLocal -> Action (jazzy sources).
EXECUTE_KWARGS = {"prefix", "cwd", "env", "additional_env", "shell", "sigterm_timeout", "sigkill_timeout",
                  "emulate_tty", "output", "output_format", "cached_output", "log_cmd", "on_exit", "respawn",
                  "respawn_delay", "respawn_max_retries", "condition"}


class LaunchDescription:
    def __init__(self, initial_entities=None, *, deprecated_reason=None):
        self.entities = list(initial_entities or [])


class DeclareLaunchArgument:
    def __init__(self, name, *, default_value=None, description=None, choices=None, condition=None):
        self.name, self.default_value, self.description, self.choices = name, default_value, description, choices


class OpaqueFunction:
    def __init__(self, *, function, args=None, kwargs=None, condition=None):
        self.function, self.args, self.kwargs = function, list(args or []), dict(kwargs or {})


class GroupAction:
    def __init__(self, actions, *, scoped=True, forwarding=True, launch_configurations=None, condition=None):
        self.actions = list(actions)


class TimerAction:
    def __init__(self, *, period, actions, cancel_on_shutdown=True, condition=None):
        self.period, self.actions = period, list(actions)


class Shutdown:
    def __init__(self, *, reason="reason not given", condition=None):
        self.reason = reason


class Node:
    def __init__(self, *, executable, package=None, name=None, namespace=None, exec_name=None, parameters=None,
                 remappings=None, ros_arguments=None, arguments=None, **kwargs):
        unknown = set(kwargs) - EXECUTE_KWARGS
        if unknown:
            raise TypeError(f"launch_ros Node got unexpected keyword arguments {sorted(unknown)}")
        self.executable, self.package, self.name, self.namespace = executable, package, name, namespace
        self.parameters, self.remappings, self.arguments, self.extra = parameters, remappings, arguments, kwargs


class PushRosNamespace:
    def __init__(self, namespace, *, condition=None):
        self.namespace = namespace


class LaunchContext:
    """What an OpaqueFunction's function receives: the launch configurations set by the
    DeclareLaunchArgument actions (their defaults) and the command line."""

    def __init__(self, configurations: dict):
        self.launch_configurations = dict(configurations)


@contextmanager
def installed():
    """sys.modules with launch, launch.actions, launch_ros, launch_ros.actions as these stand-ins."""
    modules = {"launch": {"LaunchDescription": LaunchDescription},
               "launch.actions": {"DeclareLaunchArgument": DeclareLaunchArgument, "GroupAction": GroupAction,
                                  "OpaqueFunction": OpaqueFunction, "Shutdown": Shutdown, "TimerAction": TimerAction},
               "launch_ros": {}, "launch_ros.actions": {"Node": Node, "PushRosNamespace": PushRosNamespace}}
    saved = {name: sys.modules.get(name) for name in modules}
    for name, members in modules.items():
        module = types.ModuleType(name)
        module.__dict__.update(members)
        sys.modules[name] = module
    try:
        yield
    finally:
        for name, module in saved.items():
            if module is None:
                sys.modules.pop(name, None)
            else:
                sys.modules[name] = module


def evaluate(description: LaunchDescription, arguments: dict) -> list:
    """The actions the description's OpaqueFunction returns, for the command-line arguments given
    (the declared defaults for the rest), as launch would evaluate them."""
    defaults = {e.name: e.default_value for e in description.entities if isinstance(e, DeclareLaunchArgument)}
    context = LaunchContext({**defaults, **arguments})
    actions = []
    for entity in description.entities:
        if isinstance(entity, OpaqueFunction):
            actions += entity.function(context, *entity.args, **entity.kwargs) or []
    return actions


def nodes_of(actions: list, namespace: str = "/") -> list[tuple[str, Node]]:
    """(namespace, Node) of every Node in actions, a GroupAction's PushRosNamespace applied."""
    out = []
    for action in actions:
        if isinstance(action, GroupAction):
            pushed = next((a.namespace for a in action.actions if isinstance(a, PushRosNamespace)), None)
            out += nodes_of([a for a in action.actions if not isinstance(a, PushRosNamespace)],
                            pushed if pushed is not None else namespace)
        elif isinstance(action, Node):
            out.append((namespace, action))
    return out


def command_line(namespace: str, node: Node, executable_path: str, params_file: str | None) -> list[str]:
    """The command launch_ros runs for node (actions/node.py: the executable, its arguments,
    --ros-args with the name, namespace, a parameters file written from the dicts, remappings)."""
    cmd = [executable_path, *(node.arguments or []), "--ros-args"]
    if node.name:
        cmd += ["-r", f"__node:={node.name}"]
    if namespace != "/":
        cmd += ["-r", f"__ns:={namespace}"]
    if params_file:
        cmd += ["--params-file", params_file]
    for old, new in node.remappings or []:
        cmd += ["-r", f"{old}:={new}"]
    return cmd
