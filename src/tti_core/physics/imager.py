"""The six-sensor UV imager: expected frames h and Poisson frames z of an engagement (thesis 2.2).

Expected counts of pixel p in the frame ending at t_end (period T, Gauss-Legendre in time):
  h_p = C J T sum_m g_m E(r_m) [sum_k S_pk Q_k(r_m) + P_p] + T (dark + background x Omega_p),
with C the photometric calibration (aperture x efficiency x band response, constants and
spectrum), J the in-band intensity, E the band-weighted direct irradiance, Q_k the scattered
flux of psi annulus k relative to E (scattering_tables), S the footprint shares and P the PSF
spot (footprint). Counts are Poisson (eq. 2.4 to 2.8), read out as mono16 with saturation at
2^bit_depth - 1.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tti_core.validation import check_int, check_positive, check_range

from . import constants
from .engagement import Engagement
from .footprint import Footprint, footprint
from .scattering_tables import ScatterTable, load_kernel, table_for
from .sensor import SensorArray, check_aoa, unit_from_az_el
from .spectrum import band

#: Means at or below this are sampled as one Poisson total placed multinomially (exact splitting
#: of a Poisson process; fast for the mostly-dark image); larger means pixel by pixel.
POISSON_SPLIT_MEAN = 0.1


@dataclass(frozen=True)
class FrameComponents:
    """Expected counts (6, N, N) of one frame, by origin."""

    direct: np.ndarray
    scattered: np.ndarray
    background: np.ndarray

    @property
    def total(self) -> np.ndarray:
        return self.direct + self.scattered + self.background


@dataclass(frozen=True)
class Frame:
    """A read-out frame: mono16 counts (6, N, N), how many pixels saturated, and its end time."""

    counts: np.ndarray
    saturated_pixels: int
    frame_end_s: float


def sample_poisson(means: np.ndarray, rng: np.random.Generator, split_mean: float = POISSON_SPLIT_MEAN) -> np.ndarray:
    """Independent Poisson counts (int64) for a flat array of means.

    Pixels with mean <= split_mean share one Poisson total that is spread multinomially in
    proportion to their means (the same joint law, at a cost set by the counts, not the pixels).
    The cumulative sum runs over every pixel, the others' means as zeros (adding 0.0 leaves each
    partial sum as it is), so a draw lands on a pixel's own index without gathering the faint ones.
    """
    counts = np.zeros(means.size, dtype=np.int64)
    faint = means <= split_mean
    bright = np.flatnonzero(~faint)
    if bright.size:
        counts[bright] = rng.poisson(means[bright])
    cumulative = np.cumsum(np.where(faint, means, 0.0))
    total = float(cumulative[-1]) if means.size else 0.0
    if total > 0.0:
        n = rng.poisson(total)
        if n:
            draws = rng.random(n) * total
            draws.sort()  # the hits are only counted: in order, the search walks the cumulative sum once (3x faster)
            hits = np.searchsorted(cumulative, draws, side="right")
            last = np.searchsorted(cumulative, total, side="left")  # the last faint pixel with a mean
            counts += np.bincount(np.minimum(hits, last), minlength=means.size)
    return counts


def _cached(cache: dict, key, size: int, build):
    """cache[key], built on first use; the oldest entry goes when size entries are held."""
    if key not in cache:
        if len(cache) >= size:
            del cache[next(iter(cache))]
        cache[key] = build()
    return cache[key]


class Imager:
    """Six N x N sensors with optics blur, integration period, calibration, noise and readout.

    n_pixels >= 8; frame_period_s in (0, 1]; psf_sigma_px: Gaussian PSF sigma in centre pixel
    pitches; dark_cps: dark counts per pixel per second; background_cps_per_sr: uniform scene
    background [counts s^-1 sr^-1]; bit_depth 1..16 (mono16 readout); aperture_efficiency_m2: the photometric
    calibration constant; time_nodes: Gauss-Legendre nodes per frame period.
    """

    def __init__(self, n_pixels: int = 128, frame_period_s: float = 0.01, psf_sigma_px: float = 0.6,
                 dark_cps: float = 0.0, background_cps_per_sr: float = 0.0, bit_depth: int = 16,
                 aperture_efficiency_m2: float = constants.APERTURE_EFFICIENCY_M2, time_nodes: int = 4):
        self.sensor = SensorArray(n_pixels)
        self.frame_period_s = check_positive("frame_period_s", frame_period_s, "s", 1.0)
        self.psf_sigma_px = check_positive("psf_sigma_px", psf_sigma_px, "px", 10.0)
        self.dark_cps = check_range("dark_cps", dark_cps, 0.0, 1e9, "counts/s")
        self.background_cps_per_sr = check_range("background_cps_per_sr", background_cps_per_sr, 0.0, 1e12, "counts/s/sr")
        self.bit_depth = check_int("bit_depth", bit_depth, 1, 16)
        self.aperture_efficiency_m2 = check_positive("aperture_efficiency_m2", aperture_efficiency_m2, "m^2", 1.0)
        nodes, weights = np.polynomial.legendre.leggauss(check_int("time_nodes", time_nodes, 1, 16))
        self._time_offsets = 0.5 * self.frame_period_s * (nodes - 1.0)  # relative to the frame end
        self._time_weights = 0.5 * weights
        self._footprints: dict = {}
        self._renderers: dict = {}

    @property
    def full_scale(self) -> int:
        """The saturation level, 2^bit_depth - 1 counts."""
        return 2**self.bit_depth - 1

    @property
    def calibration(self) -> float:
        """C: counts per second per mW/sr of in-band intensity per m^-2 of band-normalised irradiance.

        aperture_efficiency_m2 x band response (photoelectrons per joule per m^2) x 1e-3 W/mW.
        """
        return self.aperture_efficiency_m2 * band().vacuum_response * 1e-3

    def frame_times(self, frame_end_s):
        """(times, weights): Gauss-Legendre nodes of the frames ending at frame_end_s (..., nodes)."""
        t = np.asarray(frame_end_s, dtype=float)[..., None] + self._time_offsets
        return t, self._time_weights

    @property
    def background_rate(self) -> np.ndarray:
        """Flat per-pixel background rate [counts/s]: dark plus scene background x solid angle."""
        return self.dark_cps + self.background_cps_per_sr * self.sensor.solid_angles.reshape(-1)

    def footprint(self, azimuth_rad: float, elevation_rad: float) -> Footprint:
        """The (cached) footprint of a source at this AOA on the kernel's psi annuli."""
        az, el = check_aoa(azimuth_rad, elevation_rad)
        return _cached(self._footprints, (az, el), 32, lambda: footprint(
            self.sensor, unit_from_az_el(az, el), load_kernel().psi_edges_rad, self.psf_sigma_px * self.sensor.pitch_rad))

    def renderer(self, engagement: Engagement) -> "FrameRenderer":
        """The (cached) per-engagement renderer; all frames of an engagement share it."""
        return _cached(self._renderers, engagement, 8, lambda: FrameRenderer(self, engagement))

    def expected_components(self, engagement: Engagement, frame_end_s: float) -> FrameComponents:
        """Expected counts of the frame ending at frame_end_s, split into direct, scattered, background."""
        return self.renderer(engagement).components(frame_end_s)

    def expected_frame(self, engagement: Engagement, frame_end_s: float) -> np.ndarray:
        """The noiseless frame h: expected counts (6, N, N) of the frame ending at frame_end_s."""
        return self.renderer(engagement).expected(frame_end_s).reshape(self.sensor.shape)

    def noisy_frame(self, engagement: Engagement, frame_end_s: float, rng: np.random.Generator) -> Frame:
        """A Poisson frame z (mono16, saturated at full scale) ending at frame_end_s."""
        return self.renderer(engagement).sample(frame_end_s, rng)


