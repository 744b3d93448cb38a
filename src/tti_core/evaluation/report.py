"""`tti-eval report`: docs/results/ from campaign directories: figures, tables, summary.md.

Inputs are the output directories of `tti-eval run --set thesis` (required), `--set offgrid` and
a full-path run on a subset (optional; its cases are matched by label to the thesis run's), a
campaign with the joint estimator (optional, e.g. thesis-small: where the thesis run is the full
set of the four thesis-study estimators, the joint one is compared on that cut), and
bench/results/eval.json (optional: steady-state costs and batching measurements). Every
number written is computed here from those files; the thesis's own numbers (docs/design.md 8, table 4.1,
5.2.3) are quoted beside ours as constants with their source.
"""
from __future__ import annotations

import gzip
import json
import math
from pathlib import Path

import numpy as np

from tti_core.estimate import INTERVAL_LEVEL

from . import figures
from .cases import THESIS_CELLS, THESIS_INTENSITIES_MW_SR, THESIS_VELOCITIES_MPS
from .estimators import ESTIMATORS
from .metrics import RULE_OF_THUMB, group, pool
from .results import csv_text, read_meta, read_rows, read_timing

#: Thesis 5.2.1 / 5.2.2 (docs/design.md 8): rms (s) at 50 mW/sr per (velocity m/s, range m); CF over converged runs.
THESIS_PM_RMS_S = {(500.0, 2000.0): 0.3, (500.0, 1000.0): 0.1, (250.0, 2000.0): 0.7, (250.0, 1000.0): 0.4,
                   (250.0, 3000.0): 1.5, (250.0, 1500.0): 0.6, (750.0, 3000.0): 0.7, (750.0, 1500.0): 0.1}
THESIS_CF_RMS_S = {(500.0, 2000.0): 1.9, (500.0, 1000.0): 0.2, (250.0, 2000.0): 3.8, (250.0, 1000.0): 0.6,
                   (250.0, 3000.0): 5.0, (250.0, 1500.0): 2.2, (750.0, 3000.0): 2.2, (750.0, 1500.0): 0.3}
#: Thesis table 4.1: curve-fit convergence (%) per intensity (rows) and velocity 250, 500, 750, 1000 m/s.
THESIS_TABLE_4_1 = {5.0: (40.5, 55.4, 63.3, 67.1), 15.0: (48.1, 65.1, 73.3, 76.8), 50.0: (57.0, 75.5, 82.6, 85.5),
                    150.0: (65.6, 83.1, 89.0, 91.0), 500.0: (74.7, 89.3, 93.3, 95.1)}
#: Thesis 5.2.3: CPU seconds per estimate on a DEC Alpha, PM and CF.
THESIS_CPU_S = {"rings": 1.0, "window": 0.3}
#: Largest gzipped per-case results table the report writes (beyond it: the table pooled per cell).
MAX_TABLE_BYTES = 1_000_000
#: Columns of NAME_cells.csv.gz: the cell, then metrics.pool's figures.
CELL_COLUMNS = ("estimator", "velocity_mps", "intensity_mw_sr", "range_m", "tti_s", "cases", "reps",
                "valid_fraction", "mean_tti_s", "bias_s", "rms_s", "within_20pct", "at_bound_fraction",
                "rms_interior_s", "n_interval", "coverage", "coverage_low", "coverage_high",
                "median_interval_width_s", "zms", "mean_confidence", "median_rms_over_crlb")


def _fmt(x, spec: str = ".2f") -> str:
    return "n/a" if x is None or (isinstance(x, float) and math.isnan(x)) else format(x, spec)


def _table(header: list[str], lines: list[list[str]]) -> list[str]:
    return ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)] + ["| " + " | ".join(l) + " |"
                                                                            for l in lines]


def _labels(rows, stream: str | None = None) -> dict[str, str]:
    """Estimator key -> label of the keys present in rows (registry order), optionally of one stream."""
    present = {r["estimator"] for r in rows}
    return {k: e.label for k, e in ESTIMATORS.items() if k in present and (stream is None or e.stream == stream)}


def _compared(rows) -> tuple[dict[str, str], dict[str, str]]:
    """Labels of the estimators the figures compare (all present but pm-exhaustive, the thesis's
    reference), and of those among them with intervals."""
    labels = _labels(rows)
    labels.pop("pm-exhaustive", None)
    return labels, {k: l for k, l in labels.items() if any(r["n_interval"] for r in rows if r["estimator"] == k)}


