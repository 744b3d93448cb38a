"""param_match: the parameter-matching TTI estimator (thesis ch. 3) as a node.

Subscribes uv/rings (3-ring sums of 10 Hz bins), keeps a sliding window of 20 bins (reset on
gaps or stamp jumps) and, for each new bin once the window is full, publishes
tti/param_match/estimate and tti/param_match/confidence.

method: continuous (the default: the atmosphere a continuous nuisance marginalized over the
world's prior, tens of ms a window, every window in order in a worker process (estimator_worker),
on the model of the ring bins' AOA cell), poisson (the canonical set's 27 presets, with a
posterior) or the thesis's searches (thesis: coarse-to-fine; thesis_exhaustive). The canonical
set of the preset methods is loaded (or built, if missing or stale: a stop signal ends the build
and the node, exit 0) once at start-up.

    ros2 run tti_estimator param_match --ros-args -p method:=poisson
"""
from __future__ import annotations

import numpy as np

import math

from tti_core.estimate import TtiEstimate
from tti_core.estimators.param_match import continuous as pm_continuous
from tti_core.estimators.param_match.canonical_set import BuildSettings, check_set_path, load_canonical_set
from tti_core.estimators.param_match.dispatch import ESTIMATORS
from tti_core.streams.annuli import RING_OUTER_RADII_DEG
from tti_msgs.msg import RingSums
from tti_ros.conversions import RingBin
from tti_ros.node_main import interruptible, run
from tti_ros.parameters import Param
from tti_ros.topics import RINGS
from tti_estimator.aoa_models import AoaCell
from tti_estimator.estimator_worker import EVERY_WINDOW_PARAM_DESCRIPTION, EstimatorWorker, WorkerHost
from tti_estimator.window_node import WindowEstimatorNode, publish_estimate

CONTINUOUS = pm_continuous.METHOD.split("/", 1)[1]
#: method parameter values: "param_match/<value>" names the estimator (the thesis's final form,
#: "thesis", is the coarse-to-fine search of 3.4).
METHODS = (CONTINUOUS,) + tuple(name.split("/", 1)[1] for name in ESTIMATORS)

PARAMS = [
    Param("method", CONTINUOUS, "continuous: the atmosphere continuous, marginalized (improved, in a worker "
          "process); poisson: multinomial likelihood with posterior over the 27 presets; thesis: eq. 3.8 dot "
          "product, coarse-to-fine search (3.4); thesis_exhaustive: eq. 3.8, every entry", choices=METHODS),
    Param("every_window", False, "continuous: " + EVERY_WINDOW_PARAM_DESCRIPTION),
    Param("aoa_grid_deg", 2.0, "continuous: AOA grid its models are built on (0: boresight whatever the AOA)",
          "deg", low=0.0, high=45.0),
    Param("canonical_set_path", "", "canonical set file (empty: $TTI_CACHE_DIR or ~/.cache/tti_core); "
          "built there if missing or stale (a file that is not a set, a directory or a missing directory is refused)",
          check=lambda v: check_set_path("canonical_set_path", v)),
    Param("window_length", BuildSettings().n_bins, "10 Hz bins per window (the canonical set's, thesis 3.1.3)",
          "bins", low=BuildSettings().n_bins, high=BuildSettings().n_bins),
]


class ParamMatchNode(WorkerHost, WindowEstimatorNode):
    """Match each full window of ring bins against the canonical set."""

    def __init__(self, **node_kwargs):
        super().__init__("param_match", "param_match", RINGS, n_rings=3, params=PARAMS, **node_kwargs)
        self.aoa = AoaCell(self.p.aoa_grid_deg)
        self.worker, self.cset = None, None
        if self.p.method == CONTINUOUS:
            self.worker = EstimatorWorker(self, self.method_name, self._publish_result,
                                         every_window=self.p.every_window)
            self.get_logger().info(f"method {self.p.method}, in a worker process; models on an AOA grid of "
                                   f"{self.p.aoa_grid_deg:g} deg")
            return
        with interruptible():  # a build takes 35 to 90 s: Ctrl-C ends it at once
            self.cset = load_canonical_set(self.p.canonical_set_path or None)
        self.match = ESTIMATORS[self.method_name]
        self.get_logger().info(f"method {self.p.method}; canonical set {self.cset.n_entries} entries "
                               f"(physics {self.cset.physics_hash})")

    def _on_sums(self, msg: RingSums) -> None:
        if self.worker is not None and msg.status == RingSums.STATUS_OK:
            try:
                if self.aoa.observe(math.degrees(msg.aoa_azimuth_rad), math.degrees(msg.aoa_elevation_rad)):
                    self.diag.values["model_aoa_deg"] = self.aoa.label
            except ValueError as err:
                self.diag.problem("bad_aoa", f"a ring bin's {err}: the model stays at the AOA cell ({self.aoa.label}) deg")
        super()._on_sums(msg)

    def _publish(self, item: RingBin) -> None:
        if self.worker is None or any(self._saturated):
            super()._publish(item)
            return
        key = (item.stamp_ns, self.window.start_stamp_ns, len(self.window))
        self.worker.submit(key, self.window.values(), None, 0.0, self.aoa.cell)

    def _publish_result(self, key, est: TtiEstimate) -> None:
        publish_estimate(self, est, *key)

    def destroy_node(self) -> None:
        self.stop_worker()
        super().destroy_node()

    @property
    def method_name(self) -> str:
        return f"param_match/{self.p.method}"

    @property
    def model_outer_radii_deg(self) -> tuple[float, ...]:
        return self.cset.settings.ring_radii_deg if self.cset is not None else RING_OUTER_RADII_DEG

    def due(self, item: RingBin) -> bool:
        return True  # every new bin

    def estimate(self, sums: np.ndarray, stamps_ns: np.ndarray, item_duration_s: float) -> TtiEstimate:
        return self.match(sums, self.cset)


def main(args=None) -> int:
    return run(ParamMatchNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
