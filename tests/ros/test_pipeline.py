"""uv_imager -> aoa_rings, in one process and across processes: the ring and window sums equal,
to the count, what tti_core computes from the same seeded frames; replays give the same sums."""
import pytest

pytest.importorskip("rclpy")
import rclpy  # noqa: E402

from pipeline_tools import Collector, close, library_sums, make_node  # noqa: E402
from rostools import ros_context, spawn, spin_until, stop  # noqa: E402
from tti_core.physics.scenario import Scenario  # noqa: E402
from tti_estimator.aoa_rings import AoaRingsNode  # noqa: E402
from tti_msgs.msg import UvFrame  # noqa: E402
from tti_ros.conversions import stamp_to_ns  # noqa: E402
from tti_sensor_sim.uv_imager import UvImagerNode  # noqa: E402

pytestmark = pytest.mark.ros

#: A short, small-sensor engagement: 60 frames (6 bins), AOA off the sensor axes.
SCENARIO = Scenario(intensity_mw_sr=150.0, velocity_mps=500.0, start_range_m=1500.0, duration_s=0.595,
                    azimuth_deg=30.0, elevation_deg=20.0, n_pixels=32, seed=11)
N_FRAMES = SCENARIO.n_frames


def scenario_overrides(scenario=SCENARIO, **extra):
    return {**scenario.to_dict(), **extra}


