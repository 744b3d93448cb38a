"""The main job (`make demo`): the default engagement through every real-time estimator, with
the estimates, their truth, a plot and a bag written, and a summary printed."""
import csv
import math
import subprocess

import pytest

pytest.importorskip("rclpy")

from rostools import executable  # noqa: E402
from tti_bringup.demo import LABELS  # noqa: E402
from tti_bringup.pipeline import REAL_TIME_ESTIMATORS  # noqa: E402

pytestmark = pytest.mark.ros
N_WINDOWS = 63  # the default engagement (871 frames): one estimate a ring bin once 20 are held


#: Real time is slow-marked: its nodes share one executor at the frames' own pace. In one
#: fresh-clone suite a stall left the last windows unestimated when the engagement ended (17 of
#: 63): the run then ended 1.5 s after the simulator. It now ends once every estimator has caught
#: up with the truth (demo.Monitor.finished); frames can still drop if the ring node falls more
#: than its queue (3 s of frames) behind. --fast waits for the nodes: nothing can drop.
@pytest.mark.parametrize("speed", [["--fast"], pytest.param([], marks=pytest.mark.slow)], ids=["fast", "real_time"])
def test_demo_writes_every_estimate_with_its_truth(tmp_path, speed):
    out = tmp_path / "demo"
    proc = subprocess.run([str(executable("tti_bringup", "demo")), *speed, "--out", str(out)], capture_output=True,
                          text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert (out / "bag" / "metadata.yaml").is_file() and (out / "estimates.png").stat().st_size > 10_000
    rows = list(csv.DictReader(open(out / "estimates.csv")))
    for family in REAL_TIME_ESTIMATORS:
        mine = [r for r in rows if r["family"] == family]
        assert len(mine) == N_WINDOWS and all(math.isfinite(float(r["true_tti_s"])) for r in mine), family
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
