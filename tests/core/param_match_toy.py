"""A toy analytic ring model standing in for the physics in the parameter-matching tests.

Ring 1 holds the direct term C e^{-k r} / r^2 plus a little forward glow; rings 2 and 3 hold
glow fractions that grow with the scattering optical depth b r. 27 toy atmospheres in the order
of thesis table 3.1 (absorption fastest, then scattering, then an arena factor that shifts glow
between the outer rings), with absorption and scattering coefficients near those of our physics
notes (no two atmospheres proportional, which would make their shapes identical). It has the signature of signal_model.ring_bin_means, so the toy set
goes through the same CanonicalSet and tabulate_means code as the real one.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from tti_core.estimators.param_match.canonical_set import (ATMOSPHERES, RANGES_M, VELOCITIES_MPS, BuildSettings,
                                                           CanonicalSet, tabulate_means)

COUNTS_PER_S_PER_MW_SR = 1.2e10  # of the order of the thesis regime (docs/design.md 4: ~50 counts a frame near 2600 m)
TOY_HASH = "toy-rings-1"


@dataclass(frozen=True)
class ToyAtmosphere:
    absorption_per_m: float
    scattering_per_m: float
    arena: float


def toy_atmospheres() -> list[ToyAtmosphere]:
    return [ToyAtmosphere(k, b, g) for g in (0.9, 1.0, 1.1) for b in (3e-4, 5.2e-4, 9e-4) for k in (2.7e-4, 1.09e-3, 2.71e-3)]


def toy_ring_rates(atm: ToyAtmosphere, range_m) -> np.ndarray:
    """Counts/s per mW/sr in the three rings, shape range_m.shape + (3,)."""
    r = np.asarray(range_m, dtype=np.float64)
    depth = atm.scattering_per_m * r
    direct = COUNTS_PER_S_PER_MW_SR * np.exp(-(atm.absorption_per_m + atm.scattering_per_m) * r) / r**2
    glow = COUNTS_PER_S_PER_MW_SR * np.exp(-atm.absorption_per_m * r) / r**2 * (1 - np.exp(-depth))
    return np.stack([direct + 0.5 * glow, 0.35 * glow / atm.arena, 0.15 * glow * atm.arena * (1 + depth)], axis=-1)


def toy_bin_means(atm: ToyAtmosphere, intensity_mw_sr, velocity_mps, range_end_m, n_bins=20, frames_per_bin=10,
                  frame_period_s=0.01) -> np.ndarray:
    """Expected counts (..., n_bins, 3): each bin the sum of frames, each frame the rate at its middle."""
    v = np.asarray(velocity_mps, dtype=np.float64)[..., None]
    r_end = np.asarray(range_end_m, dtype=np.float64)[..., None]
    frames = n_bins * frames_per_bin
    before_end_s = (frames - np.arange(frames) - 0.5) * frame_period_s
    per_frame = toy_ring_rates(atm, r_end + v * before_end_s) * frame_period_s * intensity_mw_sr
    return per_frame.reshape(per_frame.shape[:-2] + (n_bins, frames_per_bin, 3)).sum(axis=-2)


@functools.lru_cache(maxsize=None)
def toy_set(n_atmospheres: int = 27, range_stop: int = RANGES_M.size) -> CanonicalSet:
    """The thesis grid (or its first atmospheres / ranges) tabulated from the toy model."""
    settings = BuildSettings()
    models = toy_atmospheres()[:n_atmospheres]
    means = tabulate_means(toy_bin_means, models, VELOCITIES_MPS, RANGES_M[:range_stop], settings, progress=False)
    return CanonicalSet(means, ATMOSPHERES[:n_atmospheres], VELOCITIES_MPS, RANGES_M[:range_stop], TOY_HASH, settings)


def toy_window(atm_position: int, velocity_mps: float, range_end_m: float, intensity_mw_sr: float) -> np.ndarray:
    """Noiseless expected ring sums (20, 3) of one toy engagement."""
    return toy_bin_means(toy_atmospheres()[atm_position], intensity_mw_sr, velocity_mps, range_end_m)


#: Windows every matcher must turn into an invalid estimate, never an exception: (window, status).
BAD_WINDOWS = [
    (np.ones((19, 3)), "BAD_INPUT"),
    (np.ones(61), "BAD_INPUT"),
    (np.ones((2, 20, 3)), "BAD_INPUT"),
    (np.full((20, 3), np.nan), "BAD_INPUT"),
    (np.where(np.arange(60) == 7, -1.0, 5.0), "BAD_INPUT"),
    (np.zeros((20, 3)), "NO_SIGNAL"),
    ("twenty bins", "BAD_INPUT"),
    (None, "BAD_INPUT"),
]
