"""fusion: the joint ring-and-window TTI estimator (beyond the thesis; issue 9) as a node.

Subscribes uv/rings and uv/window, pairs the ring bins with the window frames of the same
200 frames (tti_core.streams.stream_pair), and for each new ring bin once 20 are held publishes
tti/fusion/estimate and tti/fusion/confidence (in the ring bins' frame_id) from one likelihood over both streams. A
stalled or broken stream leaves the other to go alone: status STREAM_FAULT, the reason in the
message, one log line and a /diagnostics warning (docs/design.md 9).

method: joint/continuous (the default: tti_core.estimators.joint.continuous, the atmosphere a
continuous nuisance marginalized over the world's prior, tens of ms a window), joint/poisson
(tti_core.estimators.joint.poisson, the 27 preset atmospheres: a few ms a window) or
joint/continuous_exact (the exact physics per evaluation, about 1 s a window). The continuous
methods run in a worker process (estimator_worker): with every_window false (live) the newest
window whenever it is free (a window that arrives while it is busy replaces the one waiting,
counted in /diagnostics as windows_superseded), with every_window true every window in order.
Their estimates keep their window's stamp; the executor's thread publishes them.

The joint model depends on the source's AOA (where its image sits on the sensor): the node
keeps one per cell of an AOA grid (aoa_grid_deg, 2 deg; 0: boresight whatever the AOA), follows
the AOA the ring bins report (a cell changes when the AOA strays 0.75 of a step from its
centre), and builds a new cell's model on a thread as soon as its first ring bin arrives
(aoa_models). The continuous methods build their own in the worker.

    ros2 run tti_estimator fusion
    ros2 run tti_estimator fusion --ros-args -p method:=joint/poisson
"""
from __future__ import annotations

import time
from functools import partial

from rclpy.node import Node

from tti_core.estimators import registry
from tti_core.estimators.joint import continuous as joint_continuous
from tti_core.estimators.joint import continuous_exact as joint_exact
from tti_core.estimators.joint import poisson as joint_poisson
from tti_core.estimators.joint.model import JointModel, preset_tables
from tti_core.streams.annuli import RING_OUTER_RADII_DEG, WINDOW_OUTER_RADII_DEG
from tti_core.streams.stream_pair import JointWindow, StreamPair
from tti_core.validation import check_range
from tti_msgs.msg import RingSums
from tti_ros import qos, topics
from tti_ros.conversions import ARRAY_FRAME_ID, BadMessage, msg_to_ring_bin
from tti_ros.diagnostics import Diagnostics
from tti_ros.node_main import run
from tti_ros.parameters import Param, declare_parameters
from tti_estimator.estimator_worker import (EVERY_WINDOW_PARAM_DESCRIPTION, WORKER_NICE_PARAM, EstimatorWorker,
                                            WorkerHost)
from tti_estimator.aoa_models import AoaCell, AoaFollower, ModelCache
from tti_estimator.window_node import estimate_publishers, publish_estimate

METHODS = tuple(e.method for e in registry.family("joint"))  # method parameter values: the registry's names
PARAMS = [
    Param("method", joint_continuous.METHOD, "joint estimator: joint/continuous (the atmosphere continuous, every "
          "window, tens of ms, in a worker process), joint/poisson (the 27 presets, every window, a few ms) or "
          "joint/continuous_exact (exact physics, about 1 s a window: the newest window whenever it is free)",
          choices=METHODS),
    Param("preset_prior_mass", joint_exact.PRESET_PRIOR_MASS,
          "joint/continuous_exact: prior probability that the atmosphere is one of the 27 presets, in (0, 1)",
          check=lambda v: check_range("preset_prior_mass", v, 0.0, 1.0, low_inclusive=False, high_inclusive=False)),
    Param("every_window", False, EVERY_WINDOW_PARAM_DESCRIPTION),
    WORKER_NICE_PARAM,
    Param("aoa_grid_deg", 2.0, "AOA grid the joint models are built on (0: the boresight model whatever the AOA)",
          "deg", low=0.0, high=45.0),
    Param("lag_frames", 50, "frames the window stream may lag a ring bin before the rings go alone", "frames",
          low=1, high=10000),
    Param("qos_reliability", "reliable", "reliability of the input subscriptions", choices=tuple(qos.RELIABILITY)),
]


