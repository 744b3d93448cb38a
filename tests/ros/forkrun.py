"""Run a console script's main() in a forked child, as its executable would run: a process of its
own, its own exit code and stderr, without starting an interpreter and importing numpy, scipy
and rclpy again (0.1 s a run instead of 1 to 3 s).

The child does what the generated console script does, `sys.exit(main())` with sys.argv set, and
prints an exception that escapes main() as Python would (a traceback, exit 1). A child still
running after timeout_s is stopped with SIGINT (then SIGKILL), and reported as running (None):
it took the arguments.
"""
from __future__ import annotations

import importlib
import os
import signal
import sys
import tempfile
import time
import traceback


def preload(entries) -> None:
    """Import the modules of the 'module:function' entries in this (parent) process."""
    for entry in entries:
        importlib.import_module(entry.split(":")[0])


def run_main(entry: str, argv: list[str], timeout_s: float = 10.0) -> tuple[int | None, str]:
    """(exit code or None if it was still running after timeout_s, stderr) of entry's main with argv."""
    module, function = entry.split(":")
    err = tempfile.TemporaryFile(mode="w+b")
    out = tempfile.TemporaryFile(mode="w+b")
    pid = os.fork()
    if pid == 0:  # the child: never returns
        code = 1
        try:
            os.setsid()
            os.dup2(err.fileno(), 2)
            os.dup2(out.fileno(), 1)
            sys.argv = [argv[0].split("/")[-1], *argv[1:]]
            result = getattr(importlib.import_module(module), function)()
            code = result if isinstance(result, int) else 0
        except SystemExit as exit_:
            code = exit_.code if isinstance(exit_.code, int) else (0 if exit_.code is None else 1)
            if not isinstance(exit_.code, (int, type(None))):
                print(exit_.code, file=sys.stderr)
        except BaseException:  # noqa: BLE001 - what the interpreter would print
            traceback.print_exc()
        finally:
            sys.stdout.flush()
            sys.stderr.flush()
            os._exit(code)
    deadline = time.monotonic() + timeout_s
    code = None
    while time.monotonic() < deadline:
        done, status = os.waitpid(pid, os.WNOHANG)
        if done:
            code = os.waitstatus_to_exitcode(status)
            break
        time.sleep(0.02)
    if code is None:
        _stop(pid)
    err.seek(0)
    text = err.read().decode(errors="replace")
    err.close()
    out.close()
    return code, text


def _stop(pid: int) -> None:
    """SIGINT to the child's process group, SIGKILL if it is still there 10 s later."""
    os.killpg(pid, signal.SIGINT)
    for _ in range(500):
        if os.waitpid(pid, os.WNOHANG)[0]:
            return
        time.sleep(0.02)
    os.killpg(pid, signal.SIGKILL)
    os.waitpid(pid, 0)


def main() -> int:
    """Read [[entry, argv, timeout_s], ...] as JSON on stdin, run each, write [[code, stderr], ...].

    Run as a process of its own (`python forkrun.py`): a process that has already run ROS nodes
    holds DDS threads and state that a fork would copy half (the parent of the forks must never
    have called rclpy.init)."""
    import json

    jobs = json.load(sys.stdin)
    preload({entry for entry, _, _ in jobs})
    results = [run_main(entry, argv, timeout_s) for entry, argv, timeout_s in jobs]
    json.dump(results, sys.stdout)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