def headline(rows) -> list[dict]:
    """Per estimator over a whole set: availability, pooled rms, median rms/CRLB, the share of
    (v, J, R) cells meeting the 20 % rule, coverage with its exact band, mean confidence."""
    out = []
    for (key,), members in group(rows, "estimator").items():
        p = pool(members)
        cells = group(members, "velocity_mps", "intensity_mw_sr", "range_m").values()
        meets = np.mean([pool(m)["rms_s"] < RULE_OF_THUMB * m[0]["tti_s"] for m in cells])
        out.append({"estimator": key, **{k: p[k] for k in ("cases", "valid_fraction", "rms_s", "at_bound_fraction",
                                                          "rms_interior_s", "median_rms_over_crlb",
                                                          "coverage", "coverage_band", "zms", "mean_confidence",
                                                          "median_interval_width_s")},
                    "cells_meeting_20pct_rule": float(meets)})
    return out


def paired_wins(rows, improved: str, *rivals: str) -> float:
    """Share of (v, J, R) cells (pooled over atmospheres) where improved has a lower rms than every rival."""
    keys = (improved,) + rivals
    cells = group([r for r in rows if r["estimator"] in keys], "velocity_mps", "intensity_mw_sr", "range_m")
    wins = []
    for members in cells.values():
        rms = {k: pool([m for m in members if m["estimator"] == k])["rms_s"] for k in keys}
        if all(math.isfinite(v) for v in rms.values()):
            wins.append(all(rms[improved] < rms[k] for k in rivals))
    return float(np.mean(wins)) if wins else math.nan


def design8_cells(rows) -> list[dict]:
    """The thesis cells of docs/design.md 8 (50 mW/sr, all 27 atmospheres pooled) for every estimator."""
    out = []
    for velocity, range_m in THESIS_CELLS:
        cell = figures.select(rows, velocity_mps=velocity, range_m=range_m, intensity_mw_sr=50.0)
        entry = {"velocity_mps": velocity, "range_m": range_m, "tti_s": range_m / velocity,
                 "thesis_pm_rms_s": THESIS_PM_RMS_S[(velocity, range_m)],
                 "thesis_cf_rms_s": THESIS_CF_RMS_S[(velocity, range_m)]}
        for (key,), members in group(cell, "estimator").items():
            p = pool(members)
            entry[key] = {"rms_s": p["rms_s"], "bias_s": p["bias_s"], "valid_fraction": p["valid_fraction"],
                          "median_crlb_s": float(np.median([m["crlb_s"] for m in members]))}
        out.append(entry)
    return out


def table_4_1(rows) -> dict[str, dict[float, list[float]]]:
    """Fraction with an estimate (%) per intensity and velocity, pooled over ranges and atmospheres,
    for every curve fitter (the window-stream estimators and the hybrid, which fits the window
    from the rings' seed)."""
    out = {}
    present = {(r["intensity_mw_sr"], r["velocity_mps"]) for r in rows}
    for key in (k for k in _labels(rows) if ESTIMATORS[k].method.startswith("curve_fit/")):
        out[key] = {j: [100.0 * pool(figures.select(rows, key, intensity_mw_sr=j, velocity_mps=v))["valid_fraction"]
                        if (j, v) in present else math.nan for v in THESIS_VELOCITIES_MPS]
                    for j in THESIS_INTENSITIES_MW_SR if any(p[0] == j for p in present)}  # rows of a subset only
    return out


def offgrid_table(rows) -> list[dict]:
    """Per off-grid setting (label prefix X1..X7) and estimator: pooled metrics and median rms/CRLB."""
    out = []
    for (setting, key), members in group([{**r, "setting": r["case"].split("-")[0]} for r in rows],
                                         "setting", "estimator").items():
        p = pool(members)
        first = members[0]
        out.append({"setting": setting, "estimator": key, "ozone_ppb": first["ozone_ppb"],
                    "visibility_km": first["visibility_km"], "arena": first["arena"],
                    "azimuth_deg": first["azimuth_deg"], "elevation_deg": first["elevation_deg"],
                    **{k: p[k] for k in ("cases", "valid_fraction", "rms_s", "median_rms_over_crlb", "coverage",
                                         "within_20pct")}})
    return out


