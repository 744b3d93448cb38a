"""Joint estimator and tracker: latency on one core, and the Cramer-Rao gains of the joint data.

Usage: python bench/bench_joint_tracker.py [--draws N]
- Latency: estimate_joint on fast-path windows of the thesis cells (docs/design.md 8) in ATM 5, 6 and 22
  at 5, 50 and 500 mW/sr (N draws each), after a warm-up, one BLAS thread; param_match/poisson
  and curve_fit/profile on the same windows for scale. Tracker: update() and estimate_at() per call
  over a stream of 20,000 synthetic window estimates.
- Bounds (evaluation.crlb): sd(TTI) of the thesis cells in all 27 atmospheres for the ring
  stream, the window stream and both (frame-level window, with the binomial split), the
  atmosphere known and as a nuisance (ozone, visibility); the gains window / joint and
  rings / joint. And what the joint estimator drops: the window's within-bin frame timing. Its
  information is I(W frames) - I(W bins); the bound without it (what estimate_joint attains at
  best) over the bound with it.
Writes bench/results/joint_tracker.json and prints the summary.
"""
import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"  # one core, set before numpy loads BLAS

import argparse  # noqa: E402
import json  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
from bench_results import machine  # noqa: E402

from tti_core.estimate import Estimate, Status  # noqa: E402
from tti_core.estimators.curve_fit.profile import fit_profile  # noqa: E402
from tti_core.estimators.joint.model import default_model  # noqa: E402
from tti_core.estimators.joint.poisson import estimate_joint  # noqa: E402
from tti_core.estimators.param_match.canonical_set import current_physics_hash, load_canonical_set  # noqa: E402
from tti_core.estimators.param_match.poisson import estimate_poisson  # noqa: E402
from tti_core.evaluation.cases import THESIS_CELLS  # noqa: E402
from tti_core.evaluation.crlb import (KINEMATIC_STEP, central_difference, delta_method_sd,  # noqa: E402
                                      fisher_information, tti_bounds)
from tti_core.evaluation.sampling import draw_fast  # noqa: E402
from tti_core.evaluation.signals import signal_model, stream_means  # noqa: E402
from tti_core.physics.atmosphere import N_PRESETS, preset  # noqa: E402
from tti_core.tracking import TtiTracker  # noqa: E402

OUT = Path(__file__).parent / "results" / "joint_tracker.json"
LATENCY_ATMOSPHERES = (5, 6, 22)
LATENCY_INTENSITIES = (5.0, 50.0, 500.0)


def percentiles(ms) -> dict:
    ms = np.asarray(ms)
    return {"median_ms": float(np.median(ms)), "p90_ms": float(np.percentile(ms, 90)), "max_ms": float(ms.max()),
            "under_5ms_fraction": float(np.mean(ms < 5.0)), "calls": int(ms.size)}


def timed(fn, *args) -> float:
    start = time.perf_counter()
    fn(*args)
    return 1e3 * (time.perf_counter() - start)


def latency(draws_per_case: int) -> dict:
    model, cset = default_model(), load_canonical_set()
    windows = []
    for atm in LATENCY_ATMOSPHERES:
        for v, r in THESIS_CELLS:
            for j in LATENCY_INTENSITIES:
                d = draw_fast(stream_means(signal_model(preset(atm)), j, v, r), draws_per_case, seed=atm)
                windows += [(d.rings[k], d.window[k], d.t_s) for k in range(draws_per_case)]
    methods = {"joint/poisson": lambda z, w, t: estimate_joint(z, w, model),
               "param_match/poisson": lambda z, w, t: estimate_poisson(z, cset),
               "curve_fit/profile": lambda z, w, t: fit_profile(w, t)}
    out = {}
    for name, fn in methods.items():
        for z, w, t in windows[:10]:  # warm-up
            fn(z, w, t)
        out[name] = percentiles([timed(fn, z, w, t) for z, w, t in windows])
    return out


