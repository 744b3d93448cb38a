"""Messages as YAML the way `ros2 topic echo` prints them (rosidl_runtime_py is not installable).

Fields in definition order, nested messages as mappings, arrays as block lists truncated
after `truncate_length` items with a final '...', or replaced by '<sequence type: ..., length: N>'
with no_arr, as ros2cli does.
"""
from __future__ import annotations

import array

import yaml


def _is_message(value) -> bool:
    return hasattr(value, "get_fields_and_field_types")


def _convert(value, truncate_length: int, no_arr: bool):
    if _is_message(value):
        return {name: _convert(getattr(value, name), truncate_length, no_arr)
                for name in value.get_fields_and_field_types()}
    if isinstance(value, (list, tuple, array.array, bytes)) or hasattr(value, "tolist"):
        items = list(value.tolist() if hasattr(value, "tolist") else value)
        if no_arr:
            kind = type(items[0]).__name__ if items else "empty"
            return f"<sequence type: {kind}, length: {len(items)}>"
        converted = [_convert(v, truncate_length, no_arr) for v in items[:truncate_length]]
        return converted + (["..."] if len(items) > truncate_length else [])
    return value


class _Dumper(yaml.SafeDumper):
    """Keeps field order (mappings as given)."""


_Dumper.add_representer(dict, lambda d, data: d.represent_mapping("tag:yaml.org,2002:map", data.items()))


def message_to_yaml(msg, truncate_length: int = 128, no_arr: bool = False) -> str:
    """A message (or one field's value) as block YAML, without the trailing '---'."""
    text = yaml.dump(_convert(msg, truncate_length, no_arr), Dumper=_Dumper, default_flow_style=False,
                     width=float("inf"), allow_unicode=True, sort_keys=False)
    return text[:-4] if text.endswith("\n...\n") else text


def field(msg, path: str):
    """msg.a.b for path 'a.b'; AttributeError naming the missing part."""
    value = msg
    for part in path.split("."):
        if not hasattr(value, part):
            raise AttributeError(f"field {path!r}: {type(value).__name__} has no field {part!r}")
        value = getattr(value, part)
    return value