def fast_vs_full(fast_rows, full_rows) -> list[dict]:
    """Per case and estimator of a full-path run: bias and rms of both paths with Monte Carlo
    standard errors (from the fast path's spread) and their difference in standard errors."""
    fast = {(r["case"], r["estimator"]): r for r in fast_rows}
    out = []
    for r in full_rows:
        f = fast.get((r["case"], r["estimator"]))
        if f is None:
            continue
        se_bias = math.hypot(f["sd_s"] / math.sqrt(max(f["n_valid"], 1)), r["sd_s"] / math.sqrt(max(r["n_valid"], 1)))
        out.append({"case": r["case"], "estimator": r["estimator"], "reps_full": r["reps"],
                    "bias_fast_s": f["bias_s"], "bias_full_s": r["bias_s"], "rms_fast_s": f["rms_s"],
                    "rms_full_s": r["rms_s"], "valid_fast": f["valid_fraction"], "valid_full": r["valid_fraction"],
                    "bias_difference_in_se": (r["bias_s"] - f["bias_s"]) / se_bias if se_bias > 0 else math.nan})
    return out


def _write_json(data, path: Path) -> Path:
    def clean(x):
        if isinstance(x, float):
            return None if math.isnan(x) else ("inf" if math.isinf(x) else float(format(x, ".6g")))
        if isinstance(x, dict):
            return {str(k): clean(v) for k, v in x.items()}
        if isinstance(x, (list, tuple)):
            return [clean(v) for v in x]
        return x
    path.write_text(json.dumps(clean(data), indent=1) + "\n")
    return path


def build_figures(rows, out: Path) -> list[Path]:
    """The PNGs of the thesis set (thesis 3.8 to 3.14, 4.10 to 4.14, rms/CRLB, coverage)."""
    pm, cf = _labels(rows, "rings"), _labels(rows, "window")
    pm.pop("pm-exhaustive", None)
    both, intervals = _compared(rows)
    ms = "mean TTI estimate (s)"
    return [
        figures.by_velocity(rows, pm, "mean_tti_s", ms, "Parameter matching: mean TTI estimate vs TTI (cf. thesis fig. 3.8)",
                            out / "fig3_08_pm_mean.png"),
        figures.ozone_effect(rows, pm, "mean_tti_s", ms, "Effect of high-ozone atmospheres on bias, 500 m/s, 50 mW/sr "
                             "(cf. thesis fig. 3.9)", out / "fig3_09_pm_ozone_bias.png"),
        figures.by_velocity(rows, pm, "rms_s", "rms error (s)", "Parameter matching: rms error vs TTI (cf. thesis fig. 3.11)",
                            out / "fig3_11_pm_rms.png"),
        figures.by_atmosphere(rows, pm, "mean_tti_s", ms, "Parameter matching by atmosphere subset, 500 m/s, 50 mW/sr "
                              "(cf. thesis fig. 3.13)", out / "fig3_13_pm_atm_mean.png"),
        figures.by_atmosphere(rows, pm, "rms_s", "rms error (s)", "Parameter matching rms by atmosphere subset "
                              "(cf. thesis fig. 3.14)", out / "fig3_14_pm_atm_rms.png"),
        figures.by_velocity(rows, cf, "valid_fraction", "fraction with an estimate",
                            "Curve fitting: fraction with an estimate vs TTI (cf. thesis fig. 4.10)",
                            out / "fig4_10_cf_convergence.png"),
        figures.by_velocity(rows, cf, "mean_tti_s", ms, "Curve fitting: mean TTI estimate (estimates only) vs TTI "
                            "(cf. thesis fig. 4.11)", out / "fig4_11_cf_mean.png"),
        figures.by_velocity(rows, cf, "rms_s", "rms error (s)", "Curve fitting: rms error (estimates only) vs TTI "
                            "(cf. thesis fig. 4.12)", out / "fig4_12_cf_rms.png"),
        figures.by_atmosphere(rows, cf, "mean_tti_s", ms, "Curve fitting by atmosphere subset, 500 m/s, 50 mW/sr "
                              "(cf. thesis fig. 4.13)", out / "fig4_13_cf_atm_mean.png"),
        figures.by_atmosphere(rows, cf, "rms_s", "rms error (s)", "Curve fitting rms by atmosphere subset "
                              "(cf. thesis fig. 4.14)", out / "fig4_14_cf_atm_rms.png"),
        figures.against_bound(rows, both, "rms over the Cramer-Rao bound of each estimator's data (median over "
                              "atmospheres)", out / "rms_over_crlb.png"),
        figures.coverage(rows, intervals, INTERVAL_LEVEL, "Coverage of the 90 % intervals, pooled over atmospheres "
                         "and intensities (shaded: exact 95 % band of each curve)", out / "coverage.png"),
    ]


