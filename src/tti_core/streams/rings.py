"""Angle of arrival and pixel integration rings over all six sensors (thesis 3.1.2, 4.1; docs/design.md 5.1).

AOA: the brightest pixel, refined by a weighted centroid of pixel-centre unit vectors around it
(any sensors the neighbourhood touches). Rings: all pixels, on any sensor, whose centre lies at an
angle from the AOA within [0, r1), [r1, r2), [r2, r3) (default 2.5, 14, 45 degrees), and the rho
window [0, rho) (default 10 degrees). Membership uses cosine thresholds on precomputed pixel
unit vectors, so one frame costs a matrix-vector product and a few comparisons.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from tti_core.physics.sensor import SensorArray, az_el_from_unit
from tti_core.validation import check_range

DEFAULT_RING_RADII_DEG = (2.5, 14.0, 45.0)
DEFAULT_WINDOW_RADIUS_DEG = 10.0
#: Centroid neighbourhood radius and background annulus, in centre pixel pitches [design].
CENTROID_RADIUS_PITCHES = 1.6
BACKGROUND_ANNULUS_PITCHES = (3.0, 6.0)
#: A source is declared when the peak exceeds the local background by this many Poisson sigmas.
DETECTION_SIGMAS = 5.0


@lru_cache(maxsize=8)
def _sensor(n_pixels: int) -> SensorArray:
    return SensorArray(n_pixels)


def sensor_for(frame_counts: np.ndarray) -> SensorArray:
    """The SensorArray matching a (6, N, N) frame; ValueError for any other shape."""
    shape = np.shape(frame_counts)
    if len(shape) != 3 or shape[0] != 6 or shape[1] != shape[2]:
        raise ValueError(f"frame_counts shape {shape} is not accepted: expected (6, N, N)")
    return _sensor(shape[1])


@dataclass(frozen=True)
class AoaEstimate:
    """Estimated angle of arrival; detected is False when the peak is not above the noise."""

    azimuth_rad: float
    elevation_rad: float
    unit: np.ndarray
    detected: bool
    peak_index: int
    peak_counts: float
    background_counts: float


def estimate_aoa(frame_counts: np.ndarray) -> AoaEstimate:
    """Brightest pixel over the six sensors, refined by a background-subtracted weighted centroid."""
    sensor = sensor_for(frame_counts)
    counts = np.asarray(frame_counts, dtype=float).reshape(-1)
    units = sensor.flat_unit_vectors
    peak = int(np.argmax(counts))
    cosines = units @ units[peak]
    inner, outer = np.cos(np.multiply(BACKGROUND_ANNULUS_PITCHES, sensor.pitch_rad))
    background = float(np.median(counts[(cosines <= inner) & (cosines > outer)]))
    detected = bool(counts[peak] - background > DETECTION_SIGMAS * np.sqrt(max(background, 1.0)))
    near = np.flatnonzero(cosines > np.cos(CENTROID_RADIUS_PITCHES * sensor.pitch_rad))
    weights = np.maximum(counts[near] - background, 0.0)
    direction = weights @ units[near] if weights.sum() > 0 else units[peak]
    unit = direction / np.linalg.norm(direction)
    az, el = az_el_from_unit(unit)
    return AoaEstimate(azimuth_rad=float(az), elevation_rad=float(el), unit=unit, detected=detected,
                       peak_index=peak, peak_counts=float(counts[peak]), background_counts=background)


@dataclass(frozen=True)
class FrameRingCounts:
    """Counts (int64) and pixel numbers per ring and in the rho window; saturated if any counted
    pixel reached the readout full scale."""

    sums: np.ndarray
    pixels: np.ndarray
    window_sum: int
    window_pixels: int
    saturated: bool


def check_radii(name: str, radii_deg) -> tuple[float, ...]:
    """Validate ring radii: positive, strictly increasing, at most 180 degrees."""
    radii = tuple(check_range(name, r, 0.0, 180.0, "deg", low_inclusive=False) for r in np.atleast_1d(radii_deg))
    if not radii or any(b <= a for a, b in zip(radii, radii[1:])):
        raise ValueError(f"{name} = {radii} is not accepted: give one or more strictly increasing radii in (0, 180] deg")
    return radii


class RingGeometry:
    """Ring and window membership of every pixel for a given AOA, and ring sums of frames."""

    def __init__(self, sensor: SensorArray, radii_deg=DEFAULT_RING_RADII_DEG,
                 window_radius_deg: float = DEFAULT_WINDOW_RADIUS_DEG):
        self.sensor = sensor
        self.radii_deg = check_radii("radii_deg", radii_deg)
        self.window_radius_deg = check_radii("window_radius_deg", window_radius_deg)[0]
        self._cos_outer_ascending = np.cos(np.radians(self.radii_deg))[::-1].copy()
        self._cos_window = np.cos(np.radians(self.window_radius_deg))

    @property
    def n_rings(self) -> int:
        return len(self.radii_deg)

    def membership(self, aoa_unit) -> tuple[np.ndarray, np.ndarray]:
        """(ring index per flat pixel, n_rings where outside all rings; window mask per flat pixel).

        ring i holds cos(r_i) < cos(angle) <= cos(r_(i-1)): n_rings minus the thresholds below.
        ring_sums applies the same rule to the pixels inside the widest radius only.
        """
        cosines = self._cosines(aoa_unit)
        return self._ring_index(cosines), cosines > self._cos_window

    def _cosines(self, aoa_unit) -> np.ndarray:
        """cos(angle from the AOA) of every flat pixel's centre."""
        return self.sensor.flat_unit_vectors @ (np.asarray(aoa_unit, dtype=float) / np.linalg.norm(aoa_unit))

    def _ring_index(self, cosines: np.ndarray) -> np.ndarray:
        """Ring of each cosine: n_rings minus the outer-radius thresholds below it (n_rings: outside)."""
        return self.n_rings - np.searchsorted(self._cos_outer_ascending, cosines, side="left")

    def ring_sums(self, frame_counts: np.ndarray, aoa_unit, full_scale: int | None = None) -> FrameRingCounts:
        """Ring and window sums of one (6, N, N) frame with the rings centred on aoa_unit."""
        if sensor_for(frame_counts) != self.sensor:
            raise ValueError(f"frame_counts shape {np.shape(frame_counts)} does not match the ring geometry's "
                             f"{self.sensor.shape}")
        counts = np.asarray(frame_counts).reshape(-1)
        cosines = self._cosines(aoa_unit)
        near = np.flatnonzero(cosines > min(self._cos_outer_ascending[0], self._cos_window))  # in a ring or the window
        cosines, counts = cosines[near], counts[near]
        ring = self._ring_index(cosines)
        sums = np.bincount(ring, weights=counts, minlength=self.n_rings + 1)[: self.n_rings]
        pixels = np.bincount(ring, minlength=self.n_rings + 1)[: self.n_rings]
        window = cosines > self._cos_window
        saturated = full_scale is not None and bool(np.any(counts >= full_scale))
        return FrameRingCounts(sums=np.rint(sums).astype(np.int64), pixels=pixels.astype(np.int64),
                        window_sum=int(np.sum(counts[window], dtype=np.int64)),
                        window_pixels=int(np.count_nonzero(window)), saturated=saturated)
