"""MISFIT: the goodness-of-fit test's model precisions, its false alarms on clean windows and its
detections (issue 25 item 2).

Usage: PYTHONPATH=src python bench/bench_misfit.py [--cases N] [--reps R] [--bad N] [--continuous N] [--only KEYS]
Writes bench/results/misfit.json. One core, seeded: a rerun gives the same counts.

Model precision (likelihood.PRESET_PRECISION, GROWTH_PRECISION): --atmospheres atmospheres drawn
between the presets' levels (ozone uniform on [10, 100] ppb, visibility log-uniform on [5, 50] km,
a preset arena), each at 10 grid ranges (300 to 4000 m) and velocities; the noiseless ring shape
against the best canonical-set entry, and the noiseless window against the profile fit of
eq. 4.12: sqrt(D / N) = sqrt(2 KL), the relative per-cell error that gives the same deviance.

Clean windows: --cases cases drawn (seeded) from the thesis set's 24,300 (27 atmospheres, 4
velocities, 5 intensities, 45 ranges), --reps Poisson repetitions each on the campaign's fast
path (tti_core.evaluation: the streams of the same frames, as aoa_rings publishes them). A
MISFIT among them is a false alarm. For each estimate the bench also recomputes the test's p with
no model precision (likelihood.fit_p_value(..., precision=0)): what a test of Poisson noise alone
would have flagged.

Bad windows, --bad of each kind (of the same cases, seeded):
- hostile sums, as issue 25's probe sent them: every ring sum and window frame 1e15 ("1e15");
  every cell uniform on [0, 1e15] ("1e15 random"); every cell uniform on [0, 10^u], u uniform on
  [1, 6] per window ("random counts");
- a sensor fault in a clean window: stuck from mid-window (every bin from the 11th, every frame
  from the 101st, repeats the last good one); saturated from mid-window (ring 1 and the window,
  whose pixels hold the source's image, clipped at their mid-window value: the peak pixels reach
  full scale; the outer rings keep growing); a second source (the sum of the means of two thesis
  cases at the same AOA, drawn as one Poisson stream: a second missile, or a flare).
Clean windows off the presets (the offgrid set, --offgrid cases x 2 repetitions): atmospheres
between and beyond the presets, off-boresight AOAs, off-grid ranges and velocities; outside the
presets' prior, so a MISFIT there is the model's limit showing, reported beside the false alarms.

Clean windows from the continuous estimators' own prior (the world set, --world cases x 4
repetitions: atmospheres over the whole prior box, AOAs over the sphere, each case on the model
of its AOA cell as the nodes use it): the continuous estimators' false alarms where their prior
holds, not only on the presets.

Reported per kind: the share MISFIT (detected by the test), and the share still usable (a valid
status, or STREAM_FAULT: one stream's estimate, which the tracker fuses). The real-time continuous
estimators (param_match/continuous, joint/continuous, curve_fit/continuous: about 0.1 s a window)
run on the first --continuous clean windows and on --continuous-bad of each bad kind;
joint/continuous_exact (about 1 s a window, more on bad data) on the first --exact clean windows and
--exact-bad of each bad kind.
"""
import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"  # one core, set before numpy loads BLAS

import argparse  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from dataclasses import replace  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
from scipy.stats import beta  # noqa: E402

from tti_core.estimate import Status  # noqa: E402
from tti_core.estimators.joint.poisson import stream_cells  # noqa: E402
from tti_core.estimators.curve_fit.profile import fit_profile  # noqa: E402
from tti_core.estimators.likelihood import CONTINUOUS_PRECISION, GROWTH_PRECISION, MISFIT_P, PRESET_PRECISION, \
    fit_p_value  # noqa: E402
from tti_core.estimators.param_match.canonical_set import RANGES_M, VELOCITIES_MPS, load_canonical_set  # noqa: E402
from tti_core.evaluation.cases import offgrid_set, thesis_set, world_set  # noqa: E402
from tti_core.evaluation.estimators import ESTIMATORS  # noqa: E402
from tti_core.evaluation.runner import case_draws, case_means  # noqa: E402
from tti_core.evaluation.sampling import draw_fast  # noqa: E402
from tti_core.evaluation.signals import FRAME_PERIOD_S, StreamMeans, frame_end_stamps_s  # noqa: E402
from tti_core.physics import constants as c  # noqa: E402
from tti_core.physics.atmosphere import Atmosphere  # noqa: E402
from tti_core.streams.signal_model import SignalModel, ring_bin_means, window_frame_means  # noqa: E402
from tti_core.tracking import USABLE  # noqa: E402

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
from bench_results import RESULTS, machine, write  # noqa: E402

