"""What every benchmark records beside its times, and where it writes them (bench/results/)."""
import json
import os
import platform
import subprocess
from pathlib import Path

import numpy as np

RESULTS = Path(__file__).resolve().parent / "results"
ROOT = RESULTS.parents[1]


def machine() -> dict:
    """Python, numpy, processor, threads and the load average now (the machine may be shared)."""
    return {"python": platform.python_version(), "numpy": np.__version__,
            "processor": platform.processor() or platform.machine(),
            "threads": int(os.environ.get("OPENBLAS_NUM_THREADS", "0")) or None,
            "load_average_1min": os.getloadavg()[0]}


def write(name: str, result: dict) -> Path:
    """bench/results/<name>.json, indented, and its path."""
    RESULTS.mkdir(parents=True, exist_ok=True)
    out = RESULTS / f"{name}.json"
    out.write_text(json.dumps(result, indent=2) + "\n")
    return out


def sources_at(rev: str, folder: Path, names: tuple[str, ...]) -> dict:
    """The environment that runs Python on revision rev's source folders `names` (each holding the
    package of its name: src holds tti_core), extracted into folder with `git archive`."""
    archive = subprocess.run(["git", "-C", str(ROOT), "archive", rev, *names], check=True, capture_output=True)
    subprocess.run(["tar", "-x", "-C", str(folder)], input=archive.stdout, check=True)
    paths = [str(Path(folder) / name) for name in names] + [os.environ.get("PYTHONPATH", "")]
    return dict(os.environ, PYTHONPATH=os.pathsep.join(paths))
