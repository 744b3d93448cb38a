"""curve_fit: the curve-fitting TTI estimator (thesis ch. 4) as a node.

Subscribes uv/window (the rho = 10 deg window sum of every 100 Hz frame), keeps a sliding
window of 200 frames (2 s, reset on gaps) and publishes tti/curve_fit/estimate and
tti/curve_fit/confidence every `publish_every_frames` frames once the window is full. The
publishing frames are those whose index is a multiple of publish_every_frames minus one, so a
replay or a restarted node estimates on exactly the same windows.

    ros2 run tti_estimator curve_fit --ros-args -p method:=profile
"""
from __future__ import annotations

import numpy as np

from tti_core.estimate import TtiEstimate
from tti_core.estimators.curve_fit.profile import fit_profile
from tti_core.estimators.curve_fit.thesis import fit_thesis
from tti_ros.conversions import RingBin
from tti_ros.node_main import run
from tti_ros.parameters import Param
from tti_ros.topics import WINDOW
from tti_estimator.window_node import WindowEstimatorNode

PARAMS = [
    Param("method", "profile", "profile: Poisson profile likelihood over TTI (improved, always an "
          "estimate); thesis: Newton-Raphson on log data (4.3)", choices=("profile", "thesis")),
    Param("window_length", 200, "frames per window (thesis 4.3.4.4: 2 s at 100 Hz)", "frames", low=10, high=10000),
    Param("publish_every_frames", 10, "an estimate every this many frames", "frames", low=1, high=10000),
    Param("zeta", 1.0, "thesis wavelength correction factor applied to the thesis fit (4.3.4.5)", low=0.5, high=2.0),
    Param("local_average_below", 50.0, "thesis local averaging below this mean count per frame (4.3.4.7)",
          "counts", low=0.0, high=1e9),
]


class CurveFitNode(WindowEstimatorNode):
    """Fit each due window of rho-window sums."""

    def __init__(self, **node_kwargs):
        super().__init__("curve_fit", "curve_fit", WINDOW, n_rings=1, params=PARAMS, **node_kwargs)
        self.get_logger().info(f"method {self.p.method}, an estimate every {self.p.publish_every_frames} frames")

    @property
    def method_name(self) -> str:
        return f"curve_fit/{self.p.method}"

    def due(self, item: RingBin) -> bool:
        return (item.last_frame_index + 1) % self.p.publish_every_frames == 0

    def estimate(self, sums: np.ndarray, stamps_ns: np.ndarray, item_duration_s: float) -> TtiEstimate:
        counts = sums[:, 0]
        t_s = (stamps_ns - stamps_ns[-1]) * 1e-9
        if self.p.method == "thesis":
            return fit_thesis(counts, t_s, frame_period_s=item_duration_s, zeta=self.p.zeta,
                              local_average_below=self.p.local_average_below)
        return fit_profile(counts, t_s, frame_period_s=item_duration_s)


def main(args=None) -> int:
    return run(CurveFitNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
