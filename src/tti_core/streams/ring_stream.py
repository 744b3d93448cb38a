"""The aoa_rings node's computation as a library: frames in, window sums and ring bins out.

Per frame: the AOA (tti_core.streams.rings.estimate_aoa), the rho-window and ring sums centred on it
(RingGeometry.ring_sums), and 10-frame bins of the ring sums (tti_core.streams.bookkeeping.FrameBinner).

The AOA is estimated on the sum of the last `aoa_frames` consecutive frames rather than on the
frame alone. For a dim, distant source a single 10 ms frame holds a handful of counts in its
brightest pixel, so a per-frame AOA wanders by pixels and fails the detection test (a 50 mW/sr
source in ATM 5 is lost beyond about 3 km); summing n frames raises the peak's SNR by sqrt(n)
while the AOA, constant over 0.1 s in every engagement here (thesis 2.6.3), does not move. With
aoa_frames = 1 this is the thesis's per-frame brightest pixel. A gap or a stamp going
backwards empties the sum.
"""
from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np

from tti_core.streams.bookkeeping import FrameBin, FrameBinner
from tti_core.streams.rings import DEFAULT_RING_RADII_DEG, DEFAULT_WINDOW_RADIUS_DEG, AoaEstimate, RingGeometry, \
    FrameRingCounts, estimate_aoa, sensor_for
from tti_core.validation import check_int


@dataclass(frozen=True)
class FrameResult:
    """One frame's AOA and sums, and the ring bin it completed (if any)."""

    frame_index: int
    stamp_ns: int
    aoa: AoaEstimate
    sums: FrameRingCounts
    ring_bin: FrameBin | None


class RingIntegrator:
    """AOA, window sums and ring bins of a stream of (6, N, N) frames."""

    def __init__(self, radii_deg=DEFAULT_RING_RADII_DEG, window_radius_deg: float = DEFAULT_WINDOW_RADIUS_DEG,
                 frames_per_bin: int = 10, aoa_frames: int = 10):
        self.radii_deg = tuple(radii_deg)
        self.window_radius_deg = float(window_radius_deg)
        self.aoa_frames = check_int("aoa_frames", aoa_frames, 1, 1000)
        self.binner = FrameBinner(frames_per_bin)
        self._geometry: RingGeometry | None = None
        self._recent: deque = deque()
        self._sum: np.ndarray | None = None
        self._last_index: int | None = None

    def geometry(self, counts: np.ndarray) -> RingGeometry:
        """The ring geometry for frames of this size (made once per sensor size)."""
        sensor = sensor_for(counts)
        if self._geometry is None or self._geometry.sensor != sensor:
            self._geometry = RingGeometry(sensor, self.radii_deg, self.window_radius_deg)
            self._recent.clear()
            self._sum = None
        return self._geometry

    def _aoa(self, frame_index: int, counts: np.ndarray) -> AoaEstimate:
        """AOA on the sum of the last aoa_frames consecutive frames (this one included)."""
        if self.aoa_frames == 1:
            return estimate_aoa(counts)
        if self._last_index is None or frame_index != self._last_index + 1 or self._sum is None:
            self._recent.clear()
            self._sum = np.zeros(counts.shape, dtype=np.int32)  # 1000 frames of 16-bit counts fit
        frame = np.array(counts, copy=True)  # the caller may reuse its buffer
        self._recent.append(frame)
        self._sum += frame
        if len(self._recent) > self.aoa_frames:
            self._sum -= self._recent.popleft()
        return estimate_aoa(self._sum)

    def add(self, frame_index: int, stamp_ns: int, counts: np.ndarray, full_scale: int | None) -> FrameResult:
        """Process one frame (mono16 counts (6, N, N))."""
        geometry = self.geometry(counts)
        aoa = self._aoa(frame_index, counts)
        self._last_index = frame_index
        sums = geometry.ring_sums(counts, aoa.unit, full_scale, anchor=aoa.peak_index)
        ring_bin = None
        if aoa.detected:
            ring_bin = self.binner.add(frame_index, stamp_ns, sums.sums, sums.pixels, sums.saturated,
                                       aoa.azimuth_rad, aoa.elevation_rad)
        return FrameResult(frame_index, stamp_ns, aoa, sums, ring_bin)