def run_in_process(scenario=SCENARIO, realtime=False):
    with ros_context() as ctx:
        probe = rclpy.create_node("collector", context=ctx)
        got = Collector(probe)
        rings = make_node(AoaRingsNode, ctx)
        matched = lambda: rings.window_pub.get_subscription_count() and rings.rings_pub.get_subscription_count()  # noqa: E731
        assert spin_until(matched, [probe, rings])
        sim = make_node(UvImagerNode, ctx, **scenario_overrides(scenario, realtime=realtime, wait_for_subscribers=1))
        nodes = [probe, rings, sim]
        assert spin_until(lambda: sim.finished and len(got.window) == scenario.n_frames, nodes, timeout_s=120)
        spin_until(lambda: len(got.rings) == scenario.n_frames // 10, nodes, timeout_s=10)
        close([sim, rings, probe])
    return got


@pytest.fixture(scope="module")
def expected():
    return library_sums(SCENARIO, N_FRAMES)


def test_in_process_sums_equal_the_library(expected):
    got = run_in_process()
    assert got.window == expected[0]
    assert got.rings == expected[1] and len(got.rings) == N_FRAMES // 10


def test_across_processes_sums_equal_the_library(expected):
    ros_args = [a for k, v in scenario_overrides(realtime=False, wait_for_subscribers=1).items()
                for a in ("-p", f"{k}:={str(v).lower() if isinstance(v, bool) else v}")]
    rings = spawn("tti_estimator", "aoa_rings")
    with ros_context() as ctx:
        probe = rclpy.create_node("collector", context=ctx)
        got = Collector(probe)
        assert spin_until(lambda: probe.count_publishers("/uv/window") and probe.count_publishers("/uv/rings"), [probe])
        sim = spawn("tti_sensor_sim", "uv_imager", *ros_args)
        done = spin_until(lambda: len(got.rings) == N_FRAMES // 10 and len(got.window) == N_FRAMES, [probe],
                          timeout_s=120)
        probe.destroy_node()
    sim_code, _, sim_err = stop(sim)
    rings_code, _, rings_err = stop(rings)
    assert done, f"collected {len(got.window)} windows, {len(got.rings)} bins\n{sim_err}\n{rings_err}"
    assert (sim_code, rings_code) == (0, 0)
    assert got.window == expected[0] and got.rings == expected[1]


def test_real_time_run_is_the_same_engagement(expected):
    short = SCENARIO.with_values(duration_s=0.195)
    got = run_in_process(short, realtime=True)
    assert got.window == [w for w in expected[0] if w[0] < short.n_frames]


def test_clock_stamps_start_when_frame_zero_goes_out():
    """stamp_from_clock: the wait for subscribers and start_delay_s are not counted in the stamps.

    The imager waits 1.5 s for a subscriber that comes late; frame 0's stamp (the end of its
    integration) must then be later than the subscriber's arrival, by at most the start delay
    and one frame, plus scheduling slack of the spin loop (generous: shared machine).
    """
    short = SCENARIO.with_values(duration_s=0.095)
    with ros_context() as ctx:
        sim = make_node(UvImagerNode, ctx, **scenario_overrides(short, realtime=True, stamp_from_clock=True,
                                                              wait_for_subscribers=1, start_delay_s=0.2))
        spin_until(lambda: False, [sim], timeout_s=1.5)
        probe = rclpy.create_node("collector", context=ctx)
        stamps = []
        probe.create_subscription(UvFrame, "/uv/frame", lambda m: stamps.append(stamp_to_ns(m.header.stamp)), 100)
        subscribed_ns = probe.get_clock().now().nanoseconds
        assert spin_until(lambda: len(stamps) == short.n_frames, [sim, probe], timeout_s=30)
        close([sim, probe])
    assert subscribed_ns + 0.2e9 < stamps[0] < subscribed_ns + 0.2e9 + 0.01e9 + 1.0e9
    assert stamps == [stamps[0] + k * 10_000_000 for k in range(short.n_frames)]


def test_real_time_catches_up_after_a_stall_without_a_burst():
    """A 1.5 s stall of the shared executor (an estimator building its tables) is made up a few
    frames a tick: every frame reaches a keep_last-100 subscriber, in order, and the frames after
    the stall go out faster than real time until the lag is gone."""
    import time

    from tti_ros import qos

    short = SCENARIO.with_values(duration_s=2.995)  # 300 frames
    with ros_context() as ctx:
        probe = rclpy.create_node("collector", context=ctx)
        got = []
        probe.create_subscription(UvFrame, "/uv/frame", lambda m: got.append(int(m.frame_index)), qos.profile("frames"))
        stalled = []
        probe.create_timer(0.05, lambda: (stalled.append(True), time.sleep(1.5)) if len(got) >= 20 and not stalled
                           else None)
        sim = make_node(UvImagerNode, ctx, **scenario_overrides(short, realtime=True, wait_for_subscribers=1))
        assert spin_until(lambda: sim.finished and len(got) == short.n_frames, [probe, sim], timeout_s=60)
        close([sim, probe])
    assert stalled and got == list(range(short.n_frames))


def test_processes_stop_in_the_order_of_the_data_flow():
    """The tracker stops after the estimators (stopped before them, it missed a lagging fusion
    node's last estimate that the recorder kept: issue 25 item 7), the recorder last."""
    from tti_bringup.pipeline import node_specs, stop_rank

    specs = node_specs(SCENARIO, False, "bag", ["track", "param_match", "fusion", "curve_fit_thesis"], True)
    order = [s.executable for s in sorted(specs, key=stop_rank)]
    assert order == ["uv_imager", "aoa_rings", "param_match", "curve_fit", "fusion", "tracker", "record"]


def test_processes_stop_at_once_when_a_node_refuses_its_parameters():
    """pipeline --processes: a node that exits with an error (here aoa_rings refusing four ring
    radii) ends the run at once with its code, before the engagement, not after it."""
    import time
    from dataclasses import replace

    from tti_bringup.pipeline import node_specs, run_processes

    specs = [replace(s, params={"ring_radii_deg": [2.5, 14.0, 45.0, 60.0]}) if s.executable == "aoa_rings" else s
             for s in node_specs(SCENARIO, True, None, ["track"], True)]
    start = time.monotonic()
    assert run_processes(specs) == 2
    assert time.monotonic() - start < 25.0  # the simulator alone would wait 30 s for its subscriber


def test_the_pipeline_runs_every_registered_estimator_its_node_accepts():
    """Each registry entry with a pipeline name is a pipeline estimator of that name, on its
    family's node, with a method parameter the node's choices hold; the nodes accept exactly the
    registered methods."""
    from tti_bringup.pipeline import ESTIMATORS, REAL_TIME_ESTIMATORS
    from tti_core.estimators import registry
    from tti_estimator import curve_fit, fusion, param_match

    choices = {"param_match": param_match.METHODS, "curve_fit": curve_fit.METHODS, "fusion": fusion.METHODS}
    for name, entry in registry.BY_PIPELINE_NAME.items():
        spec = ESTIMATORS[name]
        assert spec.name == name and spec.params["method"] in choices[spec.executable]
        assert (name in REAL_TIME_ESTIMATORS) == (not entry.optional)
    assert set(ESTIMATORS) == set(registry.BY_PIPELINE_NAME) | {"track"}
    accepted = ({f"param_match/{m}" for m in param_match.METHODS} | {f"curve_fit/{m}" for m in curve_fit.METHODS}
                | set(fusion.METHODS))
    assert accepted == set(registry.BY_METHOD)  # the nodes run the registered methods, no others
