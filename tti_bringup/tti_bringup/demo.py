"""demo: the main job. One simulated engagement through every node, estimates printed beside
the truth as they arrive, everything recorded to an MCAP bag, a plot of the estimates.

    ros2 run tti_bringup demo                      # default engagement, real time
    ros2 run tti_bringup demo --fast --out bags/demo/run1 --scenario my_engagement.yaml --set seed=4
    ros2 run tti_bringup demo --namespace /pod1    # every node and topic under /pod1

Writes into --out (default bags/demo/<date-time>): bag/ (rosbag2, MCAP), estimates.csv,
estimates.png; prints a live table and, at the end, each estimator's rms error and interval
coverage over the run. With --monitor only the monitor runs (table, CSV, plot), the nodes being
started elsewhere: by tti_bringup/launch/demo.launch.py, one process each.
"""
from __future__ import annotations

import csv
import math
import os
import sys
import time
from dataclasses import dataclass

from rclpy.node import Node
from rclpy.utilities import remove_ros_args

from tti_bringup.pipeline import REAL_TIME_ESTIMATORS, argument_parser, check_new_directory, checked_namespace, \
    node_specs, parse_overrides, resolve_scenario, run_composed, selected_estimators
from tti_msgs.msg import EngagementTruth, TtiConfidence, TtiEstimate
from tti_ros import qos, topics
from tti_ros.node_main import run
from tti_ros.conversions import stamp_to_ns
from tti_ros.pairing import EstimatePairs

#: Column label of each estimator family in the live table.
LABELS = {"param_match": "PM cont", "param_match_presets": "PM presets", "param_match_thesis": "PM thesis",
          "curve_fit": "CF cont", "curve_fit_thesis": "CF thesis", "curve_fit_hybrid": "CF hybrid",
          "curve_fit_profile": "CF profile", "fusion": "joint cont",
          "fusion_presets": "joint presets", "fusion_exact": "joint exact", "track": "track"}
PRINT_EVERY_S = 0.5
#: The plot's interval band breaks where valid estimates are further apart than this (1.5 ring bins).
BAND_GAP_S = 0.15
#: The run ends once every estimator's latest estimate is this close to the latest truth (one
#: ring bin: the engagement may end inside a bin) ...
CAUGHT_UP_S = 0.1 + 1e-6
#: ... or this long (wall time) after the last truth arrived, if some estimator never catches up:
#: long enough for the estimator workers to start (each builds its model and coarse lattice,
#: about 7 s of CPU): with 20 s, tests/ros/test_launch.py's 3 s --fast engagement (param_match
#: and curve_fit continuous, a process each) once ended with no estimate at load average 5.
GIVE_UP_S = 60.0


@dataclass
class Row:
    """One estimate, its interval and the truth at its stamp."""

    stamp_s: float
    family: str
    method: str
    valid: bool
    status: int
    tti_s: float
    lower_s: float
    upper_s: float
    level: float
    true_tti_s: float