def joint_section(rows, heads: list[dict], meta: dict, out: Path) -> tuple[list[str], list[Path]]:
    """The joint estimator against the single-stream ones on a campaign that ran it (heads: its
    headline): the headline, paired wins, and its rms/CRLB and coverage figures."""
    labels, intervals = _compared(rows)
    paths = [figures.against_bound(rows, labels, f"rms over the Cramer-Rao bound, {meta.get('source')} (median over "
                                   "atmospheres)", out / "joint_rms_over_crlb.png"),
             figures.coverage(rows, intervals, INTERVAL_LEVEL, f"Coverage of the 90 % intervals, {meta.get('source')} "
                              "(shaded: exact 95 % band)", out / "joint_coverage.png")]
    lines = [f"## The joint estimator beside the single-stream ones ({meta.get('source')}, {meta.get('cases')} cases)",
             "", "The same campaign's draws for every estimator; columns as in the headline.", ""]
    lines += headline_table(heads) + [""] + win_lines(rows, "(velocity, intensity, range) cells") + [""]
    return lines, paths


def bench_lines(bench: dict) -> list[str]:
    """The bench's steady-state costs, projection and batching measurements (bench/bench_eval.py)."""
    sample = bench["sample"]
    lines = ["### Steady-state cost per call, and the products batched across a case (bench/bench_eval.py)", "",
             f"One core, one BLAS thread, {sample['cases']} thesis cases sampled uniformly, "
             f"{sample['reps_rings']} ring and {sample['reps_window']} rho windows each (an estimator gets a case's "
             "windows in one call, as in the campaign); load average during the bench "
             f"{bench['machine']['load_average'][0]:.1f} on 2 cores.", ""]
    rows = [[k, f"{c['mean_ms']:.2f}", f"{c['median_ms']:.2f}", f"{c['p90_ms']:.2f}",
             f"{bench['thesis_set_calls'][k]:,}", f"{bench['projected_cpu_s'][k] / 60:.0f}"]
            for k, c in bench["estimator_cost"].items()]
    lines += _table(["estimator", "mean ms", "median ms", "p90 ms", "calls in the thesis set", "CPU min"], rows)
    projected = bench["projected_cpu_s"]
    lines += ["", f"Campaign overhead (means, bounds, draws): {projected['campaign_overhead'] / 60:.1f} CPU min. "
              f"Projected for the four default estimators: {projected['default_estimators_total'] / 60:.0f} CPU min, "
              f"{bench['projected_wall_min_on_2_workers']:.0f} min on 2 free cores.", ""]
    lines += _table(["canonical-set product", "one window at a time (ms)", "50 windows in one GEMM (ms a window)"],
                    [[name, f"{b['per_window_ms']:.2f}", f"{b['batched_per_window_ms']:.3f}"]
                     for name, b in bench["batching"].items()])
    return lines + [""]


def headline_table(heads: list[dict]) -> list[str]:
    """The headline (per estimator over a whole set) as a markdown table."""
    return _table(["estimator", "availability", "rms (s)", "at a bound", "rms not at a bound (s)", "rms/CRLB",
                   "20 % rule", "coverage", "ZMS", "mean confidence"],
                  [[h["estimator"], f"{h['valid_fraction']:.1%}", _fmt(h["rms_s"]), f"{h['at_bound_fraction']:.1%}",
                    _fmt(h["rms_interior_s"]), _fmt(h["median_rms_over_crlb"]),
                    f"{h['cells_meeting_20pct_rule']:.0%}",
                    f"{h['coverage']:.1%} [{h['coverage_band'][0]:.1%}, {h['coverage_band'][1]:.1%}]"
                    if math.isfinite(h["coverage"]) else "no intervals", _fmt(h["zms"]), _fmt(h["mean_confidence"])]
                   for h in heads])


