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

from functools import partial

import numpy as np

from tti_core.estimate import Estimate
from tti_core.estimators import registry
from tti_core.estimators.param_match import continuous as pm_continuous
from tti_core.estimators.param_match.canonical_set import BuildSettings
from tti_core.estimators.param_match.dispatch import MATCHERS
from tti_core.streams.annuli import RING_OUTER_RADII_DEG
from tti_ros.conversions import RingBin
from tti_ros.node_main import run
from tti_ros.parameters import Param
from tti_ros.topics import RINGS
from tti_estimator.aoa_models import AoaCell
from tti_estimator.canonical_set_param import canonical_set_param, load_node_set
from tti_estimator.estimator_worker import EstimatorWorker, worker_params
from tti_estimator.window_node import WindowEstimatorNode

CONTINUOUS = pm_continuous.METHOD.split("/", 1)[1]
#: method parameter values: "param_match/<value>" names the estimator in the registry (the
#: thesis's final form, "thesis", is the coarse-to-fine search of 3.4).
METHODS = tuple(e.variant for e in registry.family("param_match"))

PARAMS = [
    Param("method", CONTINUOUS, "continuous: the atmosphere continuous, marginalized (improved, in a worker "
          "process); poisson: multinomial likelihood with posterior over the 27 presets; thesis: eq. 3.8 dot "
          "product, coarse-to-fine search (3.4); thesis_exhaustive: eq. 3.8, every entry", choices=METHODS),
    *worker_params(CONTINUOUS),
    canonical_set_param("the preset methods (poisson, thesis, thesis_exhaustive)"),
    Param("window_length", BuildSettings().n_bins, "10 Hz bins per window (the canonical set's, thesis 3.1.3)",
          "bins", low=BuildSettings().n_bins, high=BuildSettings().n_bins),
]


class ParamMatchNode(WindowEstimatorNode):
    """Match each full window of ring bins against the canonical set."""

    def __init__(self, **node_kwargs):
        super().__init__("param_match", "param_match", RINGS, n_rings=3, params=PARAMS, **node_kwargs)
        self.cset = None
        if self.p.method == CONTINUOUS:
            self.aoa = AoaCell(self.p.aoa_grid_deg)
            self.worker = EstimatorWorker(self, self.method_name, self.publish_result,
                                         every_window=self.p.every_window, nice=self.p.worker_nice)
            self.get_logger().info(f"method {self.p.method}, in a worker process; models on an AOA grid of "
                                   f"{self.p.aoa_grid_deg:g} deg")
            return
        self.cset = load_node_set(self, self.p.canonical_set_path)
        self.match = MATCHERS[self.method_name]
        self.get_logger().info(f"method {self.p.method}")

    def worker_call(self, sums: np.ndarray, stamps_ns: np.ndarray, item_duration_s: float):
        return partial(pm_continuous.estimate_continuous, sums)

    @property
    def method_name(self) -> str:
        return f"param_match/{self.p.method}"

    @property
    def model_outer_radii_deg(self) -> tuple[float, ...]:
        return self.cset.settings.ring_radii_deg if self.cset is not None else RING_OUTER_RADII_DEG

    def due(self, item: RingBin) -> bool:
        return True  # every new bin

    def estimate(self, sums: np.ndarray, stamps_ns: np.ndarray, item_duration_s: float) -> Estimate:
        return self.match(sums, self.cset)


def main(args=None) -> int:
    return run(ParamMatchNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
