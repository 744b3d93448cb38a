"""`make setup` refuses a machine it cannot use with one line naming what is missing."""
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
SETUP = ROOT / "scripts" / "setup.sh"


def bin_dir_without(tmp_path, missing):
    """A PATH directory holding the tools setup.sh uses, except those in missing."""
    tools = {"bash", "dirname", "mkdir", "grep", "tail", "cmake", "cc", "gcc", "c++", "g++", "make"}
    bindir = tmp_path / "bin"
    bindir.mkdir()
    for tool in tools - set(missing):
        found = shutil.which(tool)
        if found:
            (bindir / tool).symlink_to(found)
    (bindir / "python3.11").symlink_to(main_python())
    return bindir


def main_python() -> str:
    """The main lane's Python 3.11, as setup.sh finds it (this test may run on the compat lane's 3.12)."""
    if sys.version_info[:2] == (3, 11):
        return sys.base_prefix + "/bin/python3.11"
    found = find_python("3.11")
    if found is None:
        pytest.skip("no Python 3.11 on this machine: the main lane cannot be set up here")
    return found


def find_python(version: str) -> str | None:
    """The interpreter (its real path: a pyenv shim needs pyenv on PATH) of a Python of this version
    on this machine (PATH or pyenv), as setup.sh finds one."""
    found = subprocess.run(["bash", "-c", f'for p in python{version} $(pyenv root 2>/dev/null)/versions/{version}*/bin/python{version}; '
                            'do "$p" -c "import sys; print(sys.executable)" 2>/dev/null && break; done'],
                           capture_output=True, text=True).stdout.split()
    return found[0] if found else None


def compat_python() -> str | None:
    """A Python 3.12 on this machine (PATH or pyenv), as the compat lane finds one."""
    return find_python("3.12")


#: What a lane (make test-compat) exports for setup.sh: each test here sets its own lane.
LANE_VARIABLES = ("PYTHON", "VENV", "TTI_PYTHON_VERSION", "TTI_CONSTRAINTS_OVERRIDE", "SETUP_LOG")


def run_setup(tmp_path, env_extra):
    env = {k: v for k, v in os.environ.items() if not k.startswith("_ROS_WHEELS") and k not in LANE_VARIABLES}
    env.update(VENV=str(tmp_path / "venv"), SETUP_LOG=str(tmp_path / "pip.log"), **env_extra)
    return subprocess.run(["bash", str(SETUP)], capture_output=True, text=True, env=env, timeout=300)


def test_missing_cmake_is_named_in_one_line(tmp_path):
    proc = run_setup(tmp_path, {"PATH": str(bin_dir_without(tmp_path, {"cmake"}))})
    assert proc.returncode == 1
    assert proc.stderr.strip().splitlines() == ["setup: cmake is missing (needed to build tti_msgs): apt-get install cmake"]


def test_missing_compiler_is_named_in_one_line(tmp_path):
    proc = run_setup(tmp_path, {"PATH": str(bin_dir_without(tmp_path, {"cc", "gcc"}))})
    assert proc.returncode == 1
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "no C compiler" in lines[0]


def test_compat_lane_without_python_3_12_is_named_in_one_line(tmp_path):
    proc = run_setup(tmp_path, {"PATH": str(bin_dir_without(tmp_path, set())), "TTI_PYTHON_VERSION": "3.12",
                                "TTI_CONSTRAINTS_OVERRIDE": str(ROOT / "requirements" / "constraints-compat.txt")})
    assert proc.returncode == 1
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("setup: no Python 3.12 found"), proc.stderr


@pytest.mark.parametrize("lane", ["main", "compat"])
def test_unreachable_registry_is_named_in_one_line(tmp_path, lane):
    lane_env = {}
    if lane == "compat":
        python = compat_python()
        if python is None:
            pytest.skip("no Python 3.12 on this machine (the compat lane's own setup says so)")
        lane_env = {"TTI_PYTHON_VERSION": "3.12", "PYTHON": python,
                    "TTI_CONSTRAINTS_OVERRIDE": str(ROOT / "requirements" / "constraints-compat.txt")}
    # a closed local port stands in for a registry out of reach
    proc = run_setup(tmp_path, {"PIP_INDEX_URL": "http://127.0.0.1:9/simple", "PIP_FIND_LINKS": "",
                                "PIP_EXTRA_INDEX_URL": "", "PIP_CONFIG_FILE": os.devnull,
                                "PIP_RETRIES": "0", "PIP_DEFAULT_TIMEOUT": "2", **lane_env})
    assert proc.returncode == 1
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "cannot reach the package registry" in lines[0], proc.stderr
