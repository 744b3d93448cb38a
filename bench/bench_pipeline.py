"""Live pipeline across processes: uv_imager (real time, 100 Hz, six 128 x 128 sensors) ->
aoa_rings, with the recorder, for a while; dropped frames, CPU per node, latency from frame
stamp to /uv/window arrival, bag size per second.

    scripts/run.sh python bench/bench_pipeline.py --seconds 60

Frames are stamped from the clock (stamp_from_clock: the end of integration, before the frame
is rendered), so latency = arrival of the /uv/window message here minus its frame's stamp: it
counts rendering, publishing, the ring node and two DDS hops. The monitor does not subscribe
to the frames itself (deserializing them in Python would delay its own /uv/window callbacks and
inflate the latency it measures); the frames that arrived are counted in the bag. CPU from /proc/<pid>/stat over
the run, as a fraction of one core. With --estimators, the estimator nodes run too, each with its
defaults (param_match, curve_fit, fusion and the tracker on fusion), and the latency from the
frame stamp to each estimate topic's arrival (an estimate is stamped with its window's last
frame) is measured per topic: their compute time included. Resident set of each process, sampled every second: at the
end of the warm-up (10 % of the run, at least 5 s, as tests/ros/test_soak.py) and at the end.

With --baseline-rev REV the same run is made first with the imager, the aoa_rings node and the
recorder of revision REV (its tti_core, tti_ros, tti_sensor_sim, tti_estimator and tti_bringup
sources extracted with `git archive`, ahead on their PYTHONPATH), then with today's, and both
are written with their ratios. Writes
bench/results/pipeline.json
(--name: another name; the 10-minute run is pipeline_600s).
"""
from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import rclpy
from ament_index_python.packages import get_package_prefix

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_results import baseline_env, machine, write  # noqa: E402
from tti_msgs.msg import RingSums, TtiEstimate  # noqa: E402
from tti_ros import qos  # noqa: E402
from tti_ros.bagio import bag_topics  # noqa: E402
from tti_ros.conversions import stamp_to_ns  # noqa: E402

CLOCK_TICKS = os.sysconf("SC_CLK_TCK")


def cpu_seconds(pid: int) -> float:
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / CLOCK_TICKS


#: The sources the imager, aoa_rings and the recorder run on: each folder holds the package of its name.
NODE_SOURCES = ("src", "tti_ros", "tti_sensor_sim", "tti_estimator", "tti_bringup")


def spawn(package: str, exe: str, *params: str, env: dict | None = None) -> subprocess.Popen:
    path = os.path.join(get_package_prefix(package), "lib", package, exe)
    args = [path, "--ros-args"] + [a for p in params for a in ("-p", p)]
    return subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)


#: --estimators: estimate topic family -> (package, executable, parameters), each node's defaults.
ESTIMATOR_NODES = {"param_match": ("tti_estimator", "param_match", ()), "curve_fit": ("tti_estimator", "curve_fit", ()),
                   "fusion": ("tti_estimator", "fusion", ()), "track": ("tti_estimator", "tracker", ())}
#: Longest wait for the estimator nodes' publishers (param_match builds its canonical set first).
ESTIMATOR_START_S = 300.0


def rss_mb(pid: int) -> float:
    """Resident set of a process [MB], from /proc/<pid>/status (nan once it is gone)."""
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024
    except OSError:
        pass
    return float("nan")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=60.0)
    parser.add_argument("--name", default="pipeline", help="results file: bench/results/NAME.json")
    parser.add_argument("--estimators", action="store_true", help="run the estimator nodes too and time their outputs")
    parser.add_argument("--baseline-rev", help="also run with the nodes of this git revision, first")
    opts = parser.parse_args()
    rclpy.init()
    node = rclpy.create_node("bench_monitor")
    results = {}
    if opts.baseline_rev:
        with baseline_env(opts.baseline_rev, NODE_SOURCES) as env:
            results["baseline"] = dict(measure(node, opts.seconds, env, opts.estimators), rev=opts.baseline_rev)
    results["ours"] = measure(node, opts.seconds, None, opts.estimators)
    if opts.baseline_rev:
        base, ours = results["baseline"], results["ours"]
        results["ratio_ours_to_baseline"] = {
            **{f"{name}_cpu": ours["cpu_fraction_of_one_core"][name] / base["cpu_fraction_of_one_core"][name]
               for name in ("uv_imager", "aoa_rings", "record")},
            "latency_ms_median": ours["latency_ms_median"] / base["latency_ms_median"],
            "latency_ms_p99": ours["latency_ms_p99"] / base["latency_ms_p99"]}
    results["machine"] = machine()
    node.destroy_node()
    rclpy.shutdown()
    write(opts.name, results)
    print(json.dumps(results, indent=2))
    return 0


