"""The Monte Carlo references of tests/core/test_param_match_physics.py, on the shipped physics.

For each physics cell: run_physics_cell(cset, cell, runs=2000, seed=1000) through the three
matchers; per variant (bias s, rms s, sd of the squared error s^2), and the Poisson 90 %
interval's coverage. Prints PHYSICS_REFERENCES as the test holds it (paste it there after a
physics change) and writes bench/results/param_match_references.json.

Run: PYTHONPATH=src:tests/core .venv/bin/python bench/param_match_references.py [--jobs 2]
"""
from __future__ import annotations

import argparse
import json
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "core"))
from param_match_mc import PHYSICS_CELLS, reference, run_physics_cell  # noqa: E402

from tti_core.estimators.param_match.canonical_set import load_canonical_set  # noqa: E402

RUNS, SEED = 2000, 1000
VARIANTS = ("thesis", "thesis_exhaustive", "poisson")


def cell_references(index: int) -> tuple[str, dict]:
    cell = PHYSICS_CELLS[index]
    runs = run_physics_cell(load_canonical_set(), cell, RUNS, SEED)
    out = {v: tuple(round(x, 5) for x in reference(runs, v)) for v in VARIANTS}
    out["coverage"] = round(float(runs.covered.mean()), 4)
    return cell.label, out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--jobs", type=int, default=2)
    args = parser.parse_args()
    load_canonical_set(progress=True)  # built once, before the workers read it
    with ProcessPoolExecutor(args.jobs) as pool:
        refs = dict(pool.map(cell_references, range(len(PHYSICS_CELLS))))
    (ROOT / "bench" / "results" / "param_match_references.json").write_text(json.dumps(refs, indent=1) + "\n")
    print("PHYSICS_REFERENCES = {")
    for label, r in refs.items():
        t, e, p = (r[v] for v in VARIANTS)
        print(f'    "{label}": {{\n        "thesis": {t}, "thesis_exhaustive": {e},\n'
              f'        "poisson": {p}, "coverage": {r["coverage"]:.4f}}},')
    print("}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
