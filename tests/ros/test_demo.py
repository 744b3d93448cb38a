"""The main job (`make demo`): the default engagement through every real-time estimator, with
the estimates, their truth, a plot and a bag written, and a summary printed."""
import csv
import math
import subprocess

import pytest

pytest.importorskip("rclpy")
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from rclpy.serialization import deserialize_message  # noqa: E402

from rostools import executable  # noqa: E402
from tti_bringup.demo import LABELS  # noqa: E402
from tti_bringup.pipeline import ESTIMATORS, REAL_TIME_ESTIMATORS  # noqa: E402
from tti_ros.bagio import read_bag  # noqa: E402

pytestmark = pytest.mark.ros
#: The default engagement: 871 frames, the source above the noise from frame 1 (frame 61 before issue 21's
#: aerosol profile halved the haze at 1.5 km), 86 ring bins: an estimate a bin once 20 are held
N_WINDOWS = 67


def counted_losses(bag) -> dict[str, int]:
    """node name -> frames or windows it counted as lost (frames_missed, window_reset), from the
    last /diagnostics each node published into the bag."""
    last = {}
    for msg in read_bag(bag, ["/diagnostics"]):
        for status in deserialize_message(msg.data, DiagnosticArray).status:
            values = {kv.key: kv.value for kv in status.values}
            last[status.name.lstrip("/")] = sum(int(values.get(k, 0)) for k in ("frames_missed", "window_reset"))
    return last


#: Real time is slow-marked: its nodes share one executor at the frames' own pace, and on a
#: loaded machine the ring node can fall more than its queue (3 s of frames) behind and lose
#: frames. What real time promises is then that no estimate is missing silently: a family with
#: fewer than N_WINDOWS estimates has a loss counted on /diagnostics (in the bag) by the ring node or by
#: its own node. --fast waits for the nodes: nothing can drop, all arrive.
@pytest.mark.parametrize("speed", [["--fast"], pytest.param([], marks=pytest.mark.slow)], ids=["fast", "real_time"])
def test_demo_writes_every_estimate_with_its_truth(tmp_path, speed):
    out = tmp_path / "demo"
    proc = subprocess.run([str(executable("tti_bringup", "demo")), *speed, "--out", str(out)], capture_output=True,
                          text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert (out / "bag" / "metadata.yaml").is_file() and (out / "estimates.png").stat().st_size > 10_000
    rows = list(csv.DictReader(open(out / "estimates.csv")))
    losses = counted_losses(out / "bag")
    for family in REAL_TIME_ESTIMATORS:
        mine = [r for r in rows if r["family"] == family]
        assert all(math.isfinite(float(r["true_tti_s"])) for r in mine), family
        counted = losses.get("aoa_rings", 0) + losses.get(ESTIMATORS[family].name, 0)
        fast = bool(speed)  # nothing can drop: every window is estimated
        assert len(mine) == N_WINDOWS or (not fast and counted), \
            f"{family}: {len(mine)} of {N_WINDOWS} estimates, {counted} losses counted on /diagnostics"
        assert f"{LABELS[family]:>12}: " in proc.stdout
    joint = [r for r in rows if r["family"] == "fusion"]
    rms = math.sqrt(sum((float(r["tti_s"]) - float(r["true_tti_s"])) ** 2 for r in joint) / len(joint))
    assert rms < 0.5  # measured 0.16 s


def test_the_plot_band_breaks_where_no_valid_estimate_is():
    """A lost stretch of windows (frames dropped on a loaded machine) or a run of invalid
    estimates is a gap in the plot, not a band drawn across it."""
    from tti_bringup.demo import BAND_GAP_S, runs
    t = [0.0, 0.1, 0.2, 2.0, 2.1, 5.0]
    assert runs(t, BAND_GAP_S) == [(0, 3), (3, 5), (5, 6)]
    assert runs([1.0], BAND_GAP_S) == [(0, 1)]
