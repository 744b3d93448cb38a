"""Angle of arrival and pixel integration rings over all six sensors (thesis 3.1.2, 4.1; docs/design.md 5.1).

AOA: the brightest pixel, refined by a weighted centroid of pixel-centre unit vectors around it
(any sensors the neighbourhood touches). Rings: all pixels, on any sensor, whose centre lies at an
angle from the AOA within [0, r1), [r1, r2), [r2, r3) (default 2.5, 14, 45 degrees), and the rho
window [0, rho) (default 10 degrees). Membership uses cosine thresholds on precomputed pixel
unit vectors. Only the pixels that can lie within reach are looked at: PixelTiles groups them
in square tiles, and a tile is skipped when its bounding cone is out of reach, so one frame's
AOA touches a few hundred pixels and its rings the 15 % of the sphere within 45 degrees (the
result is the same as testing every pixel: a skipped pixel is provably out of reach).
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


#: Side of a PixelTiles tile [pixels]: small enough that a tile's cone is tight (a 45 deg query
#: reads 1.2 times the pixels in reach at 128 x 128), large enough that the tiles are few.
TILE_PIXELS = 8
#: Slack on a tile's reach [rad]: far above the rounding of the cosines, far below a pixel.
TILE_SLACK_RAD = 1e-9
#: The pixels within reach of this many recent anchor pixels are kept (the AOA's peak pixel: a
#: source stays on the same few pixels for many frames) [design].
ANCHOR_CACHE = 16
#: An anchor's pixels serve every AOA this close to its centre [centre pixel pitches]: beyond the
#: centroid's CENTROID_RADIUS_PITCHES, so an AOA always falls within reach of its own peak pixel.
ANCHOR_MARGIN_PITCHES = 2.0
#: Slack on the angle bounds of an anchor's bands [rad]: far above the rounding of an angle
#: from arctan2 (1e-15), far below a pixel (1e-2).
BAND_SLACK_RAD = 1e-9


class PixelTiles:
    """The flat pixels of a SensorArray grouped in square tiles, each with a bounding cone, to find
    every pixel whose centre may lie within an angle of a direction without testing them all.

    Pixels are stored tile by tile (`order`: their flat indices; `x, y, z`: their unit vectors'
    components, contiguous for fast gathers)."""

    def __init__(self, sensor: SensorArray, tile_pixels: int = TILE_PIXELS):
        n = sensor.n_pixels
        face, row, col = np.unravel_index(np.arange(6 * n * n), sensor.shape)
        tiles_per_side = -(-n // tile_pixels)
        tile = (face * tiles_per_side + row // tile_pixels) * tiles_per_side + col // tile_pixels
        self.order = np.argsort(tile, kind="stable")
        counts = np.bincount(tile, minlength=6 * tiles_per_side**2)
        self._starts = np.concatenate(([0], np.cumsum(counts)[:-1]))
        self._counts = counts
        units = sensor.flat_unit_vectors[self.order]
        self.x, self.y, self.z = (np.ascontiguousarray(units[:, k]) for k in range(3))
        centre = np.add.reduceat(units, self._starts)
        self._centres = centre / np.linalg.norm(centre, axis=1, keepdims=True)
        cos_to_centre = np.einsum("ij,ij->i", units, np.repeat(self._centres, counts, axis=0))
        self._radius_rad = np.arccos(np.clip(np.minimum.reduceat(cos_to_centre, self._starts), -1.0, 1.0))

    def positions_within(self, unit: np.ndarray, radius_rad: float) -> np.ndarray:
        """Positions (into order, x, y, z) of the pixels of every tile that may hold a pixel
        centre within radius_rad of the unit vector: a superset of those pixels."""
        reach = np.minimum(radius_rad + self._radius_rad + TILE_SLACK_RAD, np.pi)
        tiles = np.flatnonzero(self._centres @ unit >= np.cos(reach))
        counts = self._counts[tiles]
        return np.repeat(self._starts[tiles] - np.cumsum(counts) + counts, counts) + np.arange(counts.sum())

    def within(self, unit: np.ndarray, radius_rad: float) -> np.ndarray:
        """Sorted flat indices of the pixels positions_within finds."""
        return np.sort(self.order[self.positions_within(unit, radius_rad)])


def cosines_to(xyz, unit: np.ndarray) -> np.ndarray:
    """Dot products of unit vectors given by their components (x, y, z) with a unit vector,
    elementwise in a fixed order: the same bits whichever pixels are taken and on any BLAS (a
    pixel on a ring's edge falls on the same side in ring_sums and membership)."""
    x, y, z = xyz
    return x * unit[0] + y * unit[1] + z * unit[2]


@lru_cache(maxsize=8)
def _sensor(n_pixels: int) -> SensorArray:
    return SensorArray(n_pixels)


@lru_cache(maxsize=8)
def pixel_tiles(sensor: SensorArray) -> PixelTiles:
    """The PixelTiles of a sensor array (made once per size)."""
    return PixelTiles(sensor)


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


@lru_cache(maxsize=256)
def _neighbourhood(sensor: SensorArray, peak: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(background annulus pixels, centroid pixels, the centroid pixels' unit vectors) around a peak
    pixel, flat indices in order: the same ones frame after frame while a source stays on it."""
    units = sensor.flat_unit_vectors
    local = pixel_tiles(sensor).within(units[peak], BACKGROUND_ANNULUS_PITCHES[1] * sensor.pitch_rad)
    cosines = units[local] @ units[peak]
    inner, outer = np.cos(np.multiply(BACKGROUND_ANNULUS_PITCHES, sensor.pitch_rad))
    near = local[cosines > np.cos(CENTROID_RADIUS_PITCHES * sensor.pitch_rad)]
    return local[(cosines <= inner) & (cosines > outer)], near, units[near]


@dataclass(frozen=True)
class _Reach:
    """Pixels that may lie in a disc about an AOA (flat `index`) and, per disc radius, the range
    [start, stop) of them to test, with their unit vectors (3, stop - start): every pixel before
    start is in the disc and none from stop on. Only the bands' unit vectors are kept: a frame
    reads them with the pixels, and what it reads stays in the cache."""

    index: np.ndarray
    bands: tuple[tuple[int, int], ...]
    band_xyz: tuple[np.ndarray, ...]


@lru_cache(maxsize=ANCHOR_CACHE)
def _reach_of_anchor(sensor: SensorArray, anchor: int, radii_rad: tuple[float, ...], margin_rad: float) -> _Reach:
    """The pixels within max(radii_rad) + margin_rad of an anchor pixel, in order of their angle from
    it, for any AOA within margin_rad of the anchor: a pixel closer to the anchor than r - margin
    is within r of the AOA, one farther than r + margin is not (the triangle inequality), so only
    the band between needs its cosine (BAND_SLACK_RAD covers the rounding of the angles)."""
    units = sensor.flat_unit_vectors
    centre = units[anchor]
    index = pixel_tiles(sensor).within(centre, max(radii_rad) + margin_rad)
    angle = np.arctan2(np.linalg.norm(np.cross(units[index], centre), axis=1), units[index] @ centre)
    order = np.argsort(angle, kind="stable")
    index, angle = index[order], angle[order]
    bands = tuple((int(np.searchsorted(angle, r - margin_rad - BAND_SLACK_RAD, side="left")),
                   int(np.searchsorted(angle, r + margin_rad + BAND_SLACK_RAD, side="right"))) for r in radii_rad)
    index = index[:max(stop for _, stop in bands)]  # none beyond can be in a disc
    return _Reach(index, bands, tuple(np.ascontiguousarray(units[index[a:b]].T) for a, b in bands))


def _median(values: np.ndarray) -> float:
    """np.median of a 1-D float array, the same bits, in two numpy calls instead of a dozen (it runs
    once a frame, where each numpy call costs more than the arithmetic)."""
    k = values.size
    if k == 0:
        return float("nan")
    m = k // 2
    if k % 2:
        return float(np.partition(values, m)[m])
    part = np.partition(values, (m - 1, m))
    return float((part[m - 1] + part[m]) / 2)


def estimate_aoa(frame_counts: np.ndarray) -> AoaEstimate:
    """Brightest pixel over the six sensors, refined by a background-subtracted weighted centroid."""
    sensor = sensor_for(frame_counts)
    flat = np.asarray(frame_counts).reshape(-1)
    peak = int(np.argmax(flat))
    annulus, near, near_units = _neighbourhood(sensor, peak)
    background = _median(flat[annulus].astype(float))
    peak_counts = float(flat[peak])
    detected = bool(peak_counts - background > DETECTION_SIGMAS * np.sqrt(max(background, 1.0)))
    weights = np.maximum(flat[near] - background, 0.0)
    direction = weights @ near_units if weights.sum() > 0 else sensor.flat_unit_vectors[peak]
    unit = direction / np.linalg.norm(direction)
    az, el = az_el_from_unit(unit)
    return AoaEstimate(azimuth_rad=float(az), elevation_rad=float(el), unit=unit, detected=detected,
                       peak_index=peak, peak_counts=peak_counts, background_counts=background)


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
        self._reach_rad = np.radians(max(self.radii_deg[-1], self.window_radius_deg))
        # the discs ring_sums counts: [0, r_i) for each ring's outer radius, then the window
        self._disc_radii_rad = tuple(float(r) for r in np.radians(self.radii_deg + (self.window_radius_deg,)))
        self._cos_discs = tuple(self._cos_outer_ascending[::-1]) + (self._cos_window,)
        self._widest_disc = int(np.argmax(self._disc_radii_rad))
        self._anchor_margin_rad = ANCHOR_MARGIN_PITCHES * sensor.pitch_rad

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
        unit = np.asarray(aoa_unit, dtype=float) / np.linalg.norm(aoa_unit)
        return cosines_to(self.sensor.flat_unit_vectors.T, unit)

    def _ring_index(self, cosines: np.ndarray) -> np.ndarray:
        """Ring of each cosine: n_rings minus the outer-radius thresholds below it (n_rings: outside)."""
        return self.n_rings - np.searchsorted(self._cos_outer_ascending, cosines, side="left")

    def _reach(self, unit: np.ndarray, anchor: int | None) -> _Reach:
        """The pixels that may lie in a ring or the window about unit: the anchor pixel's cached
        set, in bands, when unit is within its margin; else those of unit's tiles, all to test."""
        units = self.sensor.flat_unit_vectors
        if anchor is None or units[anchor] @ unit < np.cos(self._anchor_margin_rad):
            tiles = pixel_tiles(self.sensor)
            at = tiles.positions_within(unit, self._reach_rad)
            n_discs = len(self._disc_radii_rad)
            return _Reach(tiles.order[at], ((0, at.size),) * n_discs,
                          (np.stack((tiles.x[at], tiles.y[at], tiles.z[at])),) * n_discs)
        return _reach_of_anchor(self.sensor, anchor, self._disc_radii_rad, self._anchor_margin_rad)

    def ring_sums(self, frame_counts: np.ndarray, aoa_unit, full_scale: int | None = None,
                  anchor: int | None = None) -> FrameRingCounts:
        """Ring and window sums of one (6, N, N) frame with the rings centred on aoa_unit; anchor, a
        flat pixel index near aoa_unit (the AOA's peak pixel), lets the pixels within reach be reused."""
        if sensor_for(frame_counts) != self.sensor:
            raise ValueError(f"frame_counts shape {np.shape(frame_counts)} does not match the ring geometry's "
                             f"{self.sensor.shape}")
        unit = np.asarray(aoa_unit, dtype=float) / np.linalg.norm(aoa_unit)
        reach = self._reach(unit, anchor)
        counts = np.asarray(frame_counts).reshape(-1)[reach.index]
        tested: dict[tuple[int, int], np.ndarray] = {}  # a band's cosines, computed once for the discs sharing it
        disc_sums, disc_pixels, insides = [], [], []
        for cos_r, (start, stop), xyz in zip(self._cos_discs, reach.bands, reach.band_xyz):
            if (start, stop) not in tested:
                tested[start, stop] = cosines_to(xyz, unit)
            inside = tested[start, stop] > cos_r
            disc_sums.append(int(counts[:start].sum(dtype=np.int64)) + int(counts[start:stop][inside].sum(dtype=np.int64)))
            disc_pixels.append(start + int(np.count_nonzero(inside)))
            insides.append(inside)
        saturated = full_scale is not None and counts.size > 0 and int(counts.max()) >= full_scale \
            and self._saturated(counts, *reach.bands[self._widest_disc], insides[self._widest_disc], full_scale)
        n = self.n_rings  # ring i is disc i less disc i - 1
        return FrameRingCounts(sums=np.array([b - a for a, b in zip([0] + disc_sums[:n - 1], disc_sums[:n])], dtype=np.int64),
                               pixels=np.array([b - a for a, b in zip([0] + disc_pixels[:n - 1], disc_pixels[:n])],
                                               dtype=np.int64),
                               window_sum=disc_sums[-1], window_pixels=disc_pixels[-1], saturated=saturated)

    @staticmethod
    def _saturated(counts: np.ndarray, start: int, stop: int, inside: np.ndarray, full_scale: int) -> bool:
        """Whether a pixel of the widest disc (before start, or in its band and inside) reached full_scale."""
        return bool(np.any(counts[:start] >= full_scale) or np.any(counts[start:stop][inside] >= full_scale))
