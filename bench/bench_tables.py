"""Scattering-table costs: kernel generation rate, table derivation, canonical-size ring means.

Reports (bench/results/tables.json): shipped file sizes; the production generation report
(bench/results/tables_generate.json, the output of `tti-tables generate`); the Monte Carlo rate
of a reduced generation measured here; derive_table time, against the einsum formulation it
replaced (baseline, same run); and the time to compute the
ring means of a full canonical set (27 atmospheres x 37 velocities x 177 ranges x 20 bins).

Run: PYTHONPATH=src .venv/bin/python bench/bench_tables.py
"""
from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")  # one core, as the targets are stated; set before numpy loads

import json  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402
from unittest import mock  # noqa: E402

import numpy as np  # noqa: E402
from scipy.interpolate import CubicSpline  # noqa: E402

from tti_core.physics import constants  # noqa: E402
from tti_core.physics import mc_transport as mc  # noqa: E402
from tti_core.physics import scattering_tables as st  # noqa: E402
from tti_core.physics.atmosphere import Atmosphere, preset  # noqa: E402
from tti_core.streams.signal_model import SignalModel, ring_bin_means  # noqa: E402

RESULTS = Path(__file__).resolve().parent / "results"


def einsum_flux(kernel, asymmetry, rayleigh_fraction, absorption_ratio):
    """Baseline: KernelLibrary.dimensionless_flux as it was until 2026-12-14, one einsum per medium
    and the interpolating splines built on every call."""
    f_r = np.atleast_1d(np.asarray(rayleigh_fraction, dtype=float))
    a = np.broadcast_to(np.asarray(absorption_ratio, dtype=float), f_r.shape)
    idx = kernel._nodes(asymmetry)
    mix = CubicSpline(kernel.rayleigh_fraction[idx], np.eye(idx.size))(f_r) if idx.size > 1 else np.ones((f_r.size, 1))
    along_a = CubicSpline(kernel.absorption_nodes, np.eye(kernel.absorption_nodes.size))(a)
    out = np.zeros((f_r.size, kernel.tau.size, kernel.psi_edges_rad.size - 1))
    for node, medium in enumerate(idx):
        out += mix[:, node, None, None] * np.exp(np.einsum("nm,mtp->ntp", along_a, kernel.log_transform[medium]))
    return out * np.exp(-a[:, None, None] * kernel.tau[None, :, None])


def derive_ms(kernel, atmospheres, rounds: int = 5) -> dict:
    """Median and max time (ms) of derive_table over the atmospheres, each derived `rounds` times."""
    times = []
    for _ in range(rounds):
        for atmosphere in atmospheres:
            t0 = time.perf_counter()
            st.derive_table(atmosphere, kernel)
            times.append(time.perf_counter() - t0)
    return {"median": round(1e3 * float(np.median(times)), 2), "max": round(1e3 * max(times), 1)}


def main():
    result = {"kernel_bytes": st.KERNEL_PATH.stat().st_size, "presets_bytes": st.PRESETS_PATH.stat().st_size}
    generate = RESULTS / "tables_generate.json"
    if generate.exists():
        result["production_generation"] = json.loads(generate.read_text())
    # A medium's cost is a fixed part (the exact first order, the diffusion remainder of each batch) plus
    # one per packet: two runs separate them (one run of 5,000 packets, 114 packets/s, was mostly the fixed part).
    seconds = {}
    for packets in (2_000, 8_000):
        t0 = time.perf_counter()
        mc.run_transport(mc.PhaseMixture(0.5, 0.72, constants.RAYLEIGH_GAMMA), packets, seed=3, analytic_first_order=True)
        seconds[packets] = time.perf_counter() - t0
    per_packet = (seconds[8_000] - seconds[2_000]) / 6_000
    fixed = seconds[2_000] - 2_000 * per_packet
    result["mc_packets_per_s_one_core"] = round(1.0 / per_packet)
    result["mc_fixed_s_per_medium"] = round(fixed, 1)
    result["full_kernel_one_core_estimate_s"] = round(len(st.kernel_media()) * (fixed + st.DEFAULT_PACKETS * per_packet))
    kernel = st.load_kernel()
    atmospheres = [preset(n) for n in range(1, 28)] + [Atmosphere(70.0, 8.0, "urban", 500.0)]
    result["derive_table_ms"] = derive_ms(kernel, atmospheres)
    with mock.patch.object(st.KernelLibrary, "dimensionless_flux", einsum_flux):
        result["derive_table_einsum_baseline_ms"] = derive_ms(kernel, atmospheres)
    result["derive_table_speedup"] = round(result["derive_table_einsum_baseline_ms"]["median"]
                                           / result["derive_table_ms"]["median"], 2)
    velocities = np.arange(200.0, 1101.0, 25.0)[:, None]
    ranges = np.arange(100.0, 4501.0, 25.0)[None, :]
    t0 = time.perf_counter()
    for n in range(1, 28):
        means = ring_bin_means(SignalModel(preset(n)), 1.0, velocities, ranges)
    result["canonical_ring_means_s"] = round(time.perf_counter() - t0, 1)
    result["canonical_shape_per_atmosphere"] = list(means.shape)
    result["machine"] = {"cpus": os.cpu_count(), "load_avg_1min": os.getloadavg()[0]}
    RESULTS.mkdir(exist_ok=True)
    (RESULTS / "tables.json").write_text(json.dumps(result, indent=1) + "\n")
    print(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
