"""Every bad command-line value of the table (bad_parameters.CASES, 190 rows over the nine node and
runner executables) is refused before anything starts: exit 2, one line on stderr that names the
parameter, no traceback; none is taken silently. Issue 25 item 6 found 11 tracebacks and 7
silent acceptances among 157 such values.

make test runs every row as a fork of a process that imported the executables once (forkrun:
their main() exactly as the console script calls it, 0.1 s a row); make test-all runs every row
again as the installed executable itself.
"""
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("rclpy")

import bad_parameters  # noqa: E402
from rostools import executable  # noqa: E402

pytestmark = pytest.mark.ros
HERE = Path(__file__).resolve().parent
TIMEOUT_S = 15.0  # a row still running this long took its value


def verdict(code, stderr: str, word: str) -> str:
    """'refused' (exit 2, one line naming word), 'traceback', 'accepted' (still running, or exit 0)
    or 'other' (another exit code, or not one line)."""
    lines = [line for line in stderr.splitlines() if line.strip()]
    if "Traceback" in stderr:
        return "traceback"
    if code is None or code == 0:
        return "accepted"
    if code == 2 and len(lines) == 1 and word in lines[0]:
        return "refused"
    return "other"


def run_table(tmp_path, cases, forked: bool) -> dict:
    bad_parameters.files(tmp_path)
    jobs = [(bad_parameters.EXECUTABLES[exe][1], [exe, *bad_parameters.arguments(c, tmp_path)], TIMEOUT_S)
            for c in cases for exe in [c[0]]]
    if forked:
        proc = subprocess.run([sys.executable, str(HERE / "forkrun.py")], input=json.dumps(jobs), text=True,
                              capture_output=True, timeout=60 + TIMEOUT_S * len(jobs), env=dict(os.environ))
        assert proc.returncode == 0, proc.stderr[-3000:]
        results = json.loads(proc.stdout)
    else:
        results = []
        for case in cases:
            exe = case[0]
            cmd = [str(executable(bad_parameters.EXECUTABLES[exe][0], exe)), *bad_parameters.arguments(case, tmp_path)]
            try:
                done = subprocess.run(cmd, capture_output=True, text=True, timeout=TIMEOUT_S, env=dict(os.environ))
                results.append((done.returncode, done.stderr))
            except subprocess.TimeoutExpired as err:
                results.append((None, (err.stderr or b"").decode(errors="replace")))
    return {bad_parameters.key(c): (verdict(code, err, c[2]), err) for c, (code, err) in zip(cases, results)}


def assert_all_refused(got: dict) -> None:
    wrong = {k: v for k, v in got.items() if v[0] != "refused"}
    counts = {kind: sum(v[0] == kind for v in got.values()) for kind in ("refused", "traceback", "accepted", "other")}
    assert not wrong, f"{counts}; e.g. " + "\n".join(f"{k}: {v[0]}: {v[1][-400:]!r}" for k, v in list(wrong.items())[:8])


def test_the_table_covers_every_executable_with_150_values():
    assert len(bad_parameters.CASES) >= 150
    assert len({bad_parameters.key(c) for c in bad_parameters.CASES}) == len(bad_parameters.CASES)
    assert {c[0] for c in bad_parameters.CASES} == set(bad_parameters.EXECUTABLES)
    assert bad_parameters.FROM_THE_ISSUE <= {bad_parameters.key(c) for c in bad_parameters.CASES}


def test_every_bad_value_is_refused_in_one_line(tmp_path):
    assert_all_refused(run_table(tmp_path, bad_parameters.CASES, forked=True))


@pytest.mark.slow
def test_every_bad_value_is_refused_by_the_installed_executable(tmp_path):
    assert_all_refused(run_table(tmp_path, bad_parameters.CASES, forked=False))