#: estimator key -> (the data its test sees, the fitted parameters and precision its check_fit call names)
TESTED = {"pm-poisson": ("rings", 4, PRESET_PRECISION), "cf-profile": ("window", 3, GROWTH_PRECISION),
          "joint": ("both", 4, PRESET_PRECISION), "pm-cont": ("rings", 6, CONTINUOUS_PRECISION),
          "joint-cont": ("both", 6, CONTINUOUS_PRECISION), "cf-cont": ("window", 6, CONTINUOUS_PRECISION),
          "joint-cont-exact": ("both", 6, PRESET_PRECISION)}
PRESET_ARENAS = ("rural", "desert", "maritime")
FAST = ("pm-poisson", "cf-profile", "joint")
CONTINUOUS = ("pm-cont", "joint-cont", "cf-cont")
BAD_KINDS = ("1e15", "1e15 random", "random counts", "stuck", "saturated", "second source")
MID_BIN, MID_FRAME = 10, 100


def tested_counts(key: str, draws, k: int) -> np.ndarray:
    """The counts repetition k's test sees: the ring sums, the window frames, or the joint cells."""
    stream = TESTED[key][0]
    if stream == "rings":
        return draws.rings[k].ravel()
    if stream == "window":
        return draws.window[k]
    return stream_cells(draws.rings[k], draws.window[k])[1]


def tally_first(key: str, draws, reps: int, limit: int, into: dict) -> None:
    """tally() on as many of the reps repetitions as keep into's windows within limit."""
    n = min(reps, limit - into.get("windows", 0))
    if n > 0:
        tally(key, draws, n, into)


def upper_95(hits: int, n: int) -> float:
    """One-sided 95 % Clopper-Pearson upper bound of a rate seen hits times in n."""
    return 1.0 if hits >= n else float(beta.ppf(0.95, hits + 1, n - hits))


def tally(key: str, draws, n: int, into: dict) -> None:
    """Run estimator key on the first n repetitions of draws; add its statuses and p-values to into."""
    start = time.process_time()
    estimates = ESTIMATORS[key].estimate(draws, n)
    into["seconds"] = into.get("seconds", 0.0) + time.process_time() - start
    for k, est in enumerate(estimates):
        into["windows"] = into.get("windows", 0) + 1
        into["misfit"] = into.get("misfit", 0) + (est.status == Status.MISFIT)
        into["usable"] = into.get("usable", 0) + (est.status in USABLE and math.isfinite(est.tti_s))
        p0 = fit_p_value(est.fit_cost, tested_counts(key, draws, k), TESTED[key][1], 0.0)
        tested = est.status in (Status.OK, Status.AT_BOUND, Status.STREAM_FAULT, Status.MISFIT)
        into["misfit_without_precision"] = into.get("misfit_without_precision", 0) + (tested and p0 < MISFIT_P)


def bad_draws(kind: str, case, other, means: StreamMeans, reps: int, rng: np.random.Generator):
    """reps windows of a bad kind for case (other: a second case, for the second source)."""
    draws = case_draws(case, means, reps)
    rings, window = draws.rings.astype(np.float64), draws.window.astype(np.float64)
    if kind == "1e15":
        rings, window = np.full_like(rings, 1e15), np.full_like(window, 1e14)
    elif kind == "1e15 random":
        rings, window = rng.uniform(0, 1e15, rings.shape).round(), rng.uniform(0, 1e15, window.shape).round()
    elif kind == "random counts":
        scale = 10.0 ** rng.uniform(1, 6, (reps, 1, 1))
        rings = np.floor(rng.uniform(0, scale + 1, rings.shape))
        window = np.floor(rng.uniform(0, scale[:, 0] + 1, window.shape))
    elif kind == "stuck":
        rings[:, MID_BIN:] = rings[:, MID_BIN - 1:MID_BIN]
        window[:, MID_FRAME:] = window[:, MID_FRAME - 1:MID_FRAME]
    elif kind == "saturated":
        rings[:, :, 0] = np.minimum(rings[:, :, 0], rings[:, MID_BIN - 1:MID_BIN, 0])
        window = np.minimum(window, window[:, MID_FRAME - 1:MID_FRAME])
    else:  # a second source: both cases' means, one Poisson stream
        second = case_means(other)
        both = StreamMeans(rings=means.rings + second.rings, window=means.window + second.window)
        return replace(draws, **{f: getattr(draw_fast(both, reps, case.seed + 1), f) for f in ("rings", "window")})
    return replace(draws, rings=rings, window=window)


