"""Scattering-table costs: kernel generation rate, table derivation, canonical-size ring means.

Reports (bench/results/tables.json): shipped file sizes; the production generation report
(bench/results/tables_generate.json, the output of `tti-tables generate`); the Monte Carlo rate
of a reduced generation measured here; table_for derivation time; and the time to compute the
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

import numpy as np  # noqa: E402

from tti_core import constants  # noqa: E402
from tti_core import mc_transport as mc  # noqa: E402
from tti_core import scattering_tables as st  # noqa: E402
from tti_core.atmosphere import Atmosphere, preset  # noqa: E402
from tti_core.signal_model import SignalModel, ring_bin_means  # noqa: E402

RESULTS = Path(__file__).resolve().parent / "results"


def main():
    result = {"kernel_bytes": st.KERNEL_PATH.stat().st_size, "presets_bytes": st.PRESETS_PATH.stat().st_size}
    generate = RESULTS / "tables_generate.json"
    if generate.exists():
        result["production_generation"] = json.loads(generate.read_text())
    packets = 20_000
    t0 = time.perf_counter()
    mc.run_transport(mc.PhaseMixture(0.5, 0.72, constants.RAYLEIGH_GAMMA), packets, seed=3)
    seconds = time.perf_counter() - t0
    result["mc_packets_per_s_one_core"] = round(packets / seconds)
    result["full_kernel_one_core_estimate_s"] = round(len(st.kernel_media()) * st.DEFAULT_PACKETS * seconds / packets)
    kernel = st.load_kernel()
    derive = []
    for atmosphere in [preset(n) for n in range(1, 28)] + [Atmosphere(70.0, 8.0, "urban", 500.0)]:
        t0 = time.perf_counter()
        st.derive_table(atmosphere, kernel)
        derive.append(time.perf_counter() - t0)
    result["derive_table_ms"] = {"median": round(1e3 * float(np.median(derive)), 1), "max": round(1e3 * max(derive), 1)}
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
