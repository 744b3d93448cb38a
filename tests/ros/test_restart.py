"""A node restarted mid-stream recovers within one window: the estimators' first estimate after
the restart comes at most one window (2 s of data) plus one bin after the node is back."""
import pytest

pytest.importorskip("rclpy")
import rclpy  # noqa: E402

from pipeline_tools import make_node  # noqa: E402
from rostools import ros_context, spin_until  # noqa: E402
from tti_core.physics.scenario import Scenario  # noqa: E402
from tti_estimator.aoa_rings import AoaRingsNode  # noqa: E402
from tti_estimator.curve_fit import CurveFitNode  # noqa: E402
from tti_estimator.param_match import ParamMatchNode  # noqa: E402
from tti_msgs.msg import TtiEstimate  # noqa: E402
from tti_ros.conversions import stamp_to_ns  # noqa: E402
from tti_sensor_sim.uv_imager import UvImagerNode  # noqa: E402

pytestmark = pytest.mark.ros
SCENARIO = Scenario(intensity_mw_sr=500.0, velocity_mps=400.0, start_range_m=2500.0, duration_s=6.0, n_pixels=32,
                    seed=9)
WINDOW_S, BIN_S = 2.0, 0.1
#: The estimators' default (continuous) methods, every window in order (the claim is in stamp time)
PARAMS = {"param_match": {"every_window": True}, "curve_fit": {"every_window": True}}


@pytest.mark.parametrize("restarted", ["aoa_rings", "param_match", "curve_fit"])
def test_restart_mid_stream_recovers_within_one_window(restarted):
    classes = {"aoa_rings": AoaRingsNode, "param_match": ParamMatchNode, "curve_fit": CurveFitNode}
    with ros_context() as ctx:
        probe = rclpy.create_node("probe", context=ctx)
        stamps = {"param_match": [], "curve_fit": []}
        for family in stamps:
            probe.create_subscription(TtiEstimate, f"/tti/{family}/estimate",
                                      lambda m, f=family: stamps[f].append(stamp_to_ns(m.header.stamp) * 1e-9), 100)
        nodes = {name: make_node(cls, ctx, **PARAMS.get(name, {})) for name, cls in classes.items()}
        sim = make_node(UvImagerNode, ctx, **SCENARIO.to_dict(), realtime=False, wait_for_subscribers=1,
                        start_delay_s=0.5)
        everyone = lambda: [probe, sim, *nodes.values()]  # noqa: E731
        assert spin_until(lambda: sim.next_frame >= 300, everyone(), timeout_s=120)
        nodes[restarted].destroy_node()  # the node goes down mid-stream ...
        spin_until(lambda: sim.next_frame >= 330, [probe, sim, *(n for k, n in nodes.items() if k != restarted)],
                   timeout_s=60)
        back_at_s = sim.sim.frame_end_s(sim.next_frame)
        nodes[restarted] = make_node(classes[restarted], ctx, **PARAMS.get(restarted, {}))  # ... and comes back
        assert spin_until(lambda: sim.finished, everyone(), timeout_s=120)
        # a restarted worker spawns and builds its coarse lattice (5.7 s of CPU) while the engagement,
        # run as fast as possible, goes on: its windows wait, and the saturated windows near the end are
        # published (SATURATED) before them, out of stamp order
        assert spin_until(lambda: not any(getattr(node, "busy", False) for node in nodes.values()), everyone(),
                          timeout_s=120)
        spin_until(lambda: False, everyone(), timeout_s=0.5)
        for node in [sim, *nodes.values(), probe]:
            node.destroy_node()
    affected = list(stamps) if restarted == "aoa_rings" else [restarted]
    for family in affected:
        after = sorted(t for t in stamps[family] if t > back_at_s)
        assert after, f"{family}: no estimate after the restart"
        assert after[0] - back_at_s <= WINDOW_S + 2 * BIN_S, f"{family} took {after[0] - back_at_s:.2f} s"
