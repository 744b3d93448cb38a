"""What the window estimators (param_match, curve_fit) share: a RingSums stream in, a sliding
window of it, and an estimate with its confidence out for each window that is due.

A window is continuous frames or bins (tti_core.streams.bookkeeping.SlidingWindow): a gap, a duplicate or
a stamp that goes backwards (a replay loop) resets it, with one log line and a /diagnostics
warning (docs/design.md 9). Malformed messages (tti_ros.conversions.msg_to_ring_bin: sizes, stamps, durations,
counts, and ring radii other than the model's) are counted by kind and skipped. Estimates are stamped with the
window's last frame; an estimate is published whether valid or not, its status saying which.
A method too slow for the executor's thread runs in an EstimatorWorker (the subclass sets
self.worker, and self.aoa: the AOA cell its model follows, from the AOA each input reports).
"""
from __future__ import annotations

import time
from abc import ABC, abstractmethod
from typing import Callable, Sequence

import numpy as np
from rclpy.node import Node

from tti_core.estimate import Estimate, Status, invalid
from tti_core.streams.bookkeeping import Push, SlidingWindow
from tti_msgs.msg import RingSums, TtiConfidence
from tti_msgs.msg import TtiEstimate
from tti_ros import qos, topics
from tti_ros.conversions import ARRAY_FRAME_ID, BadMessage, RingBin, estimate_to_msgs, msg_to_ring_bin
from tti_ros.diagnostics import Diagnostics
from tti_ros.parameters import Param, declare_parameters
from tti_estimator.aoa_models import AoaCell, AoaFollower
from tti_estimator.estimator_worker import WorkerHost

COMMON_PARAMS = [
    Param("qos_reliability", "reliable", "reliability of the input subscription", choices=tuple(qos.RELIABILITY)),
]


