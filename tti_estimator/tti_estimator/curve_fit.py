"""curve_fit: the curve-fitting TTI estimator (thesis ch. 4) as a node.

Subscribes uv/window (the rho = 10 deg window sum of every 100 Hz frame), keeps a sliding
window of 200 frames (2 s, reset on gaps) and publishes tti/curve_fit/estimate and
tti/curve_fit/confidence every `publish_every_frames` frames once the window is full. The
publishing frames are those whose index is a multiple of publish_every_frames minus one, so a
replay or a restarted node estimates on exactly the same windows.

method:
- continuous (the default): the window's last 200 frames on the continuous-atmosphere model,
  the atmosphere marginalized (tti_core.estimators.curve_fit.continuous; a few ms to a few
  hundred ms a window), in a worker process (estimator_worker) as param_match's continuous
  method, with the model of the AOA cell the window frames report; every_window false: the
  newest window whenever the worker is free (windows_superseded on /diagnostics), true: every
  window in order;
- hybrid: the thesis's proposal (5.5, tti_core.estimators.hybrid): the thesis Newton-Raphson
  started from the coarse-to-fine canonical-set estimate of the ring bins of the same instant.
  For this method only the node also subscribes uv/rings and pairs each window with the 20 ring
  bins ending with its last frame (tti_core.streams.ring_windows); no such bins (lost, bad, or
  the ring stream lag_frames behind): an invalid estimate, STREAM_FAULT, saying why;
- profile: the Poisson profile likelihood of eq. 4.12 (improved, always an estimate);
- thesis: the thesis's Newton-Raphson on log data (4.3), from its arbitrary 2 s guess.

    ros2 run tti_estimator curve_fit
    ros2 run tti_estimator curve_fit --ros-args -p method:=hybrid
"""
from __future__ import annotations

import time
from dataclasses import replace
from functools import partial

import numpy as np

from tti_core.estimate import Estimate, Status
from tti_core.estimators import registry
from tti_core.estimators.curve_fit import continuous as cf_continuous
from tti_core.estimators.curve_fit.profile import fit_profile
from tti_core.estimators.curve_fit.thesis import fit_thesis
from tti_core.estimators.hybrid import fit_hybrid
from tti_core.estimators.param_match.canonical_set import BuildSettings
from tti_core.streams.annuli import WINDOW_OUTER_RADII_DEG
from tti_core.streams.ring_windows import RingWindows
from tti_msgs.msg import RingSums
from tti_ros import qos
from tti_ros.conversions import BadMessage, RingBin, msg_to_ring_bin
from tti_ros.node_main import run
from tti_ros.parameters import Param, ParameterError
from tti_ros.topics import RINGS, WINDOW
from tti_estimator.aoa_models import AoaCell
from tti_estimator.canonical_set_param import canonical_set_param, load_node_set
from tti_estimator.estimator_worker import EstimatorWorker, worker_params
from tti_estimator.window_node import WindowEstimatorNode, window_times_s

CONTINUOUS, HYBRID = "continuous", "hybrid"
#: method parameter values: "curve_fit/<value>" names the estimator in the registry.
METHODS = tuple(e.variant for e in registry.family("curve_fit"))

PARAMS = [
    Param("method", CONTINUOUS, "continuous: the continuous-atmosphere model, the atmosphere marginalized "
          "(improved, calibrated, in a worker process); hybrid: the thesis Newton-Raphson seeded by the coarse "
          "canonical-set estimate of the same instant's ring bins (thesis 5.5; subscribes uv/rings too); profile: "
          "Poisson profile likelihood of eq. 4.12 (always an estimate); thesis: Newton-Raphson on log data (4.3)",
          choices=METHODS),
    *worker_params(CONTINUOUS),
    canonical_set_param(HYBRID),
    Param("lag_frames", 50, "hybrid: frames the window stream may be past a window before its seed's ring bins are "
          "given up (the window's estimate then says so)", "frames", low=1, high=10000),
    Param("window_length", 200, "frames per window (thesis 4.3.4.4: 2 s at 100 Hz; continuous: at least its "
          f"model's {cf_continuous.N_FRAMES})", "frames", low=10, high=10000),
    Param("publish_every_frames", 10, "an estimate every this many frames (hybrid: a multiple of the ring bins' "
          "10 frames)", "frames", low=1, high=10000),
    Param("zeta", 1.0, "thesis wavelength correction factor applied to the thesis and hybrid fits (4.3.4.5)",
          low=0.5, high=2.0),
    Param("local_average_below", 50.0, "thesis and hybrid: local averaging below this mean count per frame "
          "(4.3.4.7)", "counts", low=0.0, high=1e9),
]
#: Frames per ring bin: the canonical set's 10 Hz bins of 100 Hz frames (thesis 3.1.3).
FRAMES_PER_BIN = BuildSettings().frames_per_bin


