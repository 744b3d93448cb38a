"""Helpers for pipeline tests: run nodes in one process and collect what they publish, and the
same ring and window sums computed by tti_core alone from the same frames."""
from __future__ import annotations

from dataclasses import dataclass, field

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.parameter import Parameter

from rostools import ros_context, spin_until
from tti_core.streams.ring_stream import RingIntegrator
from tti_core.physics.scenario import Scenario
from tti_core.physics.simulation import Simulation
from tti_msgs.msg import RingSums, TtiConfidence, TtiEstimate
from tti_ros.conversions import stamp_to_ns


def params(**values) -> list[Parameter]:
    """rclpy parameter overrides from keyword values."""
    return [Parameter(k, value=v) for k, v in values.items()]


def scenario_params(scenario: Scenario, **extra) -> list[Parameter]:
    return params(**scenario.to_dict(), **extra)


@dataclass
class Collector:
    """Subscribes /uv/window and /uv/rings and keeps (first, last, stamp, sums, az, el, status)."""

    node: object
    window: list = field(default_factory=list)
    rings: list = field(default_factory=list)

    def __post_init__(self):
        self.node.create_subscription(RingSums, "/uv/window", lambda m: self.window.append(row(m)), 1000)
        self.node.create_subscription(RingSums, "/uv/rings", lambda m: self.rings.append(row(m)), 1000)


def row(msg: RingSums) -> tuple:
    return (int(msg.first_frame_index), int(msg.last_frame_index), stamp_to_ns(msg.header.stamp),
            tuple(int(s) for s in msg.sums), float(msg.aoa_azimuth_rad), float(msg.aoa_elevation_rad), int(msg.status))


def library_sums(scenario: Scenario, n_frames: int):
    """The /uv/window and /uv/rings rows tti_core computes from the simulation's own frames."""
    sim = Simulation(scenario)
    integrator = RingIntegrator()
    window, rings = [], []
    for k in range(n_frames):
        stamp = int(round(sim.frame_end_s(k) * 1e9))
        r = integrator.add(k, stamp, sim.frame(k).counts, 2**scenario.bit_depth - 1)
        status = RingSums.STATUS_OK if r.aoa.detected else RingSums.STATUS_NO_SOURCE
        window.append((k, k, stamp, (r.sums.window_sum,), r.aoa.azimuth_rad, r.aoa.elevation_rad, status))
        if r.ring_bin is not None:
            b = r.ring_bin
            rings.append((b.first_frame_index, b.last_frame_index, b.stamp_ns, tuple(int(s) for s in b.sums),
                          b.azimuth_rad, b.elevation_rad, 0))
    return window, rings


def spin_nodes(nodes, until, timeout_s: float = 60.0) -> bool:
    return spin_until(until, nodes, timeout_s=timeout_s)


def close(nodes) -> None:
    for node in nodes:
        node.destroy_node()


def make_node(cls, context, **values):
    return cls(context=context, parameter_overrides=params(**values))


def run_node(node_cls, topic, family, msgs, expected_count, diagnostics=None, before_streaming=lambda node: None,
             until=None, **params):
    """A node fed msgs (on topic, or (topic, msg) pairs), one per executor turn like a live stream,
    until expected_count estimates and their confidences are out (or until(pairs)): (estimate,
    confidence) by stamp, and the node's /diagnostics counters. A list given as diagnostics gets
    the node's statuses as received on /diagnostics, the last one sent after the estimates;
    before_streaming(node) runs once the topics match."""
    with ros_context() as ctx:
        probe = rclpy.create_node("probe", context=ctx)
        node = make_node(node_cls, ctx, **params)
        pairs = {}
        probe.create_subscription(TtiEstimate, f"/tti/{family}/estimate",
                                  lambda m: pairs.setdefault(stamp_to_ns(m.header.stamp), [None, None]).__setitem__(0, m), 100)
        probe.create_subscription(TtiConfidence, f"/tti/{family}/confidence",
                                  lambda m: pairs.setdefault(stamp_to_ns(m.header.stamp), [None, None]).__setitem__(1, m), 100)
        if diagnostics is not None:
            probe.create_subscription(DiagnosticArray, "/diagnostics", lambda m: diagnostics.extend(
                s for s in m.status if s.name == node.get_fully_qualified_name()), 100)
        queue = [m if isinstance(m, tuple) else (topic, m) for m in msgs]
        pubs = {t: probe.create_publisher(RingSums, t, 1000) for t in dict.fromkeys(t for t, _ in queue)}
        nodes = [probe, node]
        assert spin_until(lambda: all(p.get_subscription_count() for p in pubs.values())
                          and node.est_pub.get_subscription_count() and node.conf_pub.get_subscription_count(), nodes)
        before_streaming(node)
        probe.create_timer(0.0, lambda: pubs[queue[0][0]].publish(queue.pop(0)[1]) if queue else None)
        complete = lambda: sum(e is not None and c is not None for e, c in pairs.values()) == expected_count  # noqa: E731
        if until is not None:
            complete = lambda: until({k: p for k, p in pairs.items() if None not in p})  # noqa: E731
        assert spin_until(complete, nodes, timeout_s=60), f"{len(pairs)} of {expected_count} estimates"
        if diagnostics is not None:
            received = len(diagnostics)
            assert spin_until(lambda: len(diagnostics) > received, nodes, timeout_s=5)
        diag = dict(node.diag.counters)
        close([node, probe])
    return {k: v for k, v in sorted(pairs.items())}, diag