class FusionNode(WorkerHost, AoaFollower, Node):
    """Ring bins and window frames in; joint estimates out."""

    def __init__(self, **node_kwargs):
        super().__init__("fusion", **node_kwargs)
        self.p = declare_parameters(self, PARAMS)
        self.diag = Diagnostics(self)
        self.aoa = AoaCell(self.p.aoa_grid_deg)
        self.diag.values["model_aoa_deg"] = self.aoa.label
        self.worker = (EstimatorWorker(self, self.p.method, self.publish, every_window=self.p.every_window,
                                       nice=self.p.worker_nice)
                       if self.p.method != joint_poisson.METHOD else None)
        self._worker_estimate = joint_continuous.estimate_joint_continuous  # with the windows bound, in the worker
        if self.p.method == joint_exact.METHOD:
            self._worker_estimate = partial(joint_exact.estimate_joint_continuous,
                                            preset_prior_mass=self.p.preset_prior_mass)
        self.models = ModelCache(_joint_model) if self.worker is None else None
        if self.models is not None:
            self.models.prepare(self.aoa.cell)
        self.pair = StreamPair(lag_frames=self.p.lag_frames)  # the joint models' 20 bins of 10 frames
        self.frame_id = ARRAY_FRAME_ID  # the ring bins', carried to the estimates
        self.est_pub, self.conf_pub = estimate_publishers(self, "fusion")
        sums_qos = qos.profile("sums", self.p.qos_reliability)
        for topic, outer_deg in ((topics.RINGS, RING_OUTER_RADII_DEG), (topics.WINDOW, WINDOW_OUTER_RADII_DEG)):
            self.create_subscription(RingSums, topic, lambda m, r=outer_deg: self._on(m, r), sums_qos,
                                     event_callbacks=self.diag.subscription_events(topic))
        self.get_logger().info(f"{topics.RINGS} + {topics.WINDOW} -> {self.est_pub.topic_name} ({self.p.method}), "
                               f"{self.pair.n_bins} bins per window, models on an AOA grid of "
                               f"{self.p.aoa_grid_deg:g} deg")

    def _on(self, msg: RingSums, outer_deg: tuple[float, ...]) -> None:
        """A ring bin (outer_deg: the model's three ring radii) or a window frame (its one radius)."""
        try:
            item = msg_to_ring_bin(msg, len(outer_deg), outer_deg)
        except BadMessage as err:
            self.diag.problem(f"bad_message_{err.kind}", f"skipped a malformed RingSums ({err})")
            return
        if item.status != RingSums.STATUS_OK:
            return  # no source: the stream's own window resets on the gap this leaves
        duration_ns = item.duration_ns
        if outer_deg is RING_OUTER_RADII_DEG:
            self.frame_id = msg.header.frame_id
            self._follow_aoa(item.azimuth_rad, item.elevation_rad)
            due = self.pair.add_bin(item.first_frame_index, item.last_frame_index, item.stamp_ns, duration_ns, item.sums)
        else:
            due = self.pair.add_frame(item.last_frame_index, item.stamp_ns, duration_ns, int(item.sums[0]))
        for window in due:
            if self.worker is not None:
                self.worker.submit(window, partial(self._worker_estimate, window.rings, window.window), self.aoa.cell)
            else:
                start = time.process_time()
                est = joint_poisson.estimate_joint(window.rings, window.window, self.models.get(self.aoa.cell))
                self.publish(window, est.with_compute_time(time.process_time() - start))

    def _follow_aoa(self, azimuth_rad: float, elevation_rad: float) -> None:
        """Move to the ring bin's AOA cell, and start building its model if it is new."""
        if self.follow_aoa(azimuth_rad, elevation_rad) and self.models is not None:
            self.models.prepare(self.aoa.cell)

    def publish(self, window: JointWindow, est) -> None:
        """Publish one window's estimate, stamped at the window's end."""
        n = self.pair.n_bins if window.rings is not None else len(window.window)
        publish_estimate(self, est, window.stamp_ns, window.start_ns, n)

    def destroy_node(self) -> None:
        self.stop_worker()
        if self.models is not None:
            self.models.shutdown()
        super().destroy_node()


def _joint_model(azimuth_deg: float, elevation_deg: float) -> JointModel:
    """The joint/poisson model of an AOA, its coarse lattice built too (a window's first use).
    Not estimators.joint.model.default_model: its cache would keep 8 models alive, the node's own 4."""
    model = JointModel(preset_tables(azimuth_deg, elevation_deg))
    model.coarse("joint")
    return model


def main(args=None) -> int:
    return run(FusionNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
