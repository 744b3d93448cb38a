"""What a recorder killed outright (SIGKILL) loses: uv_imager (real time, 100 Hz) -> aoa_rings,
recorded, the recorder killed at a seeded random moment while frames flow, then bag_recover.

    scripts/run.sh python bench/bench_sigkill.py --kills 5

Two recordings per kill: "frames" (/uv/frame, /uv/rings, /uv/window: six 128 x 128 sensors,
about 0.2 MB a frame) and "sums" (/uv/rings, /uv/window, as the ring-level reference bag). The
loss is measured on /uv/window, one message per frame: frames lost = windows this monitor had
received before the kill minus windows in the recovered bag; ms lost = kill time minus the log
time of the last recovered window (both on the system clock). The recovered bag is read with
rosbags' AnyReader, independently of the project's reader. Writes bench/results/sigkill.json.
"""
from __future__ import annotations

import argparse
import os
import random
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import rclpy
from ament_index_python.packages import get_package_prefix
from rosbags.highlevel import AnyReader

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_results import machine, write  # noqa: E402
from tti_msgs.msg import RingSums  # noqa: E402

TOPICS = {"frames": "[/uv/frame,/uv/rings,/uv/window]", "sums": "[/uv/rings,/uv/window]"}


def spawn(package: str, exe: str, *params: str) -> subprocess.Popen:
    path = os.path.join(get_package_prefix(package), "lib", package, exe)
    return subprocess.Popen([path, "--ros-args"] + [a for p in params for a in ("-p", p)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def recovered_windows(broken: Path, out: Path) -> list[int]:
    path = os.path.join(get_package_prefix("tti_bringup"), "lib", "tti_bringup", "bag_recover")
    subprocess.run([path, str(broken), str(out)], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, timeout=120)
    if not (out / "metadata.yaml").exists():
        return []
    with AnyReader([out]) as reader:
        conns = [c for c in reader.connections if c.topic == "/uv/window"]
        return [log_ns for _c, log_ns, _raw in reader.messages(connections=conns)]


def one_kill(node, kind: str, kill_after_s: float, tmp: Path) -> dict:
    bag = tmp / f"{kind}_{kill_after_s:.3f}"
    arrivals = []
    sub = node.create_subscription(RingSums, "/uv/window", lambda _m: arrivals.append(time.time_ns()), 1000)
    record = spawn("tti_bringup", "record", f"output:={bag}", f"topics:={TOPICS[kind]}")
    rings = spawn("tti_estimator", "aoa_rings")
    deadline = time.monotonic() + 30
    while time.monotonic() < deadline and (node.count_publishers("/uv/window") < 1
                                           or node.count_subscribers("/uv/window") < 2):
        rclpy.spin_once(node, timeout_sec=0.1)
    duration_s = kill_after_s + 2.0
    sim = spawn("tti_sensor_sim", "uv_imager", "intensity_mw_sr:=500.0", "velocity_mps:=20.0",
                f"start_range_m:={20.0 * duration_s + 500.0}", "atmosphere:=1", "stop_range_m:=100.0",
                f"duration_s:={duration_s}", "stamp_from_clock:=true", "wait_for_subscribers:=2")
    while not arrivals and sim.poll() is None:
        rclpy.spin_once(node, timeout_sec=0.01)
    kill_at = time.monotonic() + kill_after_s
    while time.monotonic() < kill_at:
        rclpy.spin_once(node, timeout_sec=0.005)
    record.send_signal(signal.SIGKILL)
    kill_ns = time.time_ns()
    record.wait()
    received = sum(1 for t in arrivals if t <= kill_ns)
    for proc in (sim, rings):
        proc.send_signal(signal.SIGINT)
        proc.wait(timeout=30)
    node.destroy_subscription(sub)
    windows = recovered_windows(bag, tmp / f"{bag.name}_recovered")
    return {"kind": kind, "kill_after_s": kill_after_s, "windows_received": received, "windows_recovered": len(windows),
            "frames_lost": received - len(windows),
            "ms_lost": (kill_ns - max(windows)) * 1e-6 if windows else None}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--kills", type=int, default=5, help="kills per recording kind")
    parser.add_argument("--seed", type=int, default=7)
    parser.add_argument("--label", default="", help="a name for the code measured (e.g. main)")
    opts = parser.parse_args()
    rng = random.Random(opts.seed)
    rclpy.init()
    node = rclpy.create_node("sigkill_monitor")
    tmp = Path(tempfile.mkdtemp())
    runs = [one_kill(node, kind, rng.uniform(1.0, 3.0), tmp) for _ in range(opts.kills) for kind in TOPICS]
    node.destroy_node()
    rclpy.shutdown()
    summary = {}
    for kind in TOPICS:
        mine = [r for r in runs if r["kind"] == kind]
        ms = [r["ms_lost"] for r in mine if r["ms_lost"] is not None]
        summary[kind] = {"frames_lost_max": max(r["frames_lost"] for r in mine),
                         "frames_lost_median": float(np.median([r["frames_lost"] for r in mine])),
                         "ms_lost_max": max(ms) if ms else None, "ms_lost_median": float(np.median(ms)) if ms else None,
                         "nothing_recovered": sum(1 for r in mine if r["ms_lost"] is None)}
    results = {"label": opts.label, "summary": summary, "runs": runs, "machine": machine()}
    name = f"sigkill_{opts.label}" if opts.label else "sigkill"
    write(name, results)
    for kind, s in summary.items():
        print(f"{kind}: {s}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
