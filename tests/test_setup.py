"""`make setup` refuses a machine it cannot use with one line naming what is missing."""
import os
import shutil
import subprocess
import sys
from pathlib import Path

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
    (bindir / "python3.11").symlink_to(sys.base_prefix + "/bin/python3.11")
    return bindir


def run_setup(tmp_path, env_extra):
    env = {k: v for k, v in os.environ.items() if not k.startswith("_ROS_WHEELS")}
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


def test_unreachable_registry_is_named_in_one_line(tmp_path):
    # a closed local port stands in for a registry out of reach
    proc = run_setup(tmp_path, {"PIP_INDEX_URL": "http://127.0.0.1:9/simple", "PIP_FIND_LINKS": "",
                                "PIP_EXTRA_INDEX_URL": "", "PIP_CONFIG_FILE": os.devnull,
                                "PIP_RETRIES": "0", "PIP_DEFAULT_TIMEOUT": "2"})
    assert proc.returncode == 1
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "cannot reach the package registry" in lines[0], proc.stderr