def win_lines(rows, cells: str) -> list[str]:
    """The paired win share of each improved estimator over the thesis one of its stream, as bullets."""
    lines = []
    for improved, rivals, note in (("pm-poisson", ("pm-thesis",), ""),
                                   ("cf-profile", ("cf-thesis",), " (`cf-thesis` over its converged runs only)"),
                                   ("joint", ("pm-poisson", "cf-profile"), ""),
                                   ("joint-cont-exact", ("pm-poisson", "cf-profile"), ""), ("joint-cont-exact", ("joint",), "")):
        share = paired_wins(rows, improved, *rivals)
        if math.isfinite(share):
            than = " and ".join(f"`{r}`" for r in rivals)
            lines.append(f"- `{improved}` has a lower pooled rms than {than} on {share:.0%} of the {cells}{note}.")
    return lines


def summary_tables(rows, offgrid_rows=()) -> dict:
    """The tables summary.md and summary.json share, computed once."""
    return {"headline": headline(rows), "design8_cells": design8_cells(rows), "table_4_1": table_4_1(rows),
            "offgrid_headline": headline(offgrid_rows) if offgrid_rows else []}


def summary_markdown(rows, timing: dict, meta: dict, offgrid: list[dict], agreement: list[dict],
                     figure_paths: list[Path], bench: dict | None = None, offgrid_rows=(),
                     tables: dict | None = None, joint_lines: list[str] = ()) -> str:
    """summary.md: how the campaign ran, the headline per estimator, the thesis's numbers beside ours
    (tables: summary_tables(rows, offgrid_rows), computed here when not given)."""
    tables = tables or summary_tables(rows, offgrid_rows)
    lines = ["# Evaluation results", "",
             f"Generated by `tti-eval report` from `tti-eval run` on `{meta.get('source')}` "
             f"({meta.get('cases')} cases, path `{meta.get('path')}`, estimators {', '.join(meta.get('estimators', []))}; "
             f"physics hash `{str(meta.get('physics_hash'))[:12]}`). The thesis's numbers come from its TWES "
             "simulator, ours from this project's: compare trends, and compare our thesis-faithful "
             "reimplementations with the improved estimators on the same data (docs/design.md 8).", ""]
    if timing:
        resumed, n_chunks = timing.get("resumed_chunks", 0), timing.get("chunks", 0)
        machine = f"({timing['machine']['processor']}, numpy {timing['machine']['numpy']})"
        if resumed and resumed == n_chunks:
            wall = (f"All {n_chunks} chunks of the campaign were reloaded from its checkpoint: the wall time of the "
                    f"runs that computed them is not kept {machine}; CPU minutes below count every chunk.")
        else:
            part = (f" for the {n_chunks - resumed} of {n_chunks} chunks computed in the last run ({resumed} reloaded "
                    "from its checkpoint; CPU minutes below count every chunk)") if resumed else ""
            wall = (f"Campaign wall time {timing['wall_s'] / 60:.1f} min{part} on {timing['workers']} worker "
                    f"process(es) {machine}, noiseless means, Cramer-Rao bounds and Poisson draws included.")
        lines += ["## Cost", "", wall, ""]
        cost = []
        for key, t in timing["estimators"].items():
            stream = ESTIMATORS[key].stream if key in ESTIMATORS else ""
            alpha = THESIS_CPU_S.get(stream)
            cost.append([key, f"{t['calls']:,}", f"{t['ms_per_call']:.2f}", f"{t['seconds'] / 60:.1f}",
                         f"{alpha:g} s" if alpha else "n/a"])
        lines += _table(["estimator", "calls", "ms per call (one core)", "CPU minutes", "thesis (DEC Alpha)"], cost)
        lines.append("")
    if bench:
        lines += bench_lines(bench)
    lines += ["## Headline (whole set)", "",
              "Availability: fraction of repetitions with an estimate. rms pooled over all estimates; "
              "at a bound: fraction of repetitions whose estimate is a search bound (status AT_BOUND: the "
              "data bound TTI from one side only, and the interval says so), with the rms of the others beside; "
              "rms/CRLB: median over cases of rms over the bound of the estimator's own data (rings, "
              f"window, or both for the joint estimator), atmosphere known. Coverage: of the {INTERVAL_LEVEL:.0%} intervals, with its exact 95 % band. "
              "ZMS: mean squared (error / reported standard error), 1 when the standard errors are right. "
              f"20 % rule: share of (velocity, intensity, range) cells, pooled over atmospheres, whose rms is under "
              f"{RULE_OF_THUMB:.0%} of TTI (thesis 5.2.3).", ""]
    lines += headline_table(tables["headline"]) + [""]
    lines += win_lines(rows, "(velocity, intensity, range) cells")
    n_atm = len({r["atmosphere"] for r in rows})
    lines += ["", f"## The thesis's cells (docs/design.md 8), 50 mW/sr, {n_atm} atmospheres pooled", "",
              "rms in seconds; CF thesis over its converged runs with the converged fraction in brackets; "
              f"CRLB: median over the {n_atm} atmospheres of the bound of the stream's data.", ""]
    cells = []
    for c in tables["design8_cells"]:
        def rms(key, with_valid=False):
            e = c.get(key)
            if not e:
                return "n/a"
            return _fmt(e["rms_s"]) + (f" ({e['valid_fraction']:.0%})" if with_valid else "")
        crlb = {s: next((c[k]["median_crlb_s"] for k in c if k in ESTIMATORS and ESTIMATORS[k].stream == s
                         and isinstance(c[k], dict)), math.nan) for s in ("rings", "window")}
        cells.append([f"{c['velocity_mps']:g} m/s, {c['range_m']:g} m (TTI {c['tti_s']:g} s)",
                      f"{c['thesis_pm_rms_s']:g}", rms("pm-thesis"), rms("pm-poisson"), _fmt(crlb["rings"], ".3f"),
                      f"{c['thesis_cf_rms_s']:g}", rms("cf-thesis", True), rms("cf-profile"), _fmt(crlb["window"], ".3f")])
    lines += _table(["cell", "thesis PM", "PM thesis (ours)", "PM Poisson", "CRLB rings", "thesis CF", "CF thesis (ours)",
                     "CF profile", "CRLB window"], cells)
    lines += ["", "## Table 4.1: fraction of curve fits with an estimate (%)", "",
              "Per intensity (rows) and velocity (columns), pooled over ranges and atmospheres; thesis / ours "
              "(the intensities the campaign holds).", ""]
    for key, table in tables["table_4_1"].items():
        lines += [f"`{key}`:", ""]
        lines += _table(["intensity"] + [f"{v:g} m/s" for v in THESIS_VELOCITIES_MPS],
                        [[f"{j:g} mW/sr"] + [f"{t:g} / {_fmt(o, '.1f')}" for t, o in zip(THESIS_TABLE_4_1[j], table[j])]
                         for j in table])
        lines.append("")
    lines += list(joint_lines)
    if offgrid:
        lines += ["## Off the canonical grid (thesis 3.6.1, 5.2.3)", "",
                  "Settings X1..X7 (docs/evaluation.md): atmospheres between and beyond the canonical ones, "
                  "an arena outside the set, non-zero AOA; ranges and velocities off the 25 m and 25 m/s grid. "
                  "X7 is ATM 5 on boresight: off-grid range and velocity only.", ""]
        lines += ["Whole off-grid set, every setting pooled (columns as in the headline):", ""]
        lines += headline_table(tables["offgrid_headline"]) + [""]
        lines += win_lines(offgrid_rows, "(velocity, intensity, range) cells, pooled over the 7 settings")
        lines += ["", "Per setting:", ""]
        lines += _table(["setting", "atmosphere, AOA", "estimator", "availability", "rms (s)", "rms/CRLB", "within 20 %",
                         "coverage"],
                        [[o["setting"], f"O3 {o['ozone_ppb']:g} ppb, V {o['visibility_km']:g} km, {o['arena']}, "
                          f"az {o['azimuth_deg']:g} el {o['elevation_deg']:g}", o["estimator"], f"{o['valid_fraction']:.1%}",
                          _fmt(o["rms_s"]), _fmt(o["median_rms_over_crlb"]), f"{o['within_20pct']:.1%}",
                          _fmt(o["coverage"], ".1%")] for o in offgrid])
        lines.append("")
    if agreement:
        lines += ["## Fast path against full images", "",
                  "The same cases drawn as rendered images reduced by the rings code (full) and as Poisson ring and "
                  "window sums from the noiseless means (fast); difference of the biases in Monte Carlo standard errors.", ""]
        lines += _table(["case", "estimator", "reps (full)", "bias fast", "bias full", "rms fast", "rms full",
                         "difference / se"],
                        [[a["case"], a["estimator"], str(a["reps_full"]), _fmt(a["bias_fast_s"], ".3f"),
                          _fmt(a["bias_full_s"], ".3f"), _fmt(a["rms_fast_s"], ".3f"), _fmt(a["rms_full_s"], ".3f"),
                          _fmt(a["bias_difference_in_se"], ".1f")] for a in agreement])
        lines.append("")
    lines += ["## Figures", ""] + [f"- [{p.name}]({p.name})" for p in figure_paths] + [""]
    return "\n".join(lines)


