"""Helpers for tests over real topics and real processes.

Waiting is always on a condition with a timeout, never a fixed sleep (discovery across
processes takes 15 ms to 2.6 s, ROS_WHEELS.md).
"""
from __future__ import annotations

import os
import signal
import subprocess
import tempfile
import time
from contextlib import contextmanager
from pathlib import Path

import rclpy
from ament_index_python.packages import get_package_prefix
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor

TIMEOUT_S = 15.0

#: Every process spawn() started; tests/conftest.py kills any still running after each test, so
#: a failing test never leaves nodes talking on the next test's domain.
SPAWNED: list[subprocess.Popen] = []


def executable(package: str, name: str) -> Path:
    """Where `ros2 run package name` finds the executable."""
    return Path(get_package_prefix(package)) / "lib" / package / name


class Spawned(subprocess.Popen):
    """A process whose stdout and stderr go to temporary files, read back as text by communicate().

    Not pipes: a node that logs more than a pipe holds (64 KiB) while nobody reads it blocks in
    write(), its executor with it (the 10-minute soak's estimators, warning once a second, froze
    after four to five minutes and published nothing more)."""

    def __init__(self, cmd: list[str], **popen):
        self._outputs = tempfile.TemporaryFile("w+"), tempfile.TemporaryFile("w+")
        super().__init__(cmd, stdout=self._outputs[0], stderr=self._outputs[1], text=True, **popen)

    def communicate(self, input=None, timeout=None) -> tuple[str, str]:
        """Wait for the exit (TimeoutExpired after timeout s, as Popen's); (stdout, stderr)."""
        self.wait(timeout)
        texts = []
        for output in self._outputs:
            output.seek(0)
            texts.append(output.read())
        return texts[0], texts[1]


def start(cmd: list[str], **popen) -> Spawned:
    """Start a command in this environment, output captured as text, reaped after the test (SPAWNED)."""
    proc = Spawned(cmd, env=dict(os.environ), **popen)
    SPAWNED.append(proc)
    return proc


def spawn(package: str, name: str, *ros_args: str, args: tuple = (), **popen) -> Spawned:
    """Start an installed executable with --ros-args ros_args; output captured as text."""
    cmd = [str(executable(package, name)), *args]
    if ros_args:
        cmd += ["--ros-args", *ros_args]
    return start(cmd, **popen)


def reap_spawned() -> None:
    """Stop (SIGINT, then SIGKILL) every spawned process that is still running."""
    while SPAWNED:
        proc = SPAWNED.pop()
        if proc.poll() is None:
            proc.send_signal(signal.SIGINT)
            try:
                proc.communicate(timeout=5)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.communicate()


def proc_status(pid: int, field: str) -> str | None:
    """One field of /proc/<pid>/status (e.g. 'VmRSS', 'SigIgn'), or None if the process is gone."""
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith(field + ":"):
                return line.split(":", 1)[1].strip()
    except OSError:
        return None
    return None


def stop(proc: subprocess.Popen, sig=signal.SIGINT, timeout_s: float = TIMEOUT_S) -> tuple[int, str, str]:
    """Send sig, wait for the exit; return (exit code, stdout, stderr). Kills if it hangs."""
    if proc.poll() is None:
        proc.send_signal(sig)
    try:
        out, err = proc.communicate(timeout=timeout_s)
    except subprocess.TimeoutExpired:
        proc.kill()
        out, err = proc.communicate()
        raise AssertionError(f"{proc.args[0]} did not exit within {timeout_s} s of {sig!r}:\n{err}")
    return proc.returncode, out, err


@contextmanager
def ros_context():
    """An rclpy context of the test's own, shut down afterwards."""
    context = Context()
    rclpy.init(context=context)
    try:
        yield context
    finally:
        context.try_shutdown()


def spin_for(executor, seconds: float, until=lambda: False) -> bool:
    """Spin executor for up to seconds, stopping early once until() is true; return until()."""
    end = time.monotonic() + seconds
    while time.monotonic() < end and not until():
        executor.spin_once(timeout_sec=0.05)
    return bool(until())


def spin_until(predicate, nodes, timeout_s: float = TIMEOUT_S, context=None) -> bool:
    """Spin the nodes until predicate() is true or the timeout passes; return predicate()."""
    executor = SingleThreadedExecutor(context=context or nodes[0].context)
    for node in nodes:
        executor.add_node(node)
    deadline = time.monotonic() + timeout_s
    try:
        while not predicate() and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.02)
        return bool(predicate())
    finally:
        for node in nodes:
            executor.remove_node(node)
        executor.shutdown()