def model_precision(n_atmospheres: int, seed: int) -> dict:
    """Percentiles of sqrt(2 KL) of the presets' best entry against atmospheres between them (ring
    shapes), and of eq. 4.12's profile fit against the physics' window (module docstring)."""
    rng = np.random.default_rng([seed, 99])
    cset = load_canonical_set()
    ozone, visibility = c.OZONE_LEVELS_PPB.values(), c.VISIBILITY_LEVELS_KM.values()
    t_s, ranges = frame_end_stamps_s(200), RANGES_M[(RANGES_M >= 300.0) & (RANGES_M <= 4000.0)]
    presets, growth = [], []
    for _ in range(n_atmospheres):
        model = SignalModel(Atmosphere(rng.uniform(min(ozone), max(ozone)),
                                       math.exp(rng.uniform(math.log(min(visibility)), math.log(max(visibility)))),
                                       PRESET_ARENAS[rng.integers(3)]))
        for _ in range(10):
            v, r = rng.choice(VELOCITIES_MPS), rng.choice(ranges)
            h = ring_bin_means(model, 1.0, v, r).ravel()
            p = h / h.sum()
            presets.append(math.sqrt(max(2.0 * float(p @ np.log(p) - np.max(cset.log_p @ p.astype(np.float32))), 0.0)))
            w = window_frame_means(model, 1.0, v, r, n_frames=200)
            fit = fit_profile(w * (1e6 / w.sum()), t_s, frame_period_s=FRAME_PERIOD_S)
            growth.append(math.sqrt(max(fit.fit_cost, 0.0) / 1e6))
    levels = (50, 90, 99, 100)
    return {"samples": len(presets), "percentiles": list(levels),
            "presets_vs_atmospheres_between": [float(x) for x in np.percentile(presets, levels)],
            "growth_model_vs_physics_window": [float(x) for x in np.percentile(growth, levels)],
            "preset_precision": PRESET_PRECISION, "growth_precision": GROWTH_PRECISION}


def summary(counts: dict) -> dict:
    n = counts.get("windows", 0)
    if not n:
        return {"windows": 0}
    return {**counts, "misfit_rate": counts["misfit"] / n, "misfit_rate_upper_95": upper_95(counts["misfit"], n),
            "usable_rate": counts["usable"] / n,
            "misfit_rate_without_precision": counts["misfit_without_precision"] / n}


