"""param_match: the parameter-matching TTI estimator (thesis ch. 3) as a node.

Subscribes /uv/rings (3-ring sums of 10 Hz bins), keeps a sliding window of 20 bins (reset on
gaps or stamp jumps) and, for each new bin once the window is full, publishes
/tti/param_match/estimate and /tti/param_match/confidence. The canonical set is loaded (or
built, if missing or stale) once at start-up.

    ros2 run tti_estimator param_match --ros-args -p method:=poisson
"""
from __future__ import annotations

import numpy as np

from tti_core.canonical_set import BuildSettings, load_canonical_set
from tti_core.estimate import TtiEstimate
from tti_core.param_match_poisson import estimate_poisson
from tti_core.param_match_thesis import estimate_coarse_to_fine, estimate_exhaustive
from tti_ros.conversions import RingBin
from tti_ros.node_main import run
from tti_ros.parameters import Param
from tti_estimator.window_node import WindowEstimatorNode

#: method parameter -> estimator (the thesis's final form is coarse-to-fine, 3.4).
METHODS = {"poisson": estimate_poisson, "thesis": estimate_coarse_to_fine,
           "thesis_exhaustive": estimate_exhaustive}

PARAMS = [
    Param("method", "poisson", "poisson: multinomial likelihood with posterior (improved); thesis: "
          "eq. 3.8 dot product, coarse-to-fine search (3.4); thesis_exhaustive: eq. 3.8, every entry",
          choices=tuple(METHODS)),
    Param("canonical_set_path", "", "canonical set file (empty: $TTI_CACHE_DIR or ~/.cache/tti_core); "
          "built there if missing or stale"),
    Param("window_length", BuildSettings().n_bins, "10 Hz bins per window (the canonical set's, thesis 3.1.3)",
          "bins", low=BuildSettings().n_bins, high=BuildSettings().n_bins),
]


class ParamMatchNode(WindowEstimatorNode):
    """Match each full window of ring bins against the canonical set."""

    def __init__(self):
        super().__init__("param_match", "param_match", "/uv/rings", n_rings=3, params=PARAMS)
        self.cset = load_canonical_set(self.p.canonical_set_path or None)
        self.match = METHODS[self.p.method]
        self.get_logger().info(f"method {self.p.method}; canonical set {self.cset.n_entries} entries "
                               f"(physics {self.cset.physics_hash})")

    @property
    def method_name(self) -> str:
        return {"poisson": "param_match/poisson", "thesis": "param_match/thesis",
                "thesis_exhaustive": "param_match/thesis_exhaustive"}[self.p.method]

    def due(self, item: RingBin) -> bool:
        return True  # every new bin

    def estimate(self, sums: np.ndarray, stamps_ns: np.ndarray, item_duration_s: float) -> TtiEstimate:
        return self.match(sums, self.cset)


def main(args=None) -> int:
    return run(ParamMatchNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