def measure(node, seconds: float, env: dict | None, estimators: bool = False) -> dict:
    """One run of `seconds` at 100 Hz; env: the nodes' environment (None: ours); estimators: with
    the estimator nodes (ESTIMATOR_NODES), their latencies measured."""
    n_frames = int(seconds * 100)
    bag = Path(tempfile.mkdtemp()) / "bag"
    latency_ms, windows = [], []
    monitor = node.create_subscription(RingSums, "/uv/window", lambda m: (
        latency_ms.append((time.time_ns() - stamp_to_ns(m.header.stamp)) * 1e-6), windows.append(m.last_frame_index)),
        1000)
    procs = {"record": spawn("tti_bringup", "record", f"output:={bag}", "topics:=[/uv/frame,/uv/rings,/uv/window]", env=env),
             "aoa_rings": spawn("tti_estimator", "aoa_rings", env=env)}
    estimate_ms = {family: [] for family in (ESTIMATOR_NODES if estimators else {})}
    subs = [monitor] + [node.create_subscription(TtiEstimate, f"/tti/{family}/estimate", lambda m, f=family: (
        estimate_ms[f].append((time.time_ns() - stamp_to_ns(m.header.stamp)) * 1e-6)), 1000) for family in estimate_ms]
    for family in estimate_ms:
        package, exe, params = ESTIMATOR_NODES[family]
        procs[exe] = spawn(package, exe, *params, env=env)
    deadline = time.monotonic() + (ESTIMATOR_START_S if estimators else 30)
    # aoa_rings' subscription; the recorder subscribes once it sees the imager's publisher (it learns
    # the type from it), which the imager's wait_for_subscribers:=2 waits for
    while time.monotonic() < deadline and (node.count_publishers("/uv/window") < 1 or node.count_subscribers("/uv/frame") < 1
                                           or any(node.count_publishers(f"/tti/{f}/estimate") < 1 for f in estimate_ms)):
        rclpy.spin_once(node, timeout_sec=0.1)
    # a long, slow, bright engagement: a source in view for the whole run
    velocity_mps = min(20.0, 9000.0 / seconds)  # the start within the tables' 10 km
    sim = spawn("tti_sensor_sim", "uv_imager", "intensity_mw_sr:=500.0", f"velocity_mps:={velocity_mps}",
                f"start_range_m:={velocity_mps * seconds + 500.0}", "atmosphere:=1", "stop_range_m:=100.0",
                f"duration_s:={seconds - 0.01}", "stamp_from_clock:=true", "wait_for_subscribers:=2", env=env)
    procs["uv_imager"] = sim
    cpu0 = {name: cpu_seconds(p.pid) for name, p in procs.items()}
    wall0 = time.monotonic()
    warm_up_s, next_sample = max(5.0, 0.1 * seconds), wall0
    rss = {name: {} for name in procs}  # name: {"warm": MB, "end": MB}
    while True:  # wait4 keeps the simulator's CPU time, which /proc loses when it exits
        pid, _status, usage = os.wait4(sim.pid, os.WNOHANG)
        if pid:
            break
        if time.monotonic() >= next_sample:
            key = "warm" if time.monotonic() - wall0 <= warm_up_s else "end"
            for name, proc in procs.items():
                rss[name][key] = rss_mb(proc.pid)
            next_sample += 1.0
        rclpy.spin_once(node, timeout_sec=0.05)
    wall = time.monotonic() - wall0
    sim_cpu = usage.ru_utime + usage.ru_stime - cpu0.pop("uv_imager")
    end = time.monotonic() + 3.0
    while time.monotonic() < end and len(windows) < n_frames:
        rclpy.spin_once(node, timeout_sec=0.05)
    cpu = {name: cpu_seconds(procs[name].pid) - cpu0[name] for name in cpu0}
    cpu["uv_imager"] = sim_cpu
    for name in procs:
        if name != "uv_imager":
            procs[name].send_signal(signal.SIGINT)
            procs[name].wait(timeout=30)
    size = sum(f.stat().st_size for f in bag.iterdir())
    lat = np.array(latency_ms)
    results = {
        "seconds": seconds, "frames_published": n_frames, "frames_in_bag": bag_topics(bag)["/uv/frame"][1],
        "windows_received": len(windows), "dropped_frames": n_frames - len(set(windows)),
        "latency_ms_median": float(np.median(lat)), "latency_ms_p99": float(np.percentile(lat, 99)),
        "cpu_fraction_of_one_core": {name: c / wall for name, c in cpu.items()},
        "bag_mb_per_s": size / 1e6 / seconds,
        "rss_mb": {name: {"after_warm_up": round(r["warm"], 1), "end": round(r["end"], 1),
                          "growth_pct": round(100 * (r["end"] / r["warm"] - 1), 1)} for name, r in rss.items()},
        "qos": f"reliable, keep_last {qos.DEPTH['frames']} (frames), {qos.DEPTH['sums']} (sums); Fast DDS defaults "
               "(shared memory on one host)",
    }
    results["estimate_latency_ms"] = {f"/tti/{family}/estimate": {
        "estimates": len(ms), "median": float(np.median(ms)) if ms else None,
        "p99": float(np.percentile(ms, 99)) if ms else None} for family, ms in estimate_ms.items()}
    for sub in subs:
        node.destroy_subscription(sub)
    return results


if __name__ == "__main__":
    raise SystemExit(main())
