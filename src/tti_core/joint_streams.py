"""Pairs the ring stream and the window stream of a node into joint windows, message by message.

The aoa_rings node publishes /uv/rings (10 Hz bins of 10 frames) and /uv/window (one 10 deg
window sum per 100 Hz frame) from the same frames. A joint window is the last n_bins ring bins
and the window sums of exactly their frames. This class checks that the two streams describe the
same frames before they are estimated together, and says why when they do not:

- the window stream lacks some of the bins' frames (it stalled, or lags): rings alone;
- a frame's stamp disagrees with the bin that contains it (beyond stamp_tolerance_s): rings alone
  (which stream is wrong cannot be told; the rings carry the atmosphere information);
- the ring stream stalled (no bin for stall_s while frames arrive): window alone, one input per
  completed bin's worth of frames.
Continuity of the ring stream (gaps, repeats, stamps going backwards) is streams.SlidingWindow's:
a break starts the window afresh.
"""
from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass

import numpy as np

from .streams import SlidingWindow
from .validation import check_int, check_positive


@dataclass(frozen=True)
class JointInput:
    """What estimate_joint takes (rings or window may be None), the window's end stamp, and the
    reason a stream is left out ('' when both are used)."""

    rings: np.ndarray | None
    window: np.ndarray | None
    stamp_ns: int
    fault: str


class JointWindows:
    """Feed add_frame() and add_bin() as messages arrive; each returns a JointInput when one is due."""

    def __init__(self, n_bins: int = 20, frames_per_bin: int = 10, frame_period_s: float = 0.01,
                 stall_s: float = 0.5, stamp_tolerance_s: float = 0.002):
        self.n_bins = check_int("n_bins", n_bins, 1, 10_000)
        self.frames_per_bin = check_int("frames_per_bin", frames_per_bin, 1, 1000)
        self.frame_ns = int(round(check_positive("frame_period_s", frame_period_s, "s", high=10.0) * 1e9))
        self.stall_ns = int(round(check_positive("stall_s", stall_s, "s", high=600.0) * 1e9))
        self.tolerance_ns = int(round(check_positive("stamp_tolerance_s", stamp_tolerance_s, "s", high=1.0) * 1e9))
        self.bins = SlidingWindow(self.n_bins)
        self._frames: OrderedDict[int, tuple[int, float]] = OrderedDict()  # frame index -> (stamp, window sum)
        self._last_bin_stamp_ns: int | None = None

    @property
    def n_frames(self) -> int:
        return self.n_bins * self.frames_per_bin

    def add_frame(self, frame_index: int, stamp_ns: int, window_sum: float) -> JointInput | None:
        """Store one frame's window sum; while the ring stream is stalled, a window-alone input per bin."""
        self._frames[int(frame_index)] = (int(stamp_ns), float(window_sum))
        while len(self._frames) > 2 * self.n_frames:
            self._frames.popitem(last=False)
        stalled = self._last_bin_stamp_ns is not None and stamp_ns - self._last_bin_stamp_ns > self.stall_ns
        if not (stalled and (frame_index + 1) % self.frames_per_bin == 0):
            return None
        indices = range(frame_index - self.n_frames + 1, frame_index + 1)
        if not all(i in self._frames for i in indices):
            return None
        window = np.array([self._frames[i][1] for i in indices])
        return JointInput(None, window, int(stamp_ns), f"ring stream stalled (no bin for "
                          f"{(stamp_ns - self._last_bin_stamp_ns) * 1e-9:.2f} s): window alone")

    def add_bin(self, first_frame_index: int, last_frame_index: int, stamp_ns: int, sums) -> JointInput | None:
        """Store one ring bin (sums of its frames); when n_bins continuous bins are held, the joint input."""
        self._last_bin_stamp_ns = int(stamp_ns)
        duration_ns = (last_frame_index - first_frame_index + 1) * self.frame_ns
        self.bins.push(int(first_frame_index), int(last_frame_index), int(stamp_ns), duration_ns,
                                 np.asarray(sums, dtype=float))
        if not self.bins.full:
            return None
        rings = self.bins.values()
        first = int(last_frame_index) - self.n_frames + 1
        indices = range(first, int(last_frame_index) + 1)
        missing = [i for i in indices if i not in self._frames]
        if missing:
            return JointInput(rings, None, int(stamp_ns), f"window stream lacks {len(missing)} of the window's "
                              f"{self.n_frames} frames (stalled or late): rings alone")
        # each bin's last frame carries the bin's own stamp (both are the end of that frame's integration)
        ends = int(last_frame_index) - self.frames_per_bin * np.arange(self.n_bins - 1, -1, -1)
        worst = int(np.max(np.abs(np.array([self._frames[int(i)][0] for i in ends]) - self.bins.stamps_ns())))
        if worst > self.tolerance_ns:
            return JointInput(rings, None, int(stamp_ns), f"window and ring stamps disagree by {worst * 1e-9:.4f} s "
                              "(same frame indices): rings alone")
        return JointInput(rings, np.array([self._frames[i][1] for i in indices]), int(stamp_ns), "")