def tracker_latency(n: int = 20_000) -> dict:
    rng = np.random.default_rng(1)
    tracker = TtiTracker()
    stamps = 100_000_000 * np.arange(1, n + 1)
    estimates = [Estimate("bench", Status.OK, tti_s=float(5000.0 - s * 1e-9 + 0.3 * e), standard_error_s=0.3)
                 for s, e in zip(stamps, rng.standard_normal(n))]
    update = [timed(tracker.update, int(s), e) for s, e in zip(stamps, estimates)]
    query = [timed(tracker.estimate_at, int(s) + 50_000_000) for s in stamps[:2000]]
    return {"update": {"median_ms": float(np.median(update)), "p99_ms": float(np.percentile(update, 99))},
            "estimate_at": {"median_ms": float(np.median(query)), "p99_ms": float(np.percentile(query, 99))}}


def bin_level_ratio(atm: int, v, r, j) -> np.ndarray:
    """sd(TTI) bound of the joint data without the window's within-bin timing over the bound with it
    (atmosphere known): the joint information less I(W frames) plus I(W bins)."""
    model = signal_model(preset(atm))

    def data(jj, vv, rr):
        m = stream_means(model, jj, vv, rr)
        return np.concatenate([m.window, m.window_bins], axis=-1), m

    _, m = data(j, v, r)
    a, ring1, d = (m.rings[..., k] for k in range(3))
    b = m.window_bins - a
    joint_obs = np.concatenate([m.window, a, b, m.window_bins, ring1 - b, d], axis=-1)
    weights = np.concatenate([np.ones(200), np.ones(40), -np.ones(20), np.ones(40)])

    def joint(jj, vv, rr):
        mm = stream_means(model, jj, vv, rr)
        aa, rr1, dd = (mm.rings[..., k] for k in range(3))
        bb = mm.window_bins - aa
        return np.concatenate([mm.window, aa, bb, mm.window_bins, rr1 - bb, dd], axis=-1)

    cols = [central_difference(lambda x: joint(x, v, r), j, KINEMATIC_STEP * j),
            central_difference(lambda x: joint(j, v, x), r, KINEMATIC_STEP * r),
            central_difference(lambda x: joint(j, x, r), v, KINEMATIC_STEP * v)]
    jac = np.stack(cols, axis=-1)
    info_frames = fisher_information(joint_obs, jac, weights)
    w_frames, w_bins = jac[..., :200, :], jac[..., 240:260, :]  # window frames, window bins
    timing = fisher_information(m.window, w_frames) - fisher_information(m.window_bins, w_bins)
    grad = np.stack(np.broadcast_arrays(np.zeros_like(r), 1.0 / v, -r / v**2), axis=-1)
    return delta_method_sd(info_frames - timing, grad) / delta_method_sd(info_frames, grad)


def bounds() -> dict:
    v = np.array([c[0] for c in THESIS_CELLS])
    r = np.array([c[1] for c in THESIS_CELLS])
    j = np.full(v.size, 50.0)
    gains = {"window_over_joint_known": [], "rings_over_joint_known": [], "window_over_joint_atm": [],
             "rings_over_joint_atm": [], "bins_over_frames_joint_known": []}
    for atm in range(1, N_PRESETS + 1):
        b = tti_bounds(preset(atm), 0.0, 0.0, j, v, r)
        for kind, values in (("known", b.known), ("atm", b.nuisance)):
            gains[f"window_over_joint_{kind}"] += list(values["window"] / values["joint"])
            gains[f"rings_over_joint_{kind}"] += list(values["rings"] / values["joint"])
        gains["bins_over_frames_joint_known"] += list(bin_level_ratio(atm, v, r, j))
    out = {}
    for name, values in gains.items():
        x = np.asarray(values)
        finite = x[np.isfinite(x)]
        out[name] = {"min": float(finite.min()), "median": float(np.median(finite)), "max": float(finite.max()),
                     "infinite": int(np.count_nonzero(~np.isfinite(x))), "cases": int(x.size)}
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--draws", type=int, default=10)
    args = parser.parse_args(argv)
    before = machine()
    result = {"latency": latency(args.draws), "tracker": tracker_latency(), "crlb_gains_thesis_cells_50mW": bounds(),
              "machine_before": before, "machine_after": machine(), "physics_hash": current_physics_hash(),
              "latency_windows": f"thesis cells x ATM {LATENCY_ATMOSPHERES} x {LATENCY_INTENSITIES} mW/sr x "
                                 f"{args.draws} draws, fast path"}
    OUT.write_text(json.dumps(result, indent=1))
    print(json.dumps(result, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
