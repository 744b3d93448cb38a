"""One table of parameters per node: declared once, documented, validated (STYLE.md).

Each node lists its parameters as `Param` rows (name, default, description with unit, accepted
range or choices). `declare_parameters` declares them with descriptors that `ros2 param
describe` shows, validates start-up values and later `ros2 param set` calls with the same
checks (tti_core.validation), and returns a namespace of current values that follows
successful changes. A bad start-up value raises `ParameterError` naming the parameter and
the accepted range; so does a value given for a parameter the node does not have (a typo in
`-p`, or a parameters file written for another node), which ROS would otherwise ignore in
silence. `node_main.run` turns it into one log line and exit code 2.
"""
from __future__ import annotations

import textwrap
from dataclasses import dataclass
from types import SimpleNamespace
from typing import Any, Callable, Sequence

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, SetParametersResult
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.node import Node
from rclpy.parameter import Parameter

from tti_core.validation import check_choice, check_range

_TYPE_NAMES = {bool: "a bool (true/false)", int: "an integer", float: "a double (write 100.0, not 100)",
               str: "a string"}


class ParameterError(RuntimeError):
    """A parameter value that the node refuses at start-up."""


def check_topic_family(name: str, value: str) -> str:
    """value if tti/<value>/estimate is a valid ROS topic name (tokens of letters, digits and
    underscores, not starting with a digit), else ValueError."""
    from rclpy.exceptions import InvalidTopicNameException
    from rclpy.validate_full_topic_name import validate_full_topic_name

    try:
        validate_full_topic_name(f"/tti/{value}/estimate")
    except InvalidTopicNameException:
        raise ValueError(f"{name} = {value!r} is not accepted: give an estimator family whose topic "
                         f"tti/<{name}>/estimate is a ROS name (letters, digits, underscores; e.g. fusion)") from None
    return value


@dataclass(frozen=True)
class Param:
    """One declared parameter.

    low/high bound numbers (inclusive unless low_open); choices restrict strings; check is an
    extra validator taking the value and raising ValueError with a message; read_only
    parameters configure the node once and cannot be changed while it runs.
    """

    name: str
    default: Any
    description: str
    unit: str = ""
    low: float | None = None
    high: float | None = None
    low_open: bool = False
    choices: Sequence[str] = ()
    check: Callable[[Any], Any] | None = None
    read_only: bool = True

    def validate(self, value: Any) -> None:
        """Raise ValueError with an actionable message if value is not accepted."""
        if self.choices:
            check_choice(self.name, value, self.choices)
        if isinstance(value, (int, float)) and not isinstance(value, bool) and (
                self.low is not None or self.high is not None):
            check_range(self.name, value, self.low, self.high, self.unit, low_inclusive=not self.low_open)
        if isinstance(value, (list, tuple)) and (self.low is not None or self.high is not None):
            for i, item in enumerate(value):
                check_range(f"{self.name}[{i}]", item, self.low, self.high, self.unit,
                            low_inclusive=not self.low_open)
        if self.check is not None:
            self.check(value)

    def descriptor(self) -> ParameterDescriptor:
        """The ROS descriptor: description with unit, ranges and choices for introspection."""
        text = self.description + (f" [{self.unit}]" if self.unit else "")
        constraints = []
        if self.choices:
            constraints.append("one of: " + ", ".join(self.choices))
        if self.low is not None or self.high is not None:
            lo = "-inf" if self.low is None else f"{self.low:g}"
            hi = "+inf" if self.high is None else f"{self.high:g}"
            constraints.append(f"{'(' if self.low_open else '['}{lo}, {hi}]")
        desc = ParameterDescriptor(description=text, read_only=self.read_only,
                                   additional_constraints="; ".join(constraints))
        is_number = isinstance(self.default, (int, float)) and not isinstance(self.default, bool)
        if is_number and self.low is not None and self.high is not None and not self.low_open:
            if isinstance(self.default, int):
                desc.integer_range = [IntegerRange(from_value=int(self.low), to_value=int(self.high), step=0)]
            else:
                desc.floating_point_range = [FloatingPointRange(from_value=float(self.low),
                                                                to_value=float(self.high), step=0.0)]
        return desc


