"""`tti-eval report`: figures, tables and summary.md from campaign directories, every number computed."""
import csv
import gzip
import json

import pytest

from tti_core.evaluation.cli import main
from tti_core.evaluation.figures import MAX_BYTES
from tti_core.evaluation import report
from tti_core.evaluation.metrics import group, pool
from tti_core.evaluation.report import THESIS_CF_RMS_S, THESIS_TABLE_4_1, build_report
from tti_core.evaluation.results import read_rows


@pytest.fixture(scope="module")
def campaigns(tmp_path_factory):
    root = tmp_path_factory.mktemp("campaigns")
    common = ["--reps", "2", "--workers", "1", "--no-progress"]
    assert main(["run", "--set", "thesis-cells", "--where", "atmosphere=3,5,6", "--out", str(root / "thesis")]
                + common) == 0
    assert main(["run", "--set", "offgrid", "--where", "intensity_mw_sr=50", "--where", "velocity_mps=615",
                 "--where", "range_m=1262,3371", "--estimators", "pm-thesis,cf-thesis", "--out", str(root / "offgrid")]
                + common) == 0
    assert main(["run", "--set", "thesis-cells", "--where", "atmosphere=5", "--where", "velocity_mps=500",
                 "--estimators", "pm-poisson,cf-profile,joint", "--out", str(root / "joint")] + common) == 0
    return root


def test_report_writes_small_figures_and_a_summary_with_the_thesis_numbers(campaigns, tmp_path):
    out = tmp_path / "results"
    written = build_report(campaigns / "thesis", campaigns / "offgrid", out)
    names = {p.name for p in written}
    for name in ("fig3_08_pm_mean.png", "fig3_09_pm_ozone_bias.png", "fig3_11_pm_rms.png", "fig3_13_pm_atm_mean.png",
                 "fig3_14_pm_atm_rms.png", "fig4_10_cf_convergence.png", "fig4_11_cf_mean.png", "fig4_12_cf_rms.png",
                 "fig4_13_cf_atm_mean.png", "fig4_14_cf_atm_rms.png", "rms_over_crlb.png", "coverage.png",
                 "offgrid.png", "summary.md", "summary.json", "thesis_results.csv.gz", "offgrid_results.csv.gz"):
        assert name in names, name
    for png in out.glob("*.png"):
        assert 0 < png.stat().st_size < MAX_BYTES and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    summary = (out / "summary.md").read_text()
    # table 4.1: the thesis's 57 % (50 mW/sr, 250 m/s) beside ours; only the intensities the campaign
    # holds (thesis-cells: 50 mW/sr), a velocity it lacks (1000 m/s) as n/a, never a NaN
    assert f"| 50 mW/sr | {THESIS_TABLE_4_1[50.0][0]:g} / " in summary and "| 5 mW/sr |" not in summary
    assert f"{THESIS_TABLE_4_1[50.0][3]:g} / n/a |" in summary and "nan" not in summary.lower()
    assert all(f"| {THESIS_CF_RMS_S[cell]:g} |" in summary for cell in THESIS_CF_RMS_S)
    assert "3 atmospheres pooled" in summary and "## Off the canonical grid" in summary
    data = json.loads((out / "summary.json").read_text())
    assert {h["estimator"] for h in data["headline"]} == {"pm-thesis", "pm-poisson", "cf-thesis", "cf-profile"}
    assert len(data["design8_cells"]) == 8 and data["offgrid"]
    with gzip.open(out / "thesis_results.csv.gz", "rt") as f:
        assert f.read() == (campaigns / "thesis" / "results.csv").read_text()


def test_report_compares_the_joint_estimator_on_its_own_campaign(campaigns, tmp_path):
    """A thesis run without the joint estimator, and a cut that ran it: the joint section comes from the cut."""
    out = tmp_path / "results"
    names = {p.name for p in build_report(campaigns / "thesis", None, out, joint_dir=campaigns / "joint")}
    assert {"joint_rms_over_crlb.png", "joint_coverage.png", "joint_results.csv.gz"} <= names
    summary = (out / "summary.md").read_text()
    assert "## The joint estimator beside the single-stream ones (thesis-cells, 2 cases)" in summary
    assert "- `joint` has a lower pooled rms than `pm-poisson` and `cf-profile` on " in summary
    data = json.loads((out / "summary.json").read_text())
    assert {h["estimator"] for h in data["joint_headline"]} == {"pm-poisson", "cf-profile", "joint"}
    assert "joint" not in {h["estimator"] for h in data["headline"]}


def test_a_large_results_table_is_written_pooled_per_cell(campaigns, tmp_path, monkeypatch):
    """Over MAX_TABLE_BYTES the per-case table gives way to one row per estimator and cell, pooled
    over the atmospheres as metrics.pool pools them."""
    monkeypatch.setattr(report, "MAX_TABLE_BYTES", 100)
    out = tmp_path / "results"
    names = {p.name for p in build_report(campaigns / "thesis", None, out)}
    assert "thesis_cells.csv.gz" in names and "thesis_results.csv.gz" not in names
    with gzip.open(out / "thesis_cells.csv.gz", "rt") as f:
        cells = list(csv.DictReader(f))
    rows = read_rows(campaigns / "thesis")
    assert len(cells) == len(group(rows, "estimator", "velocity_mps", "intensity_mw_sr", "range_m"))
    first = cells[0]
    members = [r for r in rows if r["estimator"] == first["estimator"] and r["velocity_mps"] == float(first["velocity_mps"])
               and r["range_m"] == float(first["range_m"]) and r["intensity_mw_sr"] == float(first["intensity_mw_sr"])]
    assert int(first["cases"]) == len(members) == 3  # the three atmospheres of the campaign
    assert float(first["rms_s"]) == pytest.approx(pool(members)["rms_s"], rel=1e-6)


@pytest.mark.slow
def test_report_is_reproducible(campaigns, tmp_path):
    first, second = build_report(campaigns / "thesis", None, tmp_path / "a"), build_report(campaigns / "thesis", None,
                                                                                             tmp_path / "b")
    for a, b in zip(first, second):
        assert a.read_bytes() == b.read_bytes(), a.name


def test_table_4_1_holds_every_curve_fitter_and_only_them():
    """The converged fractions of table 4.1 are the curve fitters', the hybrid (which reads both
    streams) among them; a ring or joint estimator has no row there."""
    from tti_core.estimate import Estimate, Status, invalid
    from tti_core.evaluation.metrics import case_metrics

    ok = Estimate(method="m", status=Status.OK, message="", tti_s=4.0)
    failed = invalid("m", Status.DIVERGED, "diverged")
    runs = {"cf-thesis": [ok, failed, failed, failed], "cf-hybrid": [ok, ok, ok, failed], "pm-poisson": [ok] * 4}
    rows = [{**case_metrics(estimates, 4.0), "estimator": key, "intensity_mw_sr": 50.0, "velocity_mps": v,
             "crlb_s": 1.0} for key, estimates in runs.items() for v in (250.0, 500.0)]
    table = report.table_4_1(rows)
    assert set(table) == {"cf-thesis", "cf-hybrid"}
    assert table["cf-thesis"][50.0][:2] == [25.0, 25.0] and table["cf-hybrid"][50.0][:2] == [75.0, 75.0]
