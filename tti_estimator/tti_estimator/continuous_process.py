"""The fusion node's joint/continuous worker process: no ROS in it.

joint/continuous takes about 1 s a window, most of it Python around small numpy calls. On a
thread of the node's process it would hold the GIL for most of that second and starve the
executor (measured: the real-time demo's joint/poisson published 26 of its 63 windows with such
a thread beside it). One spawned process (a second core) builds the continuous model once and
estimates the windows it is sent.
"""
from __future__ import annotations

import os
import signal
import threading
import time

from tti_core import joint_continuous

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)  # the node's to handle
PARENT_POLL_S = 1.0  # how often the process checks that the node that started it is alive

_MODEL: joint_continuous.ContinuousModel | None = None


def start() -> None:
    """The process's initializer: it ignores STOP_SIGNALS (a Ctrl-C reaches the whole process
    group; the node ends this process through the pool), ends itself if the node dies without
    that (SIGKILL), and builds the model (about a second). A Ctrl-C in the half second before
    this runs ends the process with a traceback, and the node goes on to stop as asked."""
    global _MODEL
    for sig in STOP_SIGNALS:
        signal.signal(sig, signal.SIG_IGN)
    threading.Thread(target=_exit_with_parent, args=(os.getppid(),), daemon=True).start()
    _MODEL = joint_continuous.continuous_model()


def _exit_with_parent(parent_pid: int) -> None:
    while os.getppid() == parent_pid:
        time.sleep(PARENT_POLL_S)
    os._exit(0)  # orphaned: the pool's queues would keep this process waiting forever


def ready() -> bool:
    """A no-op task: sending it starts the process (and its initializer) ahead of the first window."""
    return _MODEL is not None


def estimate(rings, window, preset_prior_mass: float):
    """joint/continuous on one window (rings and window frames, either may be None)."""
    return joint_continuous.estimate_joint_continuous(rings, window, _MODEL, preset_prior_mass)
