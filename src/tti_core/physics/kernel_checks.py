"""Convergence checks of a scattering kernel file: flux closure and node-to-node smoothness.

Used by tests/core/test_scattering_tables.py on the shipped kernel and by bench/kernel_checks.py on
any kernel file (the one before issue 21 too, for comparison).
- closure: (direct + scattered net radial flux) tau^2 without absorption, per medium and tau; 1 when
  energy is conserved.
- smoothness_z: each node's Monte Carlo part (kernel minus the exact first order, when the file keeps
  it), as scattered / direct Q = flux tau^2 e^{(1 + a) tau} in each look-angle region, against the
  quadratic in ln tau through its neighbours j +- 1, j +- 2, in units of its own error combined with
  the fit's (propagated from the neighbours' errors): standard normal when the stored errors are
  honest and the nodes sit on a smooth curve.
- error_jumps: each node's relative error over the median of its neighbours' (j +- 1, j +- 2). A
  heavy-tailed estimate shows as one node whose error is many times its neighbours' (one packet
  carrying a node), which the z above forgives because it divides by that error.
"""
from __future__ import annotations

import numpy as np

from .scattering_tables import KernelLibrary, region_masks


def closure(arrays: dict) -> np.ndarray:
    """(media, tau) net-flux closure of a kernel file's arrays (read_npz)."""
    tau = arrays["tau"]
    return (arrays["net_flux"] + np.exp(-tau) / tau**2) * tau**2


def _regions(flux: np.ndarray, masks: np.ndarray) -> np.ndarray:
    return np.einsum("...p,rp->...r", flux, masks.astype(float))


def _region_parts(arrays: dict):
    """Per medium and error absorption ratio: (tau, regions) Monte Carlo parts and their errors."""
    kernel = KernelLibrary.from_arrays(arrays)
    masks = region_masks(kernel.psi_edges_rad)
    for medium in range(kernel.rayleigh_fraction.size):
        for a_index, a in enumerate(kernel.error_absorption_ratios):
            total = _regions(kernel.medium_flux(medium, a), masks)
            if "first_order_flux" in arrays:
                part = total - _regions(arrays["first_order_flux"][medium, a_index].astype(float), masks)
                error = arrays["region_flux_stderr"][medium, a_index].astype(float)
            else:
                part = total
                error = np.sqrt(_regions(arrays["flux_stderr"][medium, a_index].astype(float) ** 2, masks))
            yield kernel, medium, a_index, a, part, error


def error_jumps(arrays: dict) -> np.ndarray:
    """(media, a, tau - 4, regions) relative error of each interior node over its neighbours' median."""
    n_media, n_a = arrays["rayleigh_fraction"].size, arrays["error_absorption_ratios"].size
    n_tau = arrays["tau"].size
    out = np.empty((n_media, n_a, n_tau - 4, len(region_masks(arrays["psi_edges_rad"]))))
    for _, medium, a_index, _, part, error in _region_parts(arrays):
        relative = error / part
        for j in range(2, n_tau - 2):
            out[medium, a_index, j - 2] = relative[j] / np.median(relative[[j - 2, j - 1, j + 1, j + 2]], axis=0)
    return out


def smoothness_z(arrays: dict) -> np.ndarray:
    """(media, a, tau - 4, regions) z of every interior node (see the module docstring).

    Files without first_order_flux or region_flux_stderr (format 2) use the totals and the per-bin
    errors summed in quadrature.
    """
    n_media, n_a = arrays["rayleigh_fraction"].size, arrays["error_absorption_ratios"].size
    tau = arrays["tau"]
    x = np.log(tau)
    out = np.empty((n_media, n_a, tau.size - 4, len(region_masks(arrays["psi_edges_rad"]))))
    for _, medium, a_index, a, part, error in _region_parts(arrays):
        y = np.log(part * (tau**2 * np.exp((1 + a) * tau))[:, None])
        sigma = error / part
        for j in range(2, tau.size - 2):
            near = [j - 2, j - 1, j + 1, j + 2]
            weights = np.linalg.pinv(np.vander(x[near] - x[j], 3))[-1]  # the fit's value at x_j
            residual = y[j] - weights @ y[near]
            out[medium, a_index, j - 2] = residual / np.sqrt(sigma[j] ** 2 + (weights**2) @ sigma[near] ** 2)
    return out
