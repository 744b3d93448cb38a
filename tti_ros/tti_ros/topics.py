"""The project's topic names (docs/design.md 3), in one place.

Relative, so that a namespace moves a whole sensor suite: with `-r __ns:=/pod1`, or a launch
file's namespace, the imager publishes /pod1/uv/frame and that pod's estimators read it; two
suites on one computer do not see each other. /diagnostics and /clock stay absolute, as the
ROS conventions have them (diagnostic_aggregator reads /diagnostics, rclpy's time source
/clock). In the default namespace the resolved names are the familiar /uv/frame, /tti/...,
which are also the names a bag records.
"""
from __future__ import annotations

from typing import Iterable

from rclpy.validate_namespace import validate_namespace

FRAME = "uv/frame"
RINGS = "uv/rings"
WINDOW = "uv/window"
TRUTH = "tti/truth"
DIAGNOSTICS = "/diagnostics"
CLOCK = "/clock"
ESTIMATE_KINDS = ("estimate", "confidence")


def estimate(family: str) -> str:
    """The estimate topic of an estimator family, e.g. tti/param_match/estimate."""
    return f"tti/{family}/estimate"


def confidence(family: str) -> str:
    """The confidence topic of an estimator family."""
    return f"tti/{family}/confidence"


def estimator_topics(families: Iterable[str]) -> list[str]:
    """Every estimate and confidence topic of the families, in order."""
    return [f"tti/{family}/{kind}" for family in families for kind in ESTIMATE_KINDS]


def project_topics(families: Iterable[str]) -> list[str]:
    """Every topic the project publishes when the families run (a recorder's default)."""
    return [FRAME, RINGS, WINDOW, TRUTH, DIAGNOSTICS] + estimator_topics(families)


def check_namespace(namespace: str) -> str:
    """The namespace made absolute as launch makes it ('pod1' -> '/pod1', '' -> '/'), or
    ValueError with rcl's reason in one line when ROS refuses it."""
    absolute = namespace if namespace.startswith("/") else "/" + namespace
    try:
        validate_namespace(absolute)
    except Exception as err:  # rclpy's InvalidNamespaceException: a multi-line message with a caret
        raise ValueError(f"namespace {namespace!r} refused: {str(err).splitlines()[0].rstrip(':')}") from None
    return absolute


def resolve(name: str, namespace: str = "/") -> str:
    """The absolute name a relative topic name resolves to in namespace (no remapping)."""
    if name.startswith("/"):
        return name
    return ("" if namespace == "/" else namespace.rstrip("/")) + "/" + name