class CurveFitNode(WindowEstimatorNode):
    """Fit each due window of rho-window sums."""

    def __init__(self, **node_kwargs):
        super().__init__("curve_fit", "curve_fit", WINDOW, n_rings=1, params=PARAMS, **node_kwargs)
        self.cset, self.rings = None, None
        if self.p.method == CONTINUOUS:
            self.aoa = AoaCell(self.p.aoa_grid_deg)
            self.worker = EstimatorWorker(self, self.method_name, self.publish_result, every_window=self.p.every_window,
                                          nice=self.p.worker_nice)
            where = f"in a worker process, models on an AOA grid of {self.p.aoa_grid_deg:g} deg"
        elif self.p.method == HYBRID:
            self.cset = load_node_set(self, self.p.canonical_set_path)
            self.rings = RingWindows(self.cset.settings.n_bins, self.p.lag_frames)
            sub = self.create_subscription(RingSums, RINGS, self._on_rings,
                                           qos.profile("sums", self.p.qos_reliability),
                                           event_callbacks=self.diag.subscription_events(RINGS))
            where = f"seeded from {sub.topic_name}"
        else:
            where = "on the executor's thread"
        self.get_logger().info(f"method {self.p.method} ({where}), an estimate every {self.p.publish_every_frames} "
                               "frames")

    def check_params(self) -> None:
        """ParameterError for a window length or publishing period the method cannot use."""
        if self.p.method == CONTINUOUS and self.p.window_length < cf_continuous.N_FRAMES:
            raise ParameterError(f"window_length = {self.p.window_length} frames is too short for method continuous: "
                                 f"its model takes the last {cf_continuous.N_FRAMES}")
        if self.p.method == HYBRID and self.p.publish_every_frames % FRAMES_PER_BIN:
            raise ParameterError(f"publish_every_frames = {self.p.publish_every_frames} is not accepted for method "
                                 f"hybrid: give a multiple of {FRAMES_PER_BIN}, so that each window ends with a ring bin")

    @property
    def method_name(self) -> str:
        return f"curve_fit/{self.p.method}"

    @property
    def model_outer_radii_deg(self) -> tuple[float, ...] | None:
        return WINDOW_OUTER_RADII_DEG if self.p.method == CONTINUOUS else None

    def due(self, item: RingBin) -> bool:
        return (item.last_frame_index + 1) % self.p.publish_every_frames == 0

    def worker_call(self, sums: np.ndarray, stamps_ns: np.ndarray, item_duration_s: float):
        return partial(cf_continuous.fit_continuous, sums[:, 0], window_times_s(stamps_ns),
                       frame_period_s=item_duration_s)

    def estimate(self, sums: np.ndarray, stamps_ns: np.ndarray, item_duration_s: float) -> Estimate:
        counts, t_s = sums[:, 0], window_times_s(stamps_ns)
        if self.p.method == "thesis":
            return fit_thesis(counts, t_s, frame_period_s=item_duration_s, zeta=self.p.zeta,
                              local_average_below=self.p.local_average_below)
        return fit_profile(counts, t_s, frame_period_s=item_duration_s)

    # hybrid: each due window waits for the ring bins of its instant

    def _publish(self, item: RingBin) -> None:
        if self.rings is None or any(self._saturated):
            super()._publish(item)
            return
        window = (self.window_key(item), self.window.values()[:, 0], self.window.stamps_ns(), item.integration_time_s)
        self._fit_hybrid(self.rings.add_window(item.last_frame_index, window))

    def item_added(self, item: RingBin) -> None:
        if self.rings is not None:  # windows whose ring bins are lag_frames late are given up
            self._fit_hybrid(self.rings.window_stream_at(item.last_frame_index))

    def _on_rings(self, msg: RingSums) -> None:
        try:
            radii = self.cset.settings.ring_radii_deg
            item = msg_to_ring_bin(msg, len(radii), radii)
        except BadMessage as err:
            self.diag.problem(f"bad_ring_message_{err.kind}", f"skipped a malformed ring bin ({err}): no seed from it")
            return
        if item.status == RingSums.STATUS_OK:  # a bin with no source leaves a gap: no seed across it
            self._fit_hybrid(self.rings.add_bin(item.first_frame_index, item.last_frame_index, item.stamp_ns,
                                                item.duration_ns, item.sums))

    def _fit_hybrid(self, paired) -> None:
        for pair in paired:
            key, counts, stamps_ns, frame_period_s = pair.window
            start = time.process_time()
            est = fit_hybrid(pair.rings, counts, window_times_s(stamps_ns), self.cset, frame_period_s=frame_period_s,
                             zeta=self.p.zeta, local_average_below=self.p.local_average_below)
            if pair.rings is None and est.status is Status.STREAM_FAULT:
                est = replace(est, message=f"{est.message}: {pair.reason}")
            self.publish_result(key, est.with_compute_time(time.process_time() - start))


def main(args=None) -> int:
    return run(CurveFitNode, args)


if __name__ == "__main__":
    raise SystemExit(main())
