"""A scenario played frame by frame: what the uv_imager node publishes, without ROS.

Frame k (0-based) integrates over [t0 + k T, t0 + (k + 1) T] and is stamped at its end; its
noise comes from a generator seeded by (seed, k), so any frame can be regenerated on its own
and a run is the same whatever the pacing (docs/design.md 3: deterministic for a given seed).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tti_core.physics.atmosphere import preset_number
from tti_core.physics.engagement import Engagement
from tti_core.physics.imager import Frame, Imager
from tti_core.physics.scattering_tables import table_for
from tti_core.physics.scenario import Scenario


@dataclass(frozen=True)
class Truth:
    """The engagement's truth at a frame's end stamp."""

    frame_index: int
    stamp_s: float
    tti_s: float
    range_m: float


class Simulation:
    """Frames and truth of one scenario."""

    def __init__(self, scenario: Scenario, start_time_s: float | None = None):
        self.scenario = scenario
        self.start_time_s = scenario.start_time_s if start_time_s is None else float(start_time_s)
        self.atmosphere = scenario.make_atmosphere()
        # frame 0 integrates from one frame period before its end, where the range is the start range
        table_m = table_for(self.atmosphere).max_range_m
        travel_m = scenario.velocity_mps * scenario.frame_period_s
        if scenario.start_range_m_effective > table_m - travel_m:
            raise ValueError(f"start range {scenario.start_range_m_effective:g} m is beyond this atmosphere's "
                             f"scattering table: accepted start_range_m <= {table_m - travel_m:g} m (the table's "
                             f"{table_m:g} m less the first frame's travel, {travel_m:g} m; lower start_range_m, "
                             "start_tti_s or velocity_mps, or raise visibility_km)")
        self.atmosphere_index = preset_number(self.atmosphere) or 0
        self.imager = Imager(n_pixels=scenario.n_pixels, frame_period_s=scenario.frame_period_s,
                             psf_sigma_px=scenario.psf_sigma_px, dark_cps=scenario.dark_counts_per_pixel_s,
                             bit_depth=scenario.bit_depth)
        self.engagement = Engagement(scenario.intensity_mw_sr, scenario.velocity_mps,
                                     scenario.start_range_m_effective, np.radians(scenario.azimuth_deg),
                                     np.radians(scenario.elevation_deg), self.atmosphere,
                                     reference_time_s=self.frame_end_s(0))
        self.n_frames = scenario.n_frames

    def frame_end_s(self, k: int) -> float:
        """End-of-integration stamp of frame k [s]."""
        return self.start_time_s + (k + 1) * self.scenario.frame_period_s

    def frame(self, k: int) -> Frame:
        """The noisy frame k (mono16 counts, saturation count)."""
        rng = np.random.default_rng([self.scenario.seed, k])
        return self.imager.noisy_frame(self.engagement, self.frame_end_s(k), rng)

    def expected_frame(self, k: int) -> np.ndarray:
        """The noiseless frame k (expected counts)."""
        return self.imager.expected_frame(self.engagement, self.frame_end_s(k))

    def truth(self, k: int) -> Truth:
        t = self.frame_end_s(k)
        return Truth(k, t, float(self.engagement.tti_at(t)), float(self.engagement.range_at(t)))