def merged(previous: dict, rerun: dict, keys: tuple) -> dict:
    """previous with rerun's entries for keys in place of its own, the rerun's time and machine in "reruns"."""
    result = dict(previous)
    for part in ("clean", "offgrid_clean", "world_clean", "bad"):
        result[part] = {**previous[part], **rerun[part]}
    result["reruns"] = previous.get("reruns", []) + [
        {"keys": list(keys), "wall_s": rerun["wall_s"], "machine_before": rerun["machine_before"],
         "machine_after": rerun["machine_after"]}]
    return result


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", type=int, default=2000, help="thesis cases of the clean windows")
    parser.add_argument("--reps", type=int, default=5, help="repetitions of each clean case")
    parser.add_argument("--bad", type=int, default=1000, help="windows of each bad kind")
    parser.add_argument("--continuous", type=int, default=3000,
                        help="clean thesis-set windows for each real-time continuous estimator (3000: a rate "
                             "below 1e-3 shown at 95 % when none is MISFIT)")
    parser.add_argument("--continuous-bad", type=int, default=50,
                        help="windows of each bad kind for each real-time continuous estimator")
    parser.add_argument("--world", type=int, default=150, help="world cases (4 repetitions each) for the "
                                                              "continuous estimators' clean windows in their prior")
    parser.add_argument("--exact", type=int, default=300, help="clean windows for joint/continuous_exact")
    parser.add_argument("--exact-bad", type=int, default=25, help="windows of each bad kind for joint/continuous_exact")
    parser.add_argument("--offgrid", type=int, default=315, help="offgrid cases of the off-preset clean windows")
    parser.add_argument("--atmospheres", type=int, default=30, help="atmospheres of the model precision")
    parser.add_argument("--seed", type=int, default=25)
    parser.add_argument("--only", default="", help="comma-separated estimator keys to rerun, with the other options "
                                                   "as the last full run had them; the other keys and the model "
                                                   "precision are kept from bench/results/misfit.json (for a change "
                                                   "that touches only these estimators)")
    opts = parser.parse_args()
    keys = tuple(opts.only.split(",")) if opts.only else tuple(TESTED)
    if set(keys) - set(TESTED):
        parser.error(f"--only: unknown keys {sorted(set(keys) - set(TESTED))}; known: {', '.join(TESTED)}")
    fast = [key for key in FAST if key in keys]
    continuous = [key for key in CONTINUOUS if key in keys]
    exact = ["joint-cont-exact"] if "joint-cont-exact" in keys else []
    previous = json.loads((RESULTS / "misfit.json").read_text()) if opts.only else None
    before = machine()
    started = time.perf_counter()
    precision = previous["model_precision"] if previous else model_precision(opts.atmospheres, opts.seed)
    print(f"model precision: {precision}", flush=True)
    rng = np.random.default_rng(opts.seed)
    every = thesis_set()
    cases = [every[i] for i in rng.choice(len(every), opts.cases, replace=False)]
    clean = {key: {} for key in keys}
    limits = {**{key: opts.continuous for key in continuous}, **{key: opts.exact for key in exact}}
    for i, case in enumerate(cases):
        if not fast and all(clean[key].get("windows", 0) >= limit for key, limit in limits.items()):
            break  # the capped estimators are done and no uncapped one runs
        means = case_means(case)
        draws = case_draws(case, means, opts.reps)
        for key in fast:
            tally(key, draws, opts.reps, clean[key])
        for key, limit in limits.items():
            tally_first(key, draws, opts.reps, limit, clean[key])
        if i % 100 == 99:
            print(f"clean: {i + 1} cases, {time.perf_counter() - started:.0f} s", flush=True)
    off = {key: {} for key in fast}
    offgrid = offgrid_set()
    for i in rng.choice(len(offgrid), min(opts.offgrid, len(offgrid)), replace=False) if fast else ():
        draws = case_draws(offgrid[i], case_means(offgrid[i]), 2)
        for key in fast:
            tally(key, draws, 2, off[key])
    print(f"offgrid: done, {time.perf_counter() - started:.0f} s", flush=True)
    world = {key: {} for key in continuous}
    for case in world_set()[:opts.world] if continuous else ():
        draws = case_draws(case, case_means(case), 4)
        for key in continuous:
            tally(key, draws, 4, world[key])
    print(f"world: done, {time.perf_counter() - started:.0f} s", flush=True)
    bad = {key: {kind: {} for kind in BAD_KINDS} for key in keys}
    bad_limits = {**{key: opts.continuous_bad for key in continuous}, **{key: opts.exact_bad for key in exact}}
    bad_reps = 5
    for kind in BAD_KINDS:
        kind_rng = np.random.default_rng([opts.seed, BAD_KINDS.index(kind)])
        picks = kind_rng.choice(len(cases), (math.ceil(opts.bad / bad_reps), 2))
        for j, (a, b) in enumerate(picks):
            draws = bad_draws(kind, cases[a], cases[b], case_means(cases[a]), bad_reps, kind_rng)
            for key in fast:
                tally(key, draws, bad_reps, bad[key][kind])
            for key, limit in bad_limits.items():
                tally_first(key, draws, bad_reps, limit, bad[key][kind])
        print(f"{kind}: done, {time.perf_counter() - started:.0f} s", flush=True)
    result = {
        "what": "MISFIT statuses on clean simulated windows (false alarms) and on hostile sums and sensor "
                "faults (detections); bench/bench_misfit.py's docstring defines each kind",
        "misfit_p": MISFIT_P, "model_precision": precision,
        "clean_windows_from": f"{opts.cases} thesis-set cases x {opts.reps} repetitions, seed {opts.seed} "
                              f"({', '.join(CONTINUOUS)}: the first {opts.continuous} windows; joint-cont-exact: "
                              f"the first {opts.exact})",
        "clean": {key: summary(clean[key]) for key in keys},
        "offgrid_clean": {key: summary(off[key]) for key in fast},
        "world_clean_from": f"the first {opts.world} world-set cases x 4 repetitions, each on its AOA cell's model",
        "world_clean": {key: summary(world[key]) for key in continuous},
        "bad": {key: {kind: summary(bad[key][kind]) for kind in BAD_KINDS} for key in keys},
        "wall_s": time.perf_counter() - started, "machine_before": before, "machine_after": machine(),
    }
    if previous:
        result = merged(previous, result, keys)
    out = write("misfit", result)
    for key in keys:
        c = result["clean"][key]
        print(f"{key:16} clean: {c['misfit']} of {c['windows']} MISFIT (rate {c['misfit_rate']:.2g}, 95 % upper "
              f"{c['misfit_rate_upper_95']:.2g}; without the model precision {c['misfit_without_precision']})")
        if key in FAST:
            o = result["offgrid_clean"][key]
            print(f"{'':16} off the presets: {o['misfit']} of {o['windows']} MISFIT")
        if key in CONTINUOUS:
            w = result["world_clean"][key]
            print(f"{'':16} world set: {w['misfit']} of {w['windows']} MISFIT (95 % upper {w['misfit_rate_upper_95']:.2g})")
        for kind in BAD_KINDS:
            b = result["bad"][key][kind]
            if not b["windows"]:
                continue
            print(f"{'':16} {kind:14}: {b['misfit_rate']:6.1%} MISFIT, {b['usable_rate']:6.1%} still usable "
                  f"({b['windows']} windows)")
    print(f"written {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
