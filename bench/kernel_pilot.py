"""Pilot of a kernel rebuild (issue 21): single media drawn with the current Monte Carlo at the shipped
kernel's packets and seed, and the convergence checks of bench/kernel_checks.py on them beside the
same media of the shipped kernel. Tells whether a rebuild would meet the targets before paying for it.

Run: PYTHONPATH=src .venv/bin/python bench/kernel_pilot.py 0.75,0.72 1,0 0,0.69  (f_R,g pairs; writes
bench/results/kernel_pilot.json; each medium is kept in /tmp/kernel_pilot_<f_R>_<g>.npz)
"""
from __future__ import annotations

import json
import os
import sys
import time
from pathlib import Path

import numpy as np

from tti_core.physics import constants, kernel_checks
from tti_core.physics import mc_transport as mc
from tti_core.physics import scattering_tables as st


def _z_summary(z: np.ndarray) -> dict:
    return {"share_beyond_3": round(float(np.mean(np.abs(z) > 3)), 4), "max_abs": round(float(np.abs(z).max()), 2),
            "rms": round(float(np.sqrt(np.mean(z**2))), 3), "n": int(z.size)}


def pilot(rayleigh_fraction: float, asymmetry: float, shipped: dict) -> dict:
    out = Path(f"/tmp/kernel_pilot_{rayleigh_fraction:g}_{asymmetry:g}.npz")
    n_packets, seed = int(shipped["n_packets"]), int(shipped["seed"])
    t0 = time.perf_counter()
    st.write_npz(out, st.generate_kernel(n_packets=n_packets, seed=seed,
                                         media=[mc.PhaseMixture(rayleigh_fraction, asymmetry, constants.RAYLEIGH_GAMMA)]))
    seconds = time.perf_counter() - t0
    new = st.read_npz(out)
    m = int(np.flatnonzero(np.isclose(shipped["rayleigh_fraction"], rayleigh_fraction)
                           & np.isclose(shipped["asymmetry"], asymmetry))[0])
    tau = new["tau"]
    closure_new, closure_old = kernel_checks.closure(new)[0], kernel_checks.closure(shipped)[m]
    return {
        "medium": {"f_R": rayleigh_fraction, "g": asymmetry}, "packets": n_packets, "seed": seed,
        "wall_s": round(seconds), "load_avg_1min": round(os.getloadavg()[0], 2),
        "closure": {"pilot_range": [round(float(closure_new.min()), 4), round(float(closure_new.max()), 4)],
                    "shipped_range": [round(float(closure_old.min()), 4), round(float(closure_old.max()), 4)],
                    "pilot_stderr_max": round(float((new["net_flux_stderr"][0] * tau**2).max()), 4),
                    "pilot_beyond_2pct": [[round(float(t), 2), round(float(c), 4)] for t, c in zip(tau, closure_new)
                                          if abs(c - 1) >= 0.02]},
        "smoothness_z": {"pilot": _z_summary(kernel_checks.smoothness_z(new)),
                         "shipped": _z_summary(kernel_checks.smoothness_z(shipped)[m])},
        "error_jump_max_pilot": round(float(kernel_checks.error_jumps(new).max()), 2),
    }


def main():
    media = [tuple(float(x) for x in arg.split(",")) for arg in sys.argv[1:]] or [(0.75, 0.72)]
    shipped = st.read_npz(st.KERNEL_PATH)
    result = {"shipped_kernel_sha256": str(shipped["content_sha256"]), "media": [pilot(f, g, shipped) for f, g in media]}
    out = Path(__file__).resolve().parent / "results" / "kernel_pilot.json"
    out.write_text(json.dumps(result, indent=1) + "\n")
    print(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
