"""The solar-blind band in spectral bins: source, filter, detector and the photon-count weights.

Ozone transmission changes by orders of magnitude across 250-290 nm, so the band is carried in
2.5 nm bins (docs/design.md 4; notes 1.3): each bin has a weight, the photoelectrons it yields per joule of
in-band source emission per square metre of effective aperture. A received signal is then
sum_i weight_i * transmission_i, which is what produces spectral hardening (thesis 4.3.4.5).
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from . import constants as c

_GAUSS_NODES, _GAUSS_WEIGHTS = np.polynomial.legendre.leggauss(8)


def planck_spectral_radiance(wavelength_nm, temperature_k: float = c.SOURCE_TEMPERATURE_K):
    """Blackbody spectral radiance B_lambda [W m^-2 sr^-1 nm^-1] (Planck's law)."""
    lam_m = np.asarray(wavelength_nm, dtype=float) * 1e-9
    x = c.PLANCK_J_S * c.SPEED_OF_LIGHT_M_S / (lam_m * c.BOLTZMANN_J_K * temperature_k)
    per_m = 2.0 * c.PLANCK_J_S * c.SPEED_OF_LIGHT_M_S**2 / lam_m**5 / np.expm1(x)
    return per_m * 1e-9


def filter_transmission(wavelength_nm):
    """Solar-blind filter model (a design choice, constants.FILTER_*): Butterworth-shaped passband."""
    x = (np.asarray(wavelength_nm, dtype=float) - c.FILTER_CENTRE_NM) / c.FILTER_HALF_WIDTH_NM
    return c.FILTER_PEAK_TRANSMISSION / (1.0 + x ** (2 * c.FILTER_ORDER))


def quantum_efficiency(wavelength_nm):
    """CsTe-like photocathode quantum efficiency (a design choice, constants.QE_*)."""
    x = (np.asarray(wavelength_nm, dtype=float) - c.QE_PEAK_NM) / c.QE_WIDTH_NM
    return c.QE_PEAK * np.exp(-0.5 * x * x)


def _integrate(func, low_nm: float, high_nm: float, n_sub: int = 16) -> float:
    """Composite 8-point Gauss-Legendre integral of func over [low, high] nm."""
    edges = np.linspace(low_nm, high_nm, n_sub + 1)
    half = 0.5 * np.diff(edges)
    mid = 0.5 * (edges[1:] + edges[:-1])
    lam = mid[:, None] + half[:, None] * _GAUSS_NODES[None, :]
    return float(np.sum(half[:, None] * _GAUSS_WEIGHTS[None, :] * func(lam)))


def in_band_radiance(temperature_k: float = c.SOURCE_TEMPERATURE_K) -> float:
    """Grey-body radiance integrated over the in-band interval (constants.IN_BAND_NM) [W m^-2 sr^-1]."""
    return _integrate(lambda lam: planck_spectral_radiance(lam, temperature_k), *c.IN_BAND_NM)


def detected_photons_per_joule(wavelength_nm):
    """Photoelectrons per joule of incident light: (lambda / h c) x filter x QE."""
    lam = np.asarray(wavelength_nm, dtype=float)
    photons = lam * 1e-9 / (c.PLANCK_J_S * c.SPEED_OF_LIGHT_M_S)
    return photons * filter_transmission(lam) * quantum_efficiency(lam)


@dataclass(frozen=True)
class Band:
    """Spectral bins and their photon-count weights.

    centres_nm, edges_nm: the bins. weights: photoelectrons per joule of in-band source emission
    per m^2 of effective aperture, for each bin (sum_i weights_i x transmission_i x J / R^2 x
    aperture = counts per second). vacuum_response: sum of the weights.
    """

    centres_nm: np.ndarray
    edges_nm: np.ndarray
    weights: np.ndarray

    @property
    def vacuum_response(self) -> float:
        return float(self.weights.sum())


@lru_cache(maxsize=4)
def band(temperature_k: float = c.SOURCE_TEMPERATURE_K) -> Band:
    """The carried band (constants.SPECTRAL_RANGE_NM in SPECTRAL_BIN_NM bins) for a grey-body source."""
    low, high = c.SPECTRAL_RANGE_NM
    n = int(round((high - low) / c.SPECTRAL_BIN_NM))
    edges = np.linspace(low, high, n + 1)
    j_band = in_band_radiance(temperature_k)

    def integrand(lam):
        return planck_spectral_radiance(lam, temperature_k) * detected_photons_per_joule(lam)

    weights = np.array([_integrate(integrand, a, b, n_sub=2) for a, b in zip(edges[:-1], edges[1:])]) / j_band
    for array in (edges, weights):
        array.flags.writeable = False
    centres = 0.5 * (edges[1:] + edges[:-1])
    centres.flags.writeable = False
    return Band(centres_nm=centres, edges_nm=edges, weights=weights)


def response_outside_carried_range(temperature_k: float = c.SOURCE_TEMPERATURE_K) -> float:
    """Fraction of the vacuum response of filter x QE x source that falls outside the carried bins."""

    def integrand(lam):
        return planck_spectral_radiance(lam, temperature_k) * detected_photons_per_joule(lam)

    total = _integrate(integrand, 150.0, 450.0, n_sub=600)
    inside = _integrate(integrand, *c.SPECTRAL_RANGE_NM, n_sub=110)
    return (total - inside) / total
