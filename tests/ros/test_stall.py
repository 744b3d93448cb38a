"""What a real-time link promises when its consumer stalls: every lost frame counted, none lost
silently, estimates back within one window.

Real time, across processes, at 100 Hz (six 128 x 128 sensors, the imager the estimators'
models are built for: with fewer pixels their fit test rightly says MISFIT): the ring node is
stopped (SIGSTOP) until the imager has sent twice as many frames as its frame queue holds
(tti_ros.qos: 300), so frames are lost whatever the machine's load: 6 s on an idle machine, longer
when a loaded imager falls behind (a fixed 6 s lost only 76 frames beside a second test process and
a benchmark). Afterwards:
- the frames missing from /uv/window are exactly those aoa_rings counts as `frames_missed` on
  /diagnostics, and the recorded bag holds that count (it records /diagnostics). The last frame's
  window arrives: the imager waits for its subscribers' acknowledgements before it exits (frames
  still queued for a lagging ring node once left with its process, uncounted: the compat lane at
  load lost the last ones);
- the parameter matcher's first estimate after the gap is at most one window (20 bins, 2 s of
  frames) and a bin after the first frame past it, in stamp time, so a busy machine cannot fail it.
"""
import signal

import pytest

pytest.importorskip("rclpy")
import rclpy  # noqa: E402
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rclpy.serialization import deserialize_message  # noqa: E402

from rostools import ros_context, spawn, spin_for, stop  # noqa: E402
from tti_ros.bagio import read_bag  # noqa: E402
from tti_msgs.msg import EngagementTruth, RingSums, TtiEstimate  # noqa: E402
from tti_ros.conversions import stamp_to_ns  # noqa: E402

pytestmark = pytest.mark.ros
STALL_FRAMES = 600  # frames the imager sends while aoa_rings is stopped: twice its queue, about 300 lost
STALL_MAX_S = 30.0  # (at least 100 lost asserted)
WINDOW_S, BIN_S = 2.0, 0.1
N_FRAMES = 1200  # 12 s at 100 Hz: 4500 m to 900 m at 300 m/s


def frames_missed(status_values) -> int:
    return int({kv.key: kv.value for kv in status_values}.get("frames_missed", 0))


def lost_frames(windows: dict[int, int]) -> list[int]:
    """Frame indices missing from the windows received."""
    return sorted(set(range(max(windows, default=-1) + 1)) - set(windows))


def resumed_stamp_ns(windows: dict[int, int]) -> int:
    """The stamp of the first window past the last lost frame (windows: last frame index -> stamp)."""
    lost_last = max(lost_frames(windows), default=-1)
    return min(stamp for index, stamp in windows.items() if index > lost_last)