class WindowEstimatorNode(WorkerHost, AoaFollower, Node, ABC):
    """Subscribe input_topic, keep a window of `self.p.window_length` items, publish
    tti/<family>/{estimate,confidence} in the input's frame_id. Subclasses declare window_length
    among their params; those that set self.worker give worker_call."""

    aoa: AoaCell | None = None  # followed when set

    def __init__(self, name: str, family: str, input_topic: str, n_rings: int, params: Sequence[Param],
                 **node_kwargs):
        super().__init__(name, **node_kwargs)
        self.p = declare_parameters(self, list(params) + COMMON_PARAMS)
        self.check_params()
        self.family = family
        self.n_rings = n_rings
        window_length = self.p.window_length
        reliability = self.p.qos_reliability
        self.window = SlidingWindow(window_length)
        self.diag = Diagnostics(self)
        self._saturated: list[bool] = []
        self.frame_id = ARRAY_FRAME_ID  # the input's, carried to the estimates
        self.est_pub, self.conf_pub = estimate_publishers(self, family)
        sums_qos = qos.profile("sums", reliability)
        sub = self.create_subscription(RingSums, input_topic, self._on_sums, sums_qos,
                                       event_callbacks=self.diag.subscription_events(input_topic))
        self.get_logger().info(f"{sub.topic_name} ({qos.describe(sums_qos)}) -> {self.est_pub.topic_name}, "
                               f"window of {window_length}")

    def item_added(self, item: RingBin) -> None:
        """A checked item joined the window (before its window, if due, is estimated)."""

    def check_params(self) -> None:
        """ParameterError (one line, exit 2) for a combination of parameters the node cannot use;
        called before the node does anything."""

    @property
    @abstractmethod
    def method_name(self) -> str:
        """The estimator's method label, e.g. 'param_match/poisson'."""

    @property
    def model_outer_radii_deg(self) -> tuple[float, ...] | None:
        """The outer ring radii the estimator's model is built for (sums of others are refused), or
        None when any will do."""
        return None

    @abstractmethod
    def due(self, item: RingBin) -> bool:
        """Whether a full window ending with this item gets an estimate."""

    @abstractmethod
    def estimate(self, sums: np.ndarray, stamps_ns: np.ndarray, item_duration_s: float) -> Estimate:
        """The estimator on a full window (sums (window, rings), end stamps, item duration)."""

    def _on_sums(self, msg: RingSums) -> None:
        try:
            item = msg_to_ring_bin(msg, self.n_rings, self.model_outer_radii_deg)
        except BadMessage as err:
            self.window.clear()
            self.diag.problem(f"bad_message_{err.kind}", f"skipped a malformed RingSums ({err}); window reset")
            return
        self.frame_id = msg.header.frame_id
        if item.status != RingSums.STATUS_OK:
            self.window.clear()
            self.diag.problem("no_source", f"sums with status {item.status} (no source or incomplete); window reset")
            return
        if self.aoa is not None:
            self.follow_aoa(item.azimuth_rad, item.elevation_rad)
        verdict = self.window.push(item.first_frame_index, item.last_frame_index, item.stamp_ns, item.duration_ns,
                                   item.sums)
        if verdict is not Push.APPENDED:
            self._saturated.clear()
            self.diag.problem("window_reset", f"window reset at frame {item.first_frame_index}: {verdict.value}")
        self._saturated = (self._saturated + [item.saturated])[-self.window.length:]
        self.item_added(item)
        if self.window.full and self.due(item):
            self._publish(item)

    def worker_call(self, sums: np.ndarray, stamps_ns: np.ndarray, item_duration_s: float) -> Callable:
        """The worker's call on a full window (as estimate's arguments): the method's library
        function with the window's data bound, to be called with model=."""
        raise NotImplementedError(f"{type(self).__name__} runs no method in a worker")

    def _publish(self, item: RingBin) -> None:
        key = self.window_key(item)
        start = time.process_time()
        if any(self._saturated):
            est = invalid(self.method_name, Status.SATURATED, "saturated pixels in the window: counts biased low")
        elif self.worker is not None:
            args = self.window.values(), self.window.stamps_ns(), item.integration_time_s
            self.worker.submit(key, self.worker_call(*args), self.aoa.cell if self.aoa else (0.0, 0.0))
            return
        else:
            est = self.estimate(self.window.values(), self.window.stamps_ns(), item.integration_time_s)
        self.publish_result(key, est.with_compute_time(time.process_time() - start))

    def window_key(self, item: RingBin) -> tuple[int, int, int]:
        """The key of the window ending with item: (last stamp, first stamp, items) [ns, ns, count]."""
        return item.stamp_ns, self.window.start_stamp_ns, len(self.window)

    def publish_result(self, key: tuple[int, int, int], est: Estimate) -> None:
        """Publish the estimate of the window key = (last stamp, first stamp, items) [ns, ns, count]."""
        publish_estimate(self, est, *key)

    def destroy_node(self) -> None:
        self.stop_worker()
        super().destroy_node()


def window_times_s(stamps_ns: np.ndarray) -> np.ndarray:
    """A window's stamps [ns] as times [s] from its last one (the fitters' t_s)."""
    return (stamps_ns - stamps_ns[-1]) * 1e-9


def estimate_publishers(node, family: str):
    """The estimate and confidence publishers of an estimator family, QoS mismatches reported."""
    return tuple(node.create_publisher(cls, topic, qos.profile("estimates"),
                                       event_callbacks=node.diag.publisher_events(topic))
                 for cls, topic in ((TtiEstimate, topics.estimate(family)), (TtiConfidence, topics.confidence(family))))


def publish_estimate(node, est: Estimate, stamp_ns: int, start_ns: int, n_items: int) -> None:
    """Publish an estimate and its confidence on node.est_pub / node.conf_pub, in node.frame_id, and
    count it in node.diag: OK when valid; a problem named by the status otherwise (STREAM_FAULT: the
    estimate of one stream alone, published all the same)."""
    e_msg, c_msg = estimate_to_msgs(est, stamp_ns, start_ns, n_items, node.frame_id)
    node.est_pub.publish(e_msg)
    node.conf_pub.publish(c_msg)
    node.diag.counters["estimates"] += 1
    node.diag.values["last_tti_s"] = f"{est.tti_s:.3f}"
    node.diag.values["last_compute_ms"] = f"{est.compute_time_s * 1e3:.2f}"
    if est.status == Status.STREAM_FAULT:
        node.diag.problem("stream_fault", f"{est.method}: {est.message}")
    elif est.valid:
        node.diag.ok(f"{est.method}: tti {est.tti_s:.2f} s")
    else:
        node.diag.problem(f"status_{est.status.name.lower()}", f"{est.method}: no estimate ({est.message})")