class FrameRenderer:
    """Precomputed rendering of one engagement: per frame, a few range evaluations and one sparse product."""

    def __init__(self, imager: Imager, engagement: Engagement):
        self.imager = imager
        self.engagement = engagement
        self.table: ScatterTable = table_for(engagement.atmosphere)
        self.footprint = imager.footprint(engagement.azimuth_rad, engagement.elevation_rad)
        self.scale = imager.calibration * engagement.intensity_mw_sr * imager.frame_period_s
        self.background = imager.background_rate * imager.frame_period_s
        self.n_flat = imager.sensor.flat_unit_vectors.shape[0]

    def irradiance(self, frame_end_s: float) -> tuple[float, np.ndarray]:
        """Frame means of the direct irradiance E and of the annulus fluxes E Q_k [m^-2]."""
        times, weights = self.imager.frame_times(frame_end_s)
        ranges = self.engagement.range_at(times)
        direct = self.table.direct_irradiance(ranges)
        flux = (weights * direct) @ self.table.interpolate(self.table.ratio, ranges)
        return float(weights @ direct), flux

    def components(self, frame_end_s: float) -> FrameComponents:
        direct_mean, flux = self.irradiance(frame_end_s)
        direct = np.zeros(self.n_flat)
        direct[self.footprint.direct_index] = self.scale * direct_mean * self.footprint.direct_weight
        shape = self.imager.sensor.shape
        return FrameComponents(direct=direct.reshape(shape), scattered=(self.scale * (self.footprint.scatter @ flux)).reshape(shape),
                               background=self.background.reshape(shape))

    def expected(self, frame_end_s: float) -> np.ndarray:
        """Flat expected counts of the frame ending at frame_end_s."""
        direct_mean, flux = self.irradiance(frame_end_s)
        means = self.footprint.scatter @ (self.scale * flux) + self.background
        means[self.footprint.direct_index] += self.scale * direct_mean * self.footprint.direct_weight
        return means

    def sample(self, frame_end_s: float, rng: np.random.Generator) -> Frame:
        counts = sample_poisson(self.expected(frame_end_s), rng)
        full = self.imager.full_scale
        saturated = int(np.count_nonzero(counts >= full))
        readout = np.minimum(counts, full).astype(np.uint16)
        return Frame(counts=readout.reshape(self.imager.sensor.shape), saturated_pixels=saturated,
                     frame_end_s=float(frame_end_s))