class Monitor(Node):
    """Collect truth and estimates; print a table row every PRINT_EVERY_S of engagement time.

    A row at stamp S shows each estimator's latest estimate up to S carried to S: an estimate of
    TTI at its own stamp t predicts tti - (S - t) at S, so rows compare like with like. A row is
    printed once every estimator has published at or after S (an estimator in a worker process
    may lag the others by seconds; the rest at the end of the run). The monitor
    is `finished` (the run may end) once every estimator has caught up with the truth: on a
    loaded machine the nodes can fall seconds behind the simulator, whose end alone would leave
    their last windows unestimated.
    """

    def __init__(self, families: list[str], **node_kwargs):
        super().__init__("demo_monitor", **node_kwargs)
        self.families = families
        self.truth: dict[int, float] = {}
        self.rows: list[Row] = []
        self.latest: dict[str, Row] = {}
        self._pairs = {family: EstimatePairs() for family in families}
        self._t0 = None
        self._last_truth_ns = None
        self._last_truth_wall_s = math.inf
        self._next_print = PRINT_EVERY_S
        self._pending: list[int] = []  # row stamps waiting for every estimator to reach them
        self.create_subscription(EngagementTruth, topics.TRUTH, self._on_truth, qos.profile("truth"))
        for family in families:
            for cls, topic in ((TtiEstimate, topics.estimate(family)), (TtiConfidence, topics.confidence(family))):
                self.create_subscription(cls, topic, lambda m, f=family: self._on_half(f, m), qos.profile("estimates"))
        widths = "".join(f"{LABELS[f]:>22}" for f in families)
        print(f"{'t [s]':>7}{'true TTI':>10}{widths}   (TTI [90 % interval] in s)", flush=True)

    def _on_truth(self, msg: EngagementTruth) -> None:
        stamp = stamp_to_ns(msg.header.stamp)
        self.truth[stamp] = msg.tti_s
        if self._t0 is None:
            self._t0 = stamp
        self._last_truth_ns = max(stamp, self._last_truth_ns or stamp)
        self._last_truth_wall_s = time.monotonic()

    @property
    def finished(self) -> bool:
        """Every estimator's latest estimate is within CAUGHT_UP_S of the latest truth, or the
        truth stopped GIVE_UP_S ago."""
        if self._last_truth_ns is None:
            return False
        behind = self._last_truth_ns * 1e-9 - CAUGHT_UP_S
        return (all(f in self.latest and self.latest[f].stamp_s >= behind for f in self.families)
                or time.monotonic() - self._last_truth_wall_s > GIVE_UP_S)

    def _on_half(self, family: str, msg: TtiEstimate | TtiConfidence) -> None:
        """An estimate or its confidence, whichever arrives first (tti_ros.pairing): a row once both are in."""
        stamp = stamp_to_ns(msg.header.stamp)
        pair = self._pairs[family].add(stamp, msg)
        if pair is None:
            return
        est, msg = pair
        row = Row(stamp * 1e-9, family, est.method, est.valid, est.status, est.tti_s, msg.interval_lower_s,
                  msg.interval_upper_s, msg.interval_level, math.nan)  # the truth: completed_rows
        self.rows.append(row)
        self.latest[family] = row
        elapsed_s = (stamp - self._t0) * 1e-9 if self._t0 is not None else -1.0
        if elapsed_s >= self._next_print and stamp in self.truth:
            self._next_print = (math.floor(elapsed_s / PRINT_EVERY_S + 1e-9) + 1) * PRINT_EVERY_S
            self._pending.append(stamp)
        self.print_rows()

    def print_rows(self, everything: bool = False) -> None:
        """Print the waiting rows that every estimator has reached (everything: all of them)."""
        while self._pending and (everything or all(
                f in self.latest and self.latest[f].stamp_s * 1e9 >= self._pending[0] - 1 for f in self.families)):
            self._print_row(self._pending.pop(0))

    def _latest_up_to(self, family: str, at_s: float) -> Row | None:
        return max((r for r in self.rows if r.family == family and r.stamp_s <= at_s + 1e-9),
                   key=lambda r: r.stamp_s, default=None)

    def completed_rows(self) -> list[Row]:
        """The rows, each with the truth at its stamp: an estimate can be taken before the truth of
        its own frame (the executor serves the two subscriptions in either order), so the truth
        is looked up again once the run is over."""
        for row in self.rows:
            row.true_tti_s = self.truth.get(round(row.stamp_s * 1e9), math.nan)
        return self.rows

    def _print_row(self, stamp: int) -> None:
        at_s = stamp * 1e-9
        cells = "".join(f"{format_estimate(self._latest_up_to(f, at_s), at_s):>22}" for f in self.families)
        print(f"{(stamp - self._t0) * 1e-9:7.1f}{self.truth[stamp]:10.2f}{cells}", flush=True)


def format_estimate(row: Row | None, at_s: float) -> str:
    """'tti [lower, upper]' of an estimate carried from its stamp to at_s (or '>= lower' when the
    interval is one-sided)."""
    if row is None:
        return "-"
    if not row.valid:
        return f"(status {row.status})"
    shift = at_s - row.stamp_s
    if math.isinf(row.upper_s):  # a one-sided interval: the data bound TTI from below only
        return f">= {row.lower_s - shift:.1f}"
    interval = f" [{row.lower_s - shift:.1f}, {row.upper_s - shift:.1f}]" if math.isfinite(row.lower_s) else ""
    return f"{row.tti_s - shift:.2f}{interval}"


def summarize(rows: list[Row], families: list[str]) -> list[str]:
    """Per estimator: availability, rms error against the truth (of the estimates with a two-sided
    interval: a one-sided one only bounds TTI from below), interval coverage."""
    lines = []
    for family in families:
        mine = [r for r in rows if r.family == family and math.isfinite(r.true_tti_s)]
        valid = [r for r in mine if r.valid]
        if not mine:
            lines.append(f"{LABELS[family]:>12}: no estimates")
            continue
        two_sided = [r for r in valid if not math.isinf(r.upper_s)]
        rms = math.sqrt(sum((r.tti_s - r.true_tti_s) ** 2 for r in two_sided) / len(two_sided)) if two_sided else math.nan
        with_interval = [r for r in valid if math.isfinite(r.lower_s)]
        covered = sum(r.lower_s <= r.true_tti_s <= r.upper_s for r in with_interval)
        coverage = (f"{covered / len(with_interval):.0%} of {len(with_interval)} intervals cover the truth"
                    if with_interval else "no intervals")
        one_sided = len(valid) - len(two_sided)
        lines.append(f"{LABELS[family]:>12}: {len(valid)}/{len(mine)} valid ({one_sided} one-sided), rms error of "
                     f"the rest {rms:.2f} s, {coverage}")
    return lines


