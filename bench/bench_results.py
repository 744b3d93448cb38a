"""What every benchmark records beside its times, and where it writes them (bench/results/)."""
import json
import os
import platform
from pathlib import Path

import numpy as np

RESULTS = Path(__file__).resolve().parent / "results"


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
