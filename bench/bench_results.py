"""What every benchmark records beside its times, and where it writes them (bench/results/)."""
import json
import os
import platform
import subprocess
import sys
import tempfile
from contextlib import contextmanager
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


@contextmanager
def baseline_env(rev: str, names: tuple[str, ...] = ("src",)):
    """sources_at(rev, names) in a temporary folder, removed on exit."""
    with tempfile.TemporaryDirectory() as folder:
        yield sources_at(rev, Path(folder), names)


def child_json(script: str, args: tuple[str, ...] = (), env: dict | None = None):
    """What `python script --child args` prints as JSON, run in env (default: this process's):
    a benchmark times its baseline's code, and its own beside it, in fresh processes."""
    child = subprocess.run([sys.executable, str(script), "--child", *args], env=env, check=True,
                           capture_output=True, text=True)
    return json.loads(child.stdout)