def _gzip(data: bytes) -> bytes:
    return gzip.compress(data, compresslevel=9, mtime=0)  # mtime 0: reproducible


def _results_table(name: str, source: Path, rows: list[dict], out: Path) -> Path:
    """NAME_results.csv.gz: the campaign's per-case results (rows, read from source); when that is over MAX_TABLE_BYTES
    (the full thesis set: 6 MB), NAME_cells.csv.gz instead: pooled per estimator and (v, J, R)
    cell over the atmospheres, the grain of the figures (the per-case file stays in the campaign
    directory, and a rerun reproduces it byte for byte)."""
    data = _gzip((source / "results.csv").read_bytes())
    if len(data) <= MAX_TABLE_BYTES:
        target = out / f"{name}_results.csv.gz"
        target.write_bytes(data)
        return target
    cells = []
    for (key, velocity, intensity, range_m), members in group(rows, "estimator", "velocity_mps", "intensity_mw_sr",
                                                             "range_m").items():
        p = pool(members)
        cells.append({"estimator": key, "velocity_mps": velocity, "intensity_mw_sr": intensity, "range_m": range_m,
                      "tti_s": members[0]["tti_s"], **p, "coverage_low": p["coverage_band"][0],
                      "coverage_high": p["coverage_band"][1]})
    target = out / f"{name}_cells.csv.gz"
    target.write_bytes(_gzip(csv_text(cells, CELL_COLUMNS).encode()))
    return target