def test_a_stalled_ring_node_loses_frames_counted_and_recovers(tmp_path):
    bag = tmp_path / "stall"
    procs = {
        "record": spawn("tti_bringup", "record", "-p", f"output:={bag}",
                        "-p", "topics:=[/uv/window,/diagnostics,/tti/param_match/estimate]"),
        # every window in order: the claim is in stamp time, and the live policy (the newest window when
        # the worker is free) skips the burst of windows a resumed ring node sends (4.3 s of data once,
        # on the compat lane at load)
        "param_match": spawn("tti_estimator", "param_match", "-p", "every_window:=true"),
        # the link watch: a reader left deaf by the shared-memory transport after the stall is
        # rebuilt, the frames lost meanwhile counted (tti_ros.link_watch; about one stall in 100)
        "aoa_rings": spawn("tti_estimator", "aoa_rings", "-p", "frame_silence_s:=5.0"),
    }
    windows, estimates, invalid_estimates, missed_live, reporting, sent = {}, [], [], [0], set(), [-1]

    def on_window(msg):
        windows[msg.last_frame_index] = stamp_to_ns(msg.header.stamp)

    with ros_context() as ctx:
        node = rclpy.create_node("stall_monitor", context=ctx)
        executor = SingleThreadedExecutor(context=ctx)
        executor.add_node(node)
        node.create_subscription(RingSums, "/uv/window", on_window, 2000)
        node.create_subscription(TtiEstimate, "/tti/param_match/estimate",
                                 lambda m: (estimates if m.valid else invalid_estimates).append(
                                     (stamp_to_ns(m.header.stamp), m.status, m.message)), 200)
        def on_diagnostics(msg):
            for status in msg.status:
                reporting.add(status.name.rsplit("/", 1)[-1])
                if status.name.endswith("aoa_rings"):
                    missed_live[0] = frames_missed(status.values)

        node.create_subscription(DiagnosticArray, "/diagnostics", on_diagnostics, 100)
        # the imager's progress while the ring node is stopped: its truth carries each frame's index
        node.create_subscription(EngagementTruth, "/tti/truth", lambda m: sent.__setitem__(0, m.frame_index), 300)

        def spin(seconds, until=lambda: False):
            return spin_for(executor, seconds, until)

        # param_match reports on /diagnostics once its canonical set is loaded (built on a first run)
        assert spin(240, lambda: node.count_subscribers("/uv/frame") >= 1 and
                        node.count_subscribers("/uv/window") >= 2 and {"param_match", "aoa_rings"} <= reporting)
        procs["uv_imager"] = spawn("tti_sensor_sim", "uv_imager", "-p", "intensity_mw_sr:=500.0",
                                   "-p", "velocity_mps:=300.0", "-p", "start_range_m:=4500.0",
                                   "-p", f"duration_s:={N_FRAMES / 100 - 0.005}", "-p", "n_pixels:=128",
                                   "-p", "wait_for_subscribers:=1", "-p", "start_delay_s:=1.0")
        assert spin(60, lambda: len(windows) >= 250), "the pipeline never got going"
        procs["aoa_rings"].send_signal(signal.SIGSTOP)
        stopped_at = sent[0]
        spin(STALL_MAX_S, lambda: sent[0] - stopped_at >= STALL_FRAMES)
        procs["aoa_rings"].send_signal(signal.SIGCONT)
        assert spin(60, lambda: procs["uv_imager"].poll() is not None)
        # the last window, and the count on /diagnostics
        spin(20, lambda: max(windows, default=-1) == N_FRAMES - 1 and missed_live[0] > 0)
        if max(windows) != N_FRAMES - 1:  # what the ring node and the imager said, to tell why
            said = {name: stop(procs[name], signal.SIGINT)[2][-2000:] for name in ("aoa_rings", "uv_imager")}
            pytest.fail(f"windows ended at frame {max(windows)}; /diagnostics counted {missed_live[0]} "
                        f"frames missed; stderr: {said}")
        # every_window queues the resumed burst, so the worker may finish it seconds after the last
        # window (on the compat lane at load, not within 2 s): wait for a valid estimate past the gap,
        # then for the next /diagnostics
        spin(60, lambda: any(t >= resumed_stamp_ns(windows) for t, _, _ in estimates))
        spin(2.0)
        executor.shutdown()
        node.destroy_node()
    codes = {name: stop(proc, signal.SIGINT)[0] for name, proc in procs.items()}
    assert set(codes.values()) == {0}, codes

    lost = lost_frames(windows)
    assert len(lost) >= 100, f"the stall lost only {len(lost)} frames: the test did not test a loss"
    assert missed_live[0] == len(lost), f"/diagnostics counts {missed_live[0]} frames missed, {len(lost)} were lost"
    in_bag = [frames_missed(s.values) for msg in read_bag(bag, ["/diagnostics"])
              for s in deserialize_message(msg.data, DiagnosticArray).status if s.name.endswith("aoa_rings")]
    assert max(in_bag) == len(lost), "the bag does not account for every lost frame"
    recorded_windows = sum(1 for _ in read_bag(bag, ["/uv/window"]))
    assert recorded_windows == len(windows)

    resumed_ns = resumed_stamp_ns(windows)
    after = sorted(t for t, _, _ in estimates if t >= resumed_ns)
    assert after, f"no valid estimate after the stall; invalid ones: {[e for e in invalid_estimates if e[0] >= resumed_ns]}"
    assert (after[0] - resumed_ns) * 1e-9 <= WINDOW_S + BIN_S + 1e-6, \
        f"estimates resumed {(after[0] - resumed_ns) * 1e-9:.2f} s of data after the gap"
