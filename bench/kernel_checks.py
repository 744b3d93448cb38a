"""Convergence of scattering kernels (issue 21): flux closure per medium node, smoothness, error jumps.

Compares kernel files with tti_core.physics.kernel_checks: the shipped one and, given with --before,
another (e.g. the kernel before issue 21: `git show <rev>:src/tti_core/physics/data/scattering_kernel.npz`).

Run: PYTHONPATH=src .venv/bin/python bench/kernel_checks.py [--before OLD.npz]  (writes bench/results/kernel_checks.json)
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from tti_core.physics import kernel_checks
from tti_core.physics.scattering_tables import KERNEL_PATH, REGION_EDGES_DEG, read_npz


def summary(path: Path) -> dict:
    arrays = read_npz(path)
    tau = arrays["tau"]
    closure = kernel_checks.closure(arrays)
    z = kernel_checks.smoothness_z(arrays)
    jumps = kernel_checks.error_jumps(arrays)
    worst = np.unravel_index(np.argmax(np.abs(closure - 1)), closure.shape)
    media = [f"f_R {f:g}, g {g:g}" for f, g in zip(arrays["rayleigh_fraction"], arrays["asymmetry"])]
    regions = [f"{lo:g}-{hi:g}" for lo, hi in zip(REGION_EDGES_DEG[:-1], REGION_EDGES_DEG[1:])]  # as region_masks
    return {
        "file": str(path), "bytes": path.stat().st_size, "n_packets": int(arrays["n_packets"]),
        "closure": {
            "range_all_nodes": [round(float(closure.min()), 4), round(float(closure.max()), 4)],
            "range_tau_2.6_to_6.2": [round(float(x), 4) for x in (closure[:, (tau > 2.5) & (tau < 6.3)].min(),
                                                                   closure[:, (tau > 2.5) & (tau < 6.3)].max())],
            "mean_over_media_at_tau": {f"{t:.3g}": round(float(c), 4) for t, c in zip(tau[::3], closure.mean(axis=0)[::3])},
            "worst_node": {"medium": media[worst[0]], "tau": round(float(tau[worst[1]]), 3),
                           "closure": round(float(closure[worst]), 4)},
            "per_medium_max_deviation": {m: round(float(np.abs(c - 1).max()), 4) for m, c in zip(media, closure)},
        },
        "smoothness_z": {"nodes": int(z.size), "share_beyond_3": round(float(np.mean(np.abs(z) > 3)), 5),
                         "max_abs": round(float(np.abs(z).max()), 2), "rms": round(float(np.sqrt(np.mean(z**2))), 3),
                         "largest": [{"medium": media[m], "a": float(arrays["error_absorption_ratios"][e]),
                                      "tau": round(float(tau[t + 2]), 4), "region_deg": regions[r], "z": round(float(z[m, e, t, r]), 2)}
                                     for m, e, t, r in np.argwhere(np.abs(z) >= np.sort(np.abs(z).ravel())[-6])]},
        "error_jumps": {"max": round(float(jumps.max()), 2), "share_above_2": round(float(np.mean(jumps > 2)), 5),
                        "share_above_3": round(float(np.mean(jumps > 3)), 5)},
        "diffusion_tail_share_at_tau_20": ([round(float(x), 3) for x in arrays["diffusion_tail_share"][:, -1]]
                                           if "diffusion_tail_share" in arrays else None),
    }


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--before", type=Path, default=None, help="another kernel file to compare")
    args = parser.parse_args()
    result = {"shipped": summary(KERNEL_PATH)}
    if args.before:
        result["before"] = summary(args.before)
    out = Path(__file__).resolve().parent / "results" / "kernel_checks.json"
    out.write_text(json.dumps(result, indent=1) + "\n")
    print(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