def build_report(thesis_dir, offgrid_dir=None, out_dir="docs/results", full_dir=None, bench_path=None,
                 joint_dir=None) -> list[Path]:
    """Write docs/results: PNGs, summary.md, summary.json and the results tables; return the paths."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    rows = read_rows(thesis_dir)
    timing, meta = read_timing(thesis_dir), read_meta(thesis_dir)
    paths = build_figures(rows, out)
    offgrid_rows = read_rows(offgrid_dir) if offgrid_dir else []
    offgrid = offgrid_table(offgrid_rows) if offgrid_rows else []
    if offgrid_rows:
        settings = sorted({r["case"].split("-")[0] for r in offgrid_rows})
        paths.append(figures.offgrid(offgrid_rows, _labels(offgrid_rows), settings,
                                     "Off the canonical grid: rms over CRLB, coverage and availability per setting",
                                     out / "offgrid.png", INTERVAL_LEVEL))
    full_rows = read_rows(full_dir) if full_dir else []
    agreement = fast_vs_full(rows, full_rows) if full_rows else []
    bench = json.loads(Path(bench_path).read_text()) if bench_path else None
    joint_rows = read_rows(joint_dir) if joint_dir else []
    joint_heads = headline(joint_rows) if joint_rows else []
    joint_lines, joint_paths = joint_section(joint_rows, joint_heads, read_meta(joint_dir), out) if joint_rows \
        else ([], [])
    paths += joint_paths
    tables = summary_tables(rows, offgrid_rows)
    (out / "summary.md").write_text(summary_markdown(rows, timing, meta, offgrid, agreement, paths, bench,
                                                     offgrid_rows, tables, joint_lines))
    summary = {"meta": meta, "timing": timing, "bench": bench, **tables, "offgrid": offgrid, "fast_vs_full": agreement,
               "joint_headline": joint_heads}
    written = paths + [out / "summary.md", _write_json(summary, out / "summary.json")]
    for name, source, source_rows in (("thesis", thesis_dir, rows), ("offgrid", offgrid_dir, offgrid_rows),
                                      ("full", full_dir, full_rows), ("joint", joint_dir, joint_rows)):
        if source:
            written.append(_results_table(name, Path(source), source_rows, out))
    return written
