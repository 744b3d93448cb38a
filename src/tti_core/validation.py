"""Small validators with exact messages (docs/design.md 9): each names the parameter and its range.

Every public constructor in tti_core checks its inputs with these, so a bad value fails at
once with a ValueError a person can act on, e.g.
``range_m = -5.0 is out of range: accepted 0 < range_m <= 50000 m``.
"""
from __future__ import annotations

import math
from collections.abc import Iterable


def _fmt(value) -> str:
    return repr(value) if isinstance(value, str) else f"{value:g}" if isinstance(value, (int, float)) else repr(value)


def check_finite(name: str, value) -> float:
    """Return value as float; refuse NaN, infinities and non-numbers."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} = {value!r} is not a number") from None
    if not math.isfinite(x):
        raise ValueError(f"{name} = {_fmt(x)} is not finite")
    return x


def check_range(name: str, value, low: float | None = None, high: float | None = None, unit: str = "",
                low_inclusive: bool = True, high_inclusive: bool = True) -> float:
    """Return value as float if low <= value <= high (bounds None are open); else ValueError."""
    x = check_finite(name, value)
    too_low = low is not None and (x < low if low_inclusive else x <= low)
    too_high = high is not None and (x > high if high_inclusive else x >= high)
    if too_low or too_high:
        parts = []
        if low is not None:
            parts.append(f"{_fmt(low)} {'<=' if low_inclusive else '<'} ")
        parts.append(name)
        if high is not None:
            parts.append(f" {'<=' if high_inclusive else '<'} {_fmt(high)}")
        accepted = "".join(parts) + (f" {unit}" if unit else "")
        raise ValueError(f"{name} = {_fmt(x)} is out of range: accepted {accepted}")
    return x


def check_positive(name: str, value, unit: str = "", high: float | None = None) -> float:
    """Return value as float if 0 < value (<= high); else ValueError."""
    return check_range(name, value, 0.0, high, unit, low_inclusive=False)


def check_int(name: str, value, low: int | None = None, high: int | None = None) -> int:
    """Return value as int if it is integral and within [low, high]; else ValueError."""
    if isinstance(value, bool) or not isinstance(value, (int, float)) or float(value) != int(value):
        raise ValueError(f"{name} = {value!r} is not an integer")
    check_range(name, int(value), low, high)
    return int(value)


def check_choice(name: str, value, choices: Iterable) -> object:
    """Return value if it is one of choices; else ValueError listing them."""
    options = list(choices)
    if value not in options:
        listed = ", ".join(_fmt(c) for c in options)
        raise ValueError(f"{name} = {_fmt(value)} is not accepted: choose one of {listed}")
    return value
