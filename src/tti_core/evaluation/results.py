"""The files of a campaign: results.csv/.json (per case and estimator), bounds.csv, timing.json.

results.csv, results.json and bounds.csv hold numbers only (no timing, no clock), so a rerun
from the same cases writes them byte for byte again; timing.json holds the wall time and the
estimators' compute time of this run. Floats are written with 7 significant digits; in JSON,
NaN is null and infinities are the strings "inf" / "-inf".
"""
from __future__ import annotations

import csv
import io
import json
import math
import platform
from pathlib import Path

import numpy as np

from tti_core import __version__

from .cases import FIELDS
from .metrics import METRICS
from .runner import Campaign

FORMAT = 1
CASE_COLUMNS = ("index",) + FIELDS + ("tti_s",)
ROW_COLUMNS = CASE_COLUMNS + ("estimator", "method", "stream", "path") + METRICS + ("crlb_s", "crlb_atm_s",
                                                                                      "rms_over_crlb")
BOUND_COLUMNS = CASE_COLUMNS + tuple(f"crlb_{s}{n}_s" for n in ("", "_atm") for s in ("rings", "window", "joint"))
TEXT_COLUMNS = {"case", "arena", "estimator", "method", "stream", "path", "statuses"}
INT_COLUMNS = {"index", "atmosphere", "reps_rings", "reps_window", "seed", "reps", "n_valid", "n_interior", "n_interval", "n_se"}


def _cell(value):
    if isinstance(value, float):
        return format(value, ".7g")
    return value


def _json_value(value):
    if isinstance(value, float):
        if math.isnan(value):
            return None
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return float(format(value, ".7g"))
    return value


def _parse(column: str, text):
    if column in TEXT_COLUMNS:
        return text
    if column in INT_COLUMNS:
        return int(text)
    return float(text)


def csv_text(rows: list[dict], columns) -> str:
    """rows as CSV text with a header, floats to 7 significant digits."""
    out = io.StringIO(newline="")
    writer = csv.writer(out)
    writer.writerow(columns)
    for row in rows:
        writer.writerow([_cell(row[c]) for c in columns])
    return out.getvalue()


def write_csv(rows: list[dict], columns, path: Path) -> Path:
    path.write_text(csv_text(rows, columns), newline="")
    return path


def read_csv(path: Path) -> list[dict]:
    with Path(path).open(newline="") as f:
        return [{k: _parse(k, v) for k, v in row.items()} for row in csv.DictReader(f)]


def write_campaign(campaign: Campaign, out_dir, meta: dict) -> list[Path]:
    """Write the four files into out_dir; meta (what was run) goes into results.json."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    document = {"meta": {**meta, "tti_core": __version__, "format": FORMAT}, "columns": list(ROW_COLUMNS),
                "rows": [[_json_value(row[c]) for c in ROW_COLUMNS] for row in campaign.rows]}
    (out / "results.json").write_text(json.dumps(document, separators=(",", ":")) + "\n")
    timing = {"wall_s": campaign.wall_s, "workers": campaign.workers, "cases": len(campaign.bounds),
              "chunks": campaign.chunks, "resumed_chunks": campaign.resumed_chunks,
              "machine": {"python": platform.python_version(), "numpy": np.__version__,
                          "processor": platform.processor() or platform.machine()},
              "estimators": {k: {"calls": campaign.calls[k], "seconds": campaign.seconds[k],
                                 "ms_per_call": 1e3 * campaign.seconds[k] / max(campaign.calls[k], 1)}
                             for k in campaign.seconds}}
    (out / "timing.json").write_text(json.dumps(timing, indent=2) + "\n")
    return [write_csv(campaign.rows, ROW_COLUMNS, out / "results.csv"),
            write_csv(campaign.bounds, BOUND_COLUMNS, out / "bounds.csv"),
            out / "results.json", out / "timing.json"]


def read_rows(out_dir) -> list[dict]:
    """The per-case-and-estimator rows of a campaign directory, typed as they were written."""
    return read_csv(Path(out_dir) / "results.csv")


def read_meta(out_dir) -> dict:
    return json.loads((Path(out_dir) / "results.json").read_text())["meta"]


def read_timing(out_dir) -> dict:
    path = Path(out_dir) / "timing.json"
    return json.loads(path.read_text()) if path.is_file() else {}
