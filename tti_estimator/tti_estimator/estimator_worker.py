"""An estimator in one worker process beside a node (worker_process), its estimates handed back
to the node's executor.

Policies (the nodes' every_window parameter): the newest window whenever the worker is free (real
time: a window that arrives while it is busy replaces the one waiting, counted as
windows_superseded, so an estimate is never more than about one estimate's time late, whatever
the machine's load), or every window, in order (replays, --fast runs and regression tests, which
need every estimate: at most MAX_WAITING windows wait, beyond which the oldest is dropped and
counted, windows_dropped). The continuous-atmosphere estimators take a few to a few hundred
milliseconds a window (joint/continuous_exact about a second), so on a loaded machine a live
stream at 10 Hz outruns them. A guard
condition hands each estimate back to the executor's thread, which publishes it, so every ROS
call stays on one thread. A worker that dies (idle or mid-window) is reported at ERROR
(worker_restarts) and replaced. In live operation the worker may run at a lower priority (the
worker_nice parameter, default 0): always busy with the newest window, at the node's priority the
workers take the cores from the sensor chain, which then falls seconds behind its frames and does
not catch up (bench_pipeline --estimators on 2 cores: /uv/window 7.5 to 18.5 s late at the median,
19 to 22 ms with the workers at nice 10); but at nice 10 the real-time demo's nine estimators
leave the workers little (joint/continuous 2 estimates of 67 windows against 26 at nice 0), so
the default keeps the node's priority. Every-window runs always keep it, since there every
estimate is wanted as soon as it can be had.
"""
from __future__ import annotations

import multiprocessing
from collections import deque
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from functools import partial

from tti_ros.diagnostics import ERROR
from tti_ros.parameters import Param
from tti_estimator import worker_process

MAX_WAITING = 600  # windows (a minute of 10 Hz bins)


class EstimatorWorker:
    """One method's windows estimated in a worker process; publish(key, estimate) on the node's
    executor thread for each, in the order submitted."""

    def __init__(self, node, method: str, publish: Callable, every_window: bool, nice: int = 0):
        self.node, self.method, self._publish, self.every_window = node, method, publish, every_window
        self.nice = 0 if every_window else nice
        self._waiting: deque = deque()  # (key, args)
        self._busy = False
        self._done: deque = deque()  # (key, future) finished in the pool's thread
        self._guard = node.create_guard_condition(self._on_done)
        self._pool = self._new_pool()

    def _new_pool(self) -> ProcessPoolExecutor:
        pool = ProcessPoolExecutor(max_workers=1, mp_context=multiprocessing.get_context("spawn"),
                                   initializer=partial(worker_process.start, self.method, self.nice))
        # starts it now: the model is built while the first window fills (the result: its niceness)
        self.started = pool.submit(worker_process.ready)
        return pool

    @property
    def busy(self) -> bool:
        """Whether a window is being estimated or waits (a composed run's drain waits for it)."""
        return self._busy or bool(self._waiting) or bool(self._done)

    def submit(self, key, call: Callable, aoa_cell: tuple[float, float]) -> None:
        """Queue a window: call, the method's library function with the window's data bound (a
        picklable functools.partial), is called with the model of aoa_cell in the worker (its key
        comes back with its estimate)."""
        if self.every_window:
            if len(self._waiting) >= MAX_WAITING:
                self._waiting.popleft()
                self.node.diag.counters["windows_dropped"] += 1
        elif self._waiting:
            self._waiting.clear()
            self.node.diag.counters["windows_superseded"] += 1
        self._waiting.append((key, (self.method, call, *aoa_cell)))
        if not self._busy:
            self._send_next()

    def _send_next(self) -> None:
        key, args = self._waiting.popleft()
        try:
            future = self._pool.submit(worker_process.estimate, *args)
        except BrokenProcessPool as error:  # the worker died while idle: report it, start another
            self._restart(error)
            future = self._pool.submit(worker_process.estimate, *args)
        self._busy = True
        future.add_done_callback(lambda f: (self._done.append((key, f)), self._guard.trigger()))

    def _on_done(self) -> None:
        """Publish the finished estimates (executor thread), then send the next window waiting."""
        self._publish_done()
        self._busy = False
        if self._waiting:
            self._send_next()

    def _publish_done(self) -> None:
        while self._done:
            key, future = self._done.popleft()
            if future.cancelled():
                continue
            error = future.exception()
            if error is None:
                self._publish(key, future.result())
            elif isinstance(error, BrokenProcessPool):  # the worker died on this window: start another
                self._restart(error)
            else:
                self.node.diag.problem("estimator_error", f"{self.method} failed on a window: "
                                       f"{type(error).__name__}: {error}", ERROR)

    def _restart(self, error: BaseException) -> None:
        self.node.diag.problem("worker_restarts", f"the {self.method} worker process died ({error}); "
                               "starting another", ERROR)
        self._pool.shutdown(wait=False)
        self._pool = self._new_pool()

    def stop(self) -> None:
        """Wait for the estimate in flight, publish it, and end the worker (windows waiting are dropped)."""
        self._pool.shutdown(wait=True, cancel_futures=True)
        self._publish_done()


class WorkerHost:
    """For a node that may run its estimator in an EstimatorWorker (self.worker, or None)."""

    worker: EstimatorWorker | None = None

    @property
    def busy(self) -> bool:
        """Windows in the estimator worker not yet published (spin_until_finished's drain waits)."""
        return self.worker is not None and self.worker.busy

    def stop_worker(self) -> None:
        if self.worker is not None:
            self.worker.stop()


#: The worker's policy, a parameter of the nodes that run one.
EVERY_WINDOW_PARAM_DESCRIPTION = (
    "worker methods: estimate every window in order (replays, --fast runs, regression tests: the "
    "estimates arrive late if the worker falls behind) instead of the newest whenever the worker is "
    "free (real time: an estimate is at most about one estimate's time late; the windows skipped are "
    "counted on /diagnostics as windows_superseded)")


WORKER_NICE_PARAM = Param(
    "worker_nice", 0, "worker methods, every_window false: how much lower than the node's the worker process's "
    "priority is (a niceness, 0 to 19; 10 on a loaded computer keeps the sensor chain's cores for it, at the cost of "
    "fewer continuous estimates); every_window runs keep the node's", low=0, high=19)


def worker_params(methods: str) -> list[Param]:
    """The every_window, worker_nice and aoa_grid_deg parameters of a window node whose `methods`
    (e.g. 'continuous') run in the worker, on the model of the AOA cell."""
    return [Param("every_window", False, f"{methods}: " + EVERY_WINDOW_PARAM_DESCRIPTION), WORKER_NICE_PARAM,
            Param("aoa_grid_deg", 2.0, f"{methods}: AOA grid its models are built on (0: boresight whatever the AOA)",
                  "deg", low=0.0, high=45.0)]
