"""Exact noiseless ring and rho-window means (the canonical set's, the CRLB's and the tests' truth).

For a fixed atmosphere and AOA, a ring's expected count rate is
  C J E(R) [Q_ring(R) + P_ring] + background_ring,
with Q_ring the footprint shares of the ring's pixels applied to the table's per-annulus ratios
(done once, on the table's range nodes) and P_ring the share of the PSF spot in the ring. The
imager renders pixels with the same table interpolation (linear in the ratio between range
nodes), the same analytic direct term and the same Gauss-Legendre frame integration, so these
means equal sums of Imager.expected_frame over the same pixels to float rounding.
"""
from __future__ import annotations

import copy

import numpy as np

from tti_core.physics.imager import Imager
from tti_core.physics.scattering_tables import derive_table, table_for
from tti_core.physics.sensor import check_aoa, unit_from_az_el
from tti_core.validation import check_int, check_positive

from .rings import DEFAULT_RING_RADII_DEG, DEFAULT_WINDOW_RADIUS_DEG, RingGeometry

#: Ranges are evaluated in chunks of this many values (bounds the memory of the spectral sum).
CHUNK = 200_000


class SignalModel:
    """Ring and window count rates of one atmosphere and AOA, per mW/sr of source intensity."""

    def __init__(self, atmosphere, azimuth_rad=0.0, elevation_rad=0.0, ring_radii_deg=DEFAULT_RING_RADII_DEG,
                 window_radius_deg=DEFAULT_WINDOW_RADIUS_DEG, n_pixels=128, frame_period_s=0.01, imager=None):
        az, el = check_aoa(azimuth_rad, elevation_rad)
        self.imager = imager or Imager(n_pixels=n_pixels, frame_period_s=frame_period_s)
        if imager is not None and (imager.sensor.n_pixels != n_pixels or imager.frame_period_s != frame_period_s):
            raise ValueError(f"imager has n_pixels = {imager.sensor.n_pixels} and frame_period_s = "
                             f"{imager.frame_period_s:g}; they must equal n_pixels = {n_pixels} and "
                             f"frame_period_s = {frame_period_s:g}")
        self.atmosphere = atmosphere
        self.frame_period_s = self.imager.frame_period_s
        self.table = table_for(atmosphere)
        self.aoa_unit = unit_from_az_el(az, el)
        self.geometry = RingGeometry(self.imager.sensor, ring_radii_deg, window_radius_deg)
        ring, window = self.geometry.membership(self.aoa_unit)
        n_rings = self.geometry.n_rings
        selector = np.zeros((n_rings + 1, ring.size))
        selector[:n_rings][np.arange(n_rings)[:, None] == ring[None, :]] = 1.0
        selector[n_rings] = window
        fp = self.imager.footprint(az, el)
        shares = (fp.scatter.T @ selector.T).T  # (regions, annuli)
        self._shares = shares
        self._ratio_nodes = self.table.ratio @ shares.T  # (range nodes, regions)
        direct = np.zeros(ring.size)
        direct[fp.direct_index] = fp.direct_weight
        self._direct_share = selector @ direct
        self._background = selector @ self.imager.background_rate
        self._scale = self.imager.calibration

    @property
    def n_rings(self) -> int:
        return self.geometry.n_rings

    def with_atmosphere(self, atmosphere) -> "SignalModel":
        """The same sensor, rings and AOA in another atmosphere, reusing the geometry and the
        footprint (about 5 ms, against 9 ms for a new model: the atmosphere's scattering table)."""
        return self.with_table(derive_table(atmosphere))

    def with_table(self, table) -> "SignalModel":
        """The same sensor, rings and AOA with another atmosphere's scattering table (derived
        already: a projection onto the rings, a fraction of a millisecond)."""
        other = copy.copy(self)
        other.atmosphere = table.atmosphere
        other.table = table
        other._ratio_nodes = table.ratio @ self._shares.T
        return other

    def _rates(self, range_m, direct_irradiance=None) -> np.ndarray:
        """Counts/s per mW/sr of every region (rings, then window) at range_m: shape + (regions,).

        direct_irradiance, if given, is table.direct_irradiance(range_m) computed by the caller.
        """
        r = np.asarray(range_m, dtype=float)
        flat = r.reshape(-1)
        direct = None if direct_irradiance is None else np.asarray(direct_irradiance).reshape(-1)
        out = np.empty((flat.size, self._direct_share.size))
        for start in range(0, flat.size, CHUNK):
            part = flat[start:start + CHUNK]
            ratio = self.table.interpolate(self._ratio_nodes, part)
            e = self.table.direct_irradiance(part) if direct is None else direct[start:start + CHUNK]
            out[start:start + CHUNK] = e[:, None] * (ratio + self._direct_share)
        return (self._scale * out).reshape(r.shape + (self._direct_share.size,))

    def _direct_at(self, range_end_m: np.ndarray, velocity_mps: np.ndarray, times: np.ndarray) -> np.ndarray:
        """table.direct_irradiance at r = range_end - v t for rows (range_end, v) and times (...).

        exp(-k (R - v t)) = exp(-k R) exp(k v t) per spectral bin: one small exponential table per
        distinct velocity and a matrix product, instead of an exponential per range and bin.
        """
        k, w = self.table.extinction_per_m, self.table.normalised_weights
        out = np.empty((range_end_m.size, times.size))
        velocities, which = np.unique(velocity_mps, return_inverse=True)
        for u, v in enumerate(velocities):
            rows = np.flatnonzero(which == u)
            along_time = np.exp(np.multiply.outer(v * times.reshape(-1), k))  # (times, bins)
            out[rows] = (np.exp(-np.multiply.outer(range_end_m[rows], k)) * w) @ along_time.T
        ranges = range_end_m[:, None] - velocity_mps[:, None] * times.reshape(-1)
        return (out / (ranges * ranges)).reshape((range_end_m.size,) + times.shape)

    def ring_rates(self, range_m) -> np.ndarray:
        """Expected counts/s per mW/sr in each ring (instantaneous), shape range_m.shape + (n_rings,)."""
        return self._rates(range_m)[..., : self.n_rings]

    def window_rate(self, range_m) -> np.ndarray:
        """Expected counts/s per mW/sr in the rho window (instantaneous), shape range_m.shape."""
        return self._rates(range_m)[..., self.n_rings]

    @property
    def ring_background_rates(self) -> np.ndarray:
        """Counts/s of the imager's dark and scene background in each ring (not intensity-scaled)."""
        return self._background[: self.n_rings]

    @property
    def window_background_rate(self) -> float:
        return float(self._background[self.n_rings])

    def frame_means(self, intensity_mw_sr, velocity_mps, range_end_m, n_frames: int) -> np.ndarray:
        """Expected counts per frame of every region: broadcast(inputs).shape + (n_frames, regions).

        range_end_m is the range at the end of the last frame; frames in time order.
        """
        n = check_int("n_frames", n_frames, 1, 1_000_000)
        j = np.asarray(intensity_mw_sr, dtype=float)
        v = np.asarray(velocity_mps, dtype=float)
        r_end = np.asarray(range_end_m, dtype=float)
        for name, value in (("intensity_mw_sr", j), ("velocity_mps", v), ("range_end_m", r_end)):
            check_positive(name, np.min(value))
        lead = np.broadcast_shapes(j.shape, v.shape, r_end.shape)
        ends = -self.frame_period_s * np.arange(n - 1, -1, -1)
        times, weights = self.imager.frame_times(ends)  # (frames, nodes), relative to the last frame end
        v_flat = np.broadcast_to(v, lead).reshape(-1)
        r_flat = np.broadcast_to(r_end, lead).reshape(-1)
        out = np.empty((v_flat.size, n, self._direct_share.size))
        rows = max(1, CHUNK // times.size)
        for start in range(0, v_flat.size, rows):
            sl = slice(start, start + rows)
            ranges = r_flat[sl, None, None] - v_flat[sl, None, None] * times
            direct = self._direct_at(r_flat[sl], v_flat[sl], times)
            out[sl] = np.einsum("cfnr,n->cfr", self._rates(ranges, direct), weights)
        signal = out.reshape(lead + out.shape[1:]) * np.broadcast_to(j, lead)[..., None, None]
        return self.frame_period_s * (signal + self._background)

def ring_bin_means(model: SignalModel, intensity_mw_sr, velocity_mps, range_end_m, n_bins=20, frames_per_bin=10):
    """(..., n_bins, n_rings) expected ring counts of bins of frames_per_bin frames, time order.

    range_end_m is the range at the end of the last frame (thesis 3.2.2); leading dimensions are
    the broadcast shape of intensity_mw_sr, velocity_mps and range_end_m.
    """
    bins = check_int("n_bins", n_bins, 1, 100_000)
    per_bin = check_int("frames_per_bin", frames_per_bin, 1, 100_000)
    frames = model.frame_means(intensity_mw_sr, velocity_mps, range_end_m, bins * per_bin)[..., : model.n_rings]
    return frames.reshape(frames.shape[:-2] + (bins, per_bin, model.n_rings)).sum(axis=-2)


def window_frame_means(model: SignalModel, intensity_mw_sr, velocity_mps, range_end_m, n_frames=200):
    """(..., n_frames) expected rho-window counts per frame, time order; conventions of ring_bin_means."""
    return model.frame_means(intensity_mw_sr, velocity_mps, range_end_m, n_frames)[..., model.n_rings]