def write_csv(rows: list[Row], path: str) -> None:
    with open(path, "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(Row.__dataclass_fields__)
        for r in rows:
            writer.writerow([getattr(r, k) for k in Row.__dataclass_fields__])


def runs(t: list[float], gap_s: float) -> list[tuple[int, int]]:
    """[start, end) index ranges of t (increasing) whose neighbours are at most gap_s apart."""
    breaks = [k for k in range(1, len(t)) if t[k] - t[k - 1] > gap_s]
    return list(zip([0] + breaks, breaks + [len(t)]))


def plot(rows: list[Row], families: list[str], path: str, title: str) -> None:
    """One panel per estimator: its estimates (points) and intervals (band) against the true TTI."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t0 = min(r.stamp_s for r in rows)
    truth = sorted({(r.stamp_s - t0, r.true_tti_s) for r in rows if math.isfinite(r.true_tti_s)})
    top = max(v for _, v in truth) * 1.5
    cols = min(3, len(families))
    fig, axes = plt.subplots((len(families) + cols - 1) // cols, cols, figsize=(4 * cols, 3.2 * ((len(families) + cols - 1) // cols)),
                             dpi=80, sharex=True, sharey=True, squeeze=False)
    for ax, family in zip(axes.flat, families):
        ax.plot([t for t, _ in truth], [v for _, v in truth], "k-", lw=1.5, label="true TTI")
        mine = [r for r in rows if r.family == family and r.valid]
        if mine:
            t = [r.stamp_s - t0 for r in mine]
            lower = [r.lower_s if math.isfinite(r.lower_s) else r.tti_s for r in mine]
            upper = [min(r.upper_s, top) if math.isfinite(r.lower_s) else r.tti_s for r in mine]
            for k, (a, b) in enumerate(runs(t, BAND_GAP_S)):  # no band across a gap with no valid estimate
                label = "90 % interval" if k == 0 else None
                if b - a > 1:
                    ax.fill_between(t[a:b], lower[a:b], upper[a:b], color="C0", alpha=0.25, lw=0, label=label)
                else:
                    ax.vlines(t[a], lower[a], upper[a], color="C0", alpha=0.4, lw=2, label=label)
            ax.plot(t, [min(r.tti_s, top) for r in mine], ".", color="C3", ms=3, label="estimate")
        ax.set_title(f"{LABELS[family]} ({len(mine)} valid)", fontsize=9)
        ax.grid(alpha=0.3)
        ax.set_ylim(0, top)
    for ax in axes.flat[len(families):]:
        ax.axis("off")
    axes.flat[0].legend(fontsize=7, loc="upper right")
    fig.supxlabel("engagement time [s]", fontsize=9)
    fig.supylabel("time to intercept [s]", fontsize=9)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def main(args=None) -> int:
    parser = argument_parser("demo", __doc__.splitlines()[0], ",".join(REAL_TIME_ESTIMATORS), processes=False)
    parser.add_argument("--out", default="", help="output directory (default bags/demo/<date-time>)")
    parser.add_argument("--monitor", action="store_true",
                        help="only the monitor: the nodes run elsewhere (tti_bringup/launch/demo.launch.py)")
    opts = parser.parse_args(remove_ros_args(sys.argv)[1:] if args is None else args)
    namespace = checked_namespace("demo", opts.namespace)
    scenario = resolve_scenario(opts.scenario, parse_overrides(opts.set))
    families = selected_estimators(opts.estimators)  # each publishes on tti/<name>/...
    out = opts.out or os.path.join("bags", "demo", time.strftime("%Y%m%d-%H%M%S"))
    bag = os.path.join(out, "bag")
    if not opts.monitor:  # with --monitor a launch file's recorder may have made it already
        check_new_directory("--out (its bag/)", bag, "demo")
    os.makedirs(out, exist_ok=True)
    monitors: list[Monitor] = []
    monitor_kwargs = {"namespace": namespace} if namespace != "/" else {}
    make_monitor = lambda: monitors.append(Monitor(families, **monitor_kwargs)) or monitors[-1]  # noqa: E731
    print(f"demo: {scenario.intensity_mw_sr:g} mW/sr closing at {scenario.velocity_mps:g} m/s from "
          f"{scenario.start_range_m_effective:g} m, {scenario.atmosphere_label}, "
          f"{'as fast as possible' if opts.fast else 'real time'}", flush=True)
    if opts.monitor:  # the nodes are someone else's: the ROS arguments (a launch file's) name and place the monitor
        code = run(make_monitor)
    else:
        code = run_composed(node_specs(scenario, opts.fast, bag, families, processes=False, namespace=namespace),
                            extra_nodes=[make_monitor], namespace=namespace)
    if monitors:
        monitors[0].print_rows(everything=True)
    rows = monitors[0].completed_rows() if monitors else []
    if not rows:
        print("demo: no estimates arrived", file=sys.stderr)
        return code or 1
    write_csv(rows, os.path.join(out, "estimates.csv"))
    plot(rows, families, os.path.join(out, "estimates.png"),
         f"{scenario.intensity_mw_sr:g} mW/sr, {scenario.velocity_mps:g} m/s, {scenario.atmosphere_label}")
    print("\n".join(["", "over the run:"] + summarize(rows, families)))
    print(f"\nwritten: {bag}/ (rosbag2 MCAP), {out}/estimates.csv, {out}/estimates.png")
    return code


if __name__ == "__main__":
    raise SystemExit(main())
