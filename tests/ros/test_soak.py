"""Soak: the live pipeline across processes at 100 Hz (six 128 x 128 sensors) with every
estimator and the recorder: no frame dropped anywhere, every window estimated or (by the
continuous estimators' workers, which take the newest window whenever they are free) counted as
superseded, memory bounded.

The imager runs in real time, lossless (paced on /uv/window): a ring node that a loaded machine
stalls delays frames instead of losing them, so the test needs no idle machine to hold. What a
real-time link does when its consumer stalls (frames lost, and every one of them counted) is
tests/ros/test_stall.py's.

The full soak (10 minutes) is marked slow (`make test-all`); `make test` runs the same test
for 20 s. Memory: each process's resident set, sampled every second, may grow by at most
40 MB from the end of the warm-up (10 % of the run, at least 5 s) to the end, and the processes
that hold frames (the imager's writer history, the ring node's and recorder's reader histories)
by that plus one full frame queue (tti_ros.qos DEPTH frames of six 128 x 128 mono16 images,
56 MiB): a lagging reader fills the queue, which is bounded, not a leak (measured: the imager
grew 53 MB in a 20 s soak under a load of 9 on 2 cores, the recorder lagging). A leak of one
frame per second (197 kB) over 10 minutes (118 MB) would exceed both.
"""
import signal
import time

import pytest

pytest.importorskip("rclpy")
import rclpy  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402

from rostools import proc_status, ros_context, spawn, stop  # noqa: E402
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from tti_msgs.msg import RingSums, TtiEstimate  # noqa: E402
from tti_ros import qos  # noqa: E402

pytestmark = pytest.mark.ros
GROWTH_LIMIT_MB = 40.0
FRAME_HOLDERS = {"uv_imager", "aoa_rings", "record"}
QUEUE_MB = qos.DEPTH["frames"] * 6 * 128 * 128 * 2 / 2**20


def rss_mb(pid: int) -> float:
    rss = proc_status(pid, "VmRSS")  # "123456 kB"
    return int(rss.split()[0]) / 1024 if rss else float("nan")


def soak(seconds: float, tmp_path):
    frames = int(round(seconds * 100))
    procs = {
        "record": spawn("tti_bringup", "record", "-p", f"output:={tmp_path / 'soak'}"),
        "param_match": spawn("tti_estimator", "param_match"),
        "curve_fit": spawn("tti_estimator", "curve_fit"),
        "fusion": spawn("tti_estimator", "fusion"),
        "tracker": spawn("tti_estimator", "tracker"),
        "aoa_rings": spawn("tti_estimator", "aoa_rings"),
    }
    windows, estimates, superseded = set(), {"param_match": 0, "curve_fit": 0, "fusion": 0}, {}
    samples = {name: [] for name in procs}
    with ros_context() as ctx:
        node = rclpy.create_node("soak_monitor", context=ctx)
        executor = SingleThreadedExecutor(context=ctx)
        executor.add_node(node)
        node.create_subscription(RingSums, "/uv/window", lambda m: windows.add(m.last_frame_index), 1000)
        for family in estimates:
            node.create_subscription(TtiEstimate, f"/tti/{family}/estimate",
                                     lambda m, f=family: estimates.__setitem__(f, estimates[f] + 1), 100)
        node.create_subscription(DiagnosticArray, "/diagnostics", lambda m: superseded.update(
            {st.name.rsplit("/", 1)[-1]: int({kv.key: kv.value for kv in st.values}.get("windows_superseded", 0))
             for st in m.status}), 100)
        deadline = time.monotonic() + 60
        # aoa_rings' subscription: the recorder subscribes once it sees the imager's publisher (it
        # takes the type from it), which the imager's wait_for_subscribers:=2 waits for
        while time.monotonic() < deadline and not (node.count_subscribers("/uv/frame") >= 1 and
                                                   node.count_publishers("/tti/fusion/estimate")):
            executor.spin_once(timeout_sec=0.1)
        # a slow, bright engagement in clear air keeps a source in view for the whole run: from
        # 6600 m (10 minutes; ATM 7's scattering table reaches 10 km) to 600 m, unsaturated
        procs["uv_imager"] = spawn("tti_sensor_sim", "uv_imager", "-p", "intensity_mw_sr:=1000.0",
                                   "-p", "velocity_mps:=10.0", "-p", f"start_range_m:={10.0 * seconds + 600.0}",
                                   "-p", "atmosphere:=7", "-p", f"duration_s:={seconds - 0.005}",
                                   "-p", "wait_for_subscribers:=2", "-p", "start_delay_s:=1.0",
                                   "-p", "lossless:=true")
        samples["uv_imager"] = []
        next_sample = time.monotonic()
        while procs["uv_imager"].poll() is None:
            executor.spin_once(timeout_sec=0.05)
            if time.monotonic() >= next_sample:
                next_sample += 1.0
                for name, proc in procs.items():
                    if proc.poll() is None:
                        samples[name].append((time.monotonic(), rss_mb(proc.pid)))
        end = time.monotonic() + 5
        while time.monotonic() < end and len(windows) < frames:
            executor.spin_once(timeout_sec=0.05)
        end = time.monotonic() + 2.5  # the workers' last estimates, and a /diagnostics report after them
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.05)
        executor.shutdown()
        node.destroy_node()
    codes = {name: stop(proc, signal.SIGINT)[0] for name, proc in procs.items()}
    return frames, windows, estimates, superseded, samples, codes


@pytest.mark.parametrize("seconds", [
    pytest.param(20.0, id="20s"),
    pytest.param(600.0, id="10min", marks=[pytest.mark.slow, pytest.mark.timeout(1200)]),  # beyond pytest.ini's 600 s
])
def test_soak_no_drops_memory_bounded(seconds, tmp_path):
    frames, windows, estimates, superseded, samples, codes = soak(seconds, tmp_path)
    assert set(codes.values()) == {0}, codes
    assert windows == set(range(frames)), f"{frames - len(windows)} of {frames} frames never reached /uv/window"
    expected_estimates = (frames - 200) // 10
    for family, count in estimates.items():
        # param_match's and fusion's workers estimate the newest window whenever they are free:
        # every window is estimated or counted as superseded on /diagnostics
        skipped = superseded.get(family, 0)
        assert count + skipped >= expected_estimates - 2, \
            f"{family}: {count} estimates and {skipped} superseded windows, expected about {expected_estimates}"
    warm_up_s = max(5.0, 0.1 * seconds)
    for name, series in samples.items():
        t0 = series[0][0]
        warm = [mb for t, mb in series if t - t0 >= warm_up_s]
        assert warm, name
        limit = GROWTH_LIMIT_MB + (QUEUE_MB if name in FRAME_HOLDERS else 0.0)
        assert max(warm) - warm[0] <= limit, f"{name}: resident set grew {max(warm) - warm[0]:.1f} MB (limit {limit:.0f})"
