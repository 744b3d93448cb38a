"""The estimator worker process of the nodes whose estimators are too slow for the executor's
thread (estimator_worker): no ROS in it.

The continuous-atmosphere estimators take tens of milliseconds a window (joint/continuous,
param_match/continuous, curve_fit/continuous) to about a second (joint/continuous_exact), most of it Python around
small numpy calls. On a thread of the node's process they would hold the GIL and starve the
executor (measured: the real-time demo's joint/poisson published 26 of its 63 windows beside
joint/continuous_exact on a thread). One spawned process (a second core) estimates the windows
it is sent, with the model of each window's AOA cell, built on first use and kept (the
continuous stream model: about 1.5 s a new cell, its grid's tables cached on disk).
"""
from __future__ import annotations

import os
import signal
import threading
import time
from collections.abc import Callable

from tti_core.estimate import Estimate
from tti_core.estimators import atmosphere_marginal
from tti_core.estimators.curve_fit import continuous as cf_continuous
from tti_core.estimators.joint import continuous as joint_continuous
from tti_core.estimators.joint import continuous_exact as joint_exact
from tti_core.estimators.param_match import continuous as pm_continuous
from tti_core.streams.continuous_model import continuous_stream_model

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)  # the node's to handle
PARENT_POLL_S = 1.0  # how often the process checks that the node that started it is alive
METHODS = (joint_continuous.METHOD, pm_continuous.METHOD, cf_continuous.METHOD, joint_exact.METHOD)
#: The atmosphere_marginal mode of the methods whose coarse lattice the process builds at start:
#: about 5.7 s of CPU a mode (measured on the shared 2-core machine), which the first window would
#: otherwise wait for (joint/continuous' other modes, for one stream alone, are built when needed).
LATTICE_MODES = {pm_continuous.METHOD: "rings", cf_continuous.METHOD: "window", joint_continuous.METHOD: "joint"}


def start(method: str, nice: int = 0) -> None:
    """The process's initializer: it ignores STOP_SIGNALS (a Ctrl-C reaches the whole process
    group; the node ends this process through the pool), ends itself if the node dies without
    that (SIGKILL), lowers its priority by nice (0 to 19) and builds the method's boresight model
    and coarse lattice. A Ctrl-C in the half second before this runs ends the process with a
    traceback, and the node goes on to stop as asked."""
    for sig in STOP_SIGNALS:
        signal.signal(sig, signal.SIG_IGN)
    if nice:
        os.nice(nice)
    threading.Thread(target=_exit_with_parent, args=(os.getppid(),), daemon=True).start()
    model = _model(method, 0.0, 0.0)
    if method in LATTICE_MODES:
        atmosphere_marginal.coarse_lattice(model, LATTICE_MODES[method])


def _exit_with_parent(parent_pid: int) -> None:
    while os.getppid() == parent_pid:
        time.sleep(PARENT_POLL_S)
    os._exit(0)  # orphaned: the pool's queues would keep this process waiting forever


def ready() -> int:
    """A task that starts the process (and its initializer) ahead of the first window; its
    niceness."""
    return os.nice(0)


def _model(method: str, azimuth_deg: float, elevation_deg: float):
    if method == joint_exact.METHOD:
        return joint_exact.continuous_model(azimuth_deg, elevation_deg)
    return continuous_stream_model(azimuth_deg, elevation_deg)


def estimate(method: str, call: Callable[..., Estimate], azimuth_deg: float = 0.0, elevation_deg: float = 0.0):
    """One window's estimate: call(model=...) with the method's model of the AOA cell (deg), call
    being the method's library function with the window's data bound (a functools.partial, e.g.
    partial(estimate_continuous, rings)); its compute time is the process's CPU time, as the
    nodes report theirs."""
    model = _model(method, azimuth_deg, elevation_deg)
    start_s = time.process_time()
    est = call(model=model)
    return est.with_compute_time(time.process_time() - start_s)