def declare_parameters(node: Node, table: Sequence[Param]) -> SimpleNamespace:
    """Declare and validate every row of table on node; return the live values."""
    rows = {p.name: p for p in table}
    values = SimpleNamespace()

    def on_set(params: list[Parameter]) -> SetParametersResult:
        for param in params:
            row = rows.get(param.name)
            if row is None:
                continue
            try:
                row.validate(param.value)
            except ValueError as err:
                return SetParametersResult(successful=False, reason=str(err))
        for param in params:
            if param.name in rows:
                setattr(values, param.name, param.value)
        return SetParametersResult(successful=True)

    node.add_on_set_parameters_callback(on_set)
    for row in table:
        try:
            param = node.declare_parameter(row.name, row.default, row.descriptor())
        except InvalidParameterValueException as err:
            raise ParameterError(f"parameter refused: {_reason(err)}") from None
        except InvalidParameterTypeException:
            raise ParameterError(f"parameter '{row.name}' must be {_TYPE_NAMES.get(type(row.default), type(row.default).__name__)}") from None
        setattr(values, row.name, param.value)
    _refuse_unknown_overrides(node)
    return values


def _refuse_unknown_overrides(node: Node) -> None:
    """ParameterError when a -p or a parameters file sets a name the node never declared."""
    # rclpy keeps the start-up values meant for this node (wildcards resolved) in _parameter_overrides
    # and has no public accessor for them; the node's own built-ins (use_sim_time, ...) are declared.
    unknown = sorted(name for name in getattr(node, "_parameter_overrides", {}) if not node.has_parameter(name))
    if unknown:
        known = ", ".join(sorted(node._parameters))
        raise ParameterError(f"{node.get_name()} has no parameter {', '.join(repr(n) for n in unknown)} (set by -p "
                             f"or a parameters file); its parameters: {known}")


def _reason(err: InvalidParameterValueException) -> str:
    """The validator's own message out of rclpy's exception text."""
    text = str(err)
    marker = "Reason: "
    return text.split(marker, 1)[1] if marker in text else text


def params_file_text(package: str, executable: str, table: Sequence[Param]) -> str:
    """A ROS parameters file (`--ros-args --params-file`) holding every row of table at its
    default, each under its description; `/**` applies it to the node it is given to, whatever
    the node's name or namespace."""
    lines = [f"# ROS 2 parameters of `{package} {executable}`, each at its default (generated from the node's",
             "# parameter table: python -m tti_bringup.params_files; tests/ros/test_params_files.py keeps it current).",
             f"#   ros2 run {package} {executable} --ros-args --params-file \\",
             f"#     $(ros2 pkg prefix {package})/share/{package}/config/{executable}.params.yaml",
             "# A parameter this node does not have stops it with one line and exit code 2.",
             "/**:", "  ros__parameters:"]
    for row in table:
        text = row.descriptor().description
        constraints = row.descriptor().additional_constraints
        lines += ["    # " + line for line in textwrap.wrap(text + (f"; {constraints}" if constraints else ""), 94)]
        value = yaml_scalar(row.default)
        if len(value) > 90:  # a long list: one item a line
            lines += [f"    {row.name}:"] + [f"      - {yaml_scalar(item)}" for item in row.default]
        else:
            lines.append(f"    {row.name}: {value}")
    return "\n".join(lines) + "\n"


def yaml_scalar(value: Any) -> str:
    """value as rcl's parameter parser and YAML both read it back with its type (a float keeps
    its point, a string its quotes)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        text = repr(value)
        if "e" in text and "." not in text:
            mantissa, exponent = text.split("e")
            text = f"{mantissa}.0e{exponent}"
        return text
    if isinstance(value, str):
        return "'" + value.replace("'", "''") + "'"
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(yaml_scalar(v) for v in value) + "]"
    raise TypeError(f"no parameter file form for {value!r}")
