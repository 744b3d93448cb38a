"""Probe: where joint/continuous_exact misses off the grid, which part of its prior is wrong?

Usage: python bench/joint_continuous_parts.py PREFIX [--draws N] [--ozone-max PPB]
On every off-grid case of one setting (PREFIX, e.g. X4; N draws each, the campaign's draws:
runner.case_draws) each window's posterior is split into its two prior parts (posterior_parts).
Prints the 90 % coverage of the mixture (mass PRESET_PRIOR_MASS) and of each part alone, the
share of the missed windows where the presets carry most of the posterior, the median
P(a preset atmosphere), the continuous fit's ozone and visibility (median, and the share at
the prior box's top), and how well a window pins the atmosphere: the median sd of ozone and
ln V at the peak of the expected counts (the continuous fit from the truth). --ozone-max widens
the ozone prior (a study of the box's edge, not a setting).
"""
import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import math  # noqa: E402

import numpy as np  # noqa: E402

from tti_core.estimators.joint.poisson import stream_cells  # noqa: E402
from tti_core.evaluation.cases import offgrid_set  # noqa: E402
from tti_core.evaluation.runner import case_draws, case_means  # noqa: E402
import tti_core.estimators.joint.continuous as jc  # noqa: E402


def window_row(parts, tti_s: float) -> list[float]:
    """(mixture covers, P(presets), continuous part covers, preset part covers, fitted ppb, km)."""
    def covers(lower, upper):
        return float(lower <= tti_s <= upper)

    mixed = parts.estimate()
    head = [covers(mixed.interval_lower_s, mixed.interval_upper_s), parts.preset_weight()]
    presets = covers(parts.presets.interval_lower_s, parts.presets.interval_upper_s)
    if parts.best is None:
        return head + [math.nan, presets, math.nan, math.nan]
    continuous = jc.summary_of(*parts.continuous_cdf)
    return head + [covers(continuous[2], continuous[3]), presets, parts.best.params[3], math.exp(parts.best.params[4])]


def atmosphere_sd(model, case, means) -> np.ndarray:
    """(ozone ppb, ln V) sds of the continuous fit of the expected counts, started at the truth."""
    mode, counts, _ = stream_cells(means.rings, means.window, model.presets.n_bins)
    truth = np.array([math.log(case.intensity_mw_sr), math.log(case.tti_s), math.log(case.velocity_mps),
                      case.ozone_ppb, math.log(case.visibility_km)])
    peak = jc._fit(model, mode, counts, case.arena, truth, jc.OUTER_TOLERANCE_SD)
    return np.sqrt(np.diag(peak.cov))[3:] if peak is not None else np.full(2, math.nan)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("prefix")
    parser.add_argument("--draws", type=int, default=6)
    parser.add_argument("--ozone-max", type=float, default=jc.OZONE_PRIOR_PPB[1])
    a = parser.parse_args(argv)
    jc.OZONE_PRIOR_PPB = (jc.OZONE_PRIOR_PPB[0], a.ozone_max)  # read at call time by the fit and the box
    rows, sds = [], []
    for case in [c for c in offgrid_set() if c.case.startswith(a.prefix + "-")]:
        model = jc.continuous_model(case.azimuth_deg, case.elevation_deg)
        means = case_means(case)
        d = case_draws(case, means, a.draws)
        sds.append(atmosphere_sd(model, case, means))
        rows += [window_row(jc.posterior_parts(d.rings[k], d.window[k], model), case.tti_s) for k in range(a.draws)]
    covered, p_presets, continuous, presets, ozone, visibility = np.array(rows).T
    missed = covered == 0
    print(f"{a.prefix}, ozone prior 0-{a.ozone_max:g} ppb, {covered.size} windows: mixture covers {covered.mean():.3f}, "
          f"the continuous part alone {np.nanmean(continuous):.3f}, the presets alone {presets.mean():.3f}")
    print(f"missed: {missed.sum()}, P(presets) >= 0.5 in {np.mean(p_presets[missed] >= 0.5):.2f} of them; "
          f"median P(presets) {np.median(p_presets):.2f}")
    print(f"continuous fit: ozone median {np.nanmedian(ozone):.1f} ppb ({np.nanmean(ozone >= a.ozone_max - 0.1):.2f} "
          f"at the top), visibility median {np.nanmedian(visibility):.1f} km "
          f"({np.nanmean(visibility >= jc.VISIBILITY_PRIOR_KM[1] - 0.1):.2f} at the top)")
    sd_ozone, sd_log_v = np.nanmedian(np.array(sds), axis=0)
    print(f"pinned by a window (expected counts, median over cases): sd of ozone {sd_ozone:.1f} ppb, of ln V "
          f"{sd_log_v:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
