"""Stream bookkeeping the nodes share: aligned frame bins and sliding estimator windows.

Both work on frame indices and header stamps only (docs/design.md 3: never the wall clock), so a
replay at any rate, or a node restarted mid-stream, produces the same bins and windows.
"""
from __future__ import annotations

from collections import deque
from dataclasses import dataclass
from enum import Enum

import numpy as np

from tti_core.validation import check_int, check_range


@dataclass(frozen=True)
class FrameBin:
    """Sums of n consecutive frames: counts per ring, pixels per ring, last frame's AOA and stamp."""

    first_frame_index: int
    last_frame_index: int
    stamp_ns: int
    frames: int
    sums: np.ndarray
    pixels: np.ndarray
    saturated: bool
    azimuth_rad: float
    elevation_rad: float


class FrameBinner:
    """Sum per-frame ring sums into bins of `frames_per_bin` frames (thesis 3.1.3: a 10 Hz frame
    is the sum of ten 100 Hz frames).

    Bins are aligned on frame_index % frames_per_bin == 0, so every run of the same frames gives
    the same bins whenever the node started. A bin missing a frame (a gap, a stamp going
    backwards) is dropped, not published short: `dropped` counts them.
    """

    def __init__(self, frames_per_bin: int):
        self.frames_per_bin = check_int("frames_per_bin", frames_per_bin, 1, 1000)
        self._reset()
        self.dropped = 0

    def _reset(self) -> None:
        self._first = None
        self._last = None
        self._sums = None
        self._pixels = None
        self._saturated = False

    def add(self, frame_index: int, stamp_ns: int, sums, pixels, saturated: bool,
            azimuth_rad: float, elevation_rad: float) -> FrameBin | None:
        """Add one frame's ring sums; return the bin it completes, if any."""
        n = self.frames_per_bin
        continuous = self._last is not None and frame_index == self._last + 1
        if self._first is not None and not continuous:
            self.dropped += 1
            self._reset()
        if self._first is None:
            if frame_index % n != 0:
                return None  # wait for the next aligned bin start
            self._first = frame_index
            self._sums = np.zeros(len(sums), dtype=np.int64)
            self._pixels = np.asarray(pixels, dtype=np.int64)
        self._sums += np.asarray(sums, dtype=np.int64)
        self._saturated |= bool(saturated)
        self._last = frame_index
        if frame_index - self._first + 1 < n:
            return None
        done = FrameBin(self._first, frame_index, int(stamp_ns), n, self._sums.copy(), self._pixels.copy(),
                        self._saturated, float(azimuth_rad), float(elevation_rad))
        self._reset()
        return done


class Push(Enum):
    """What a new item did to a SlidingWindow."""

    APPENDED = "appended"
    RESET_GAP = "frames missing before it"
    RESET_BACKWARDS = "its stamp goes backwards (a replay loop?)"
    RESET_DUPLICATE = "it repeats the previous frame"
    RESET_STAMP_JUMP = "its stamp disagrees with its frame count"


class SlidingWindow:
    """The last `length` items of a continuous stream (bins or frames), with their stamps.

    Continuous means: the item's first frame index follows the previous item's last, and its
    stamp advanced by its own duration (within `tolerance` of it). Anything else starts the
    window afresh with this item, and push() says why.
    """

    def __init__(self, length: int, tolerance: float = 0.25):
        self.length = check_int("length", length, 1, 100_000)
        self.tolerance = check_range("tolerance", tolerance, 0.0, 1.0)
        self._items: deque = deque(maxlen=self.length)
        self.resets = 0

    def push(self, first_index: int, last_index: int, stamp_ns: int, duration_ns: int, values) -> Push:
        """Append an item (values: an array, e.g. ring sums); reset first if it breaks continuity."""
        verdict = Push.APPENDED
        if self._items:
            prev_first, prev_last, prev_stamp, _, _ = self._items[-1]
            dt = stamp_ns - prev_stamp
            if stamp_ns < prev_stamp or first_index < prev_first:
                verdict = Push.RESET_BACKWARDS
            elif first_index == prev_first or dt == 0:
                verdict = Push.RESET_DUPLICATE
            elif first_index != prev_last + 1:
                verdict = Push.RESET_GAP
            elif abs(dt - duration_ns) > self.tolerance * duration_ns:
                verdict = Push.RESET_STAMP_JUMP
        if verdict is not Push.APPENDED:
            self._items.clear()
            self.resets += 1
        self._items.append((first_index, last_index, int(stamp_ns), int(duration_ns), np.asarray(values)))
        return verdict

    def clear(self) -> None:
        self._items.clear()

    @property
    def full(self) -> bool:
        return len(self._items) == self.length

    def __len__(self) -> int:
        return len(self._items)

    def values(self) -> np.ndarray:
        """Items' values stacked in time order: shape (len, ...)."""
        return np.stack([item[4] for item in self._items])

    def stamps_ns(self) -> np.ndarray:
        """End-of-integration stamps of the items, in time order [ns]."""
        return np.array([item[2] for item in self._items], dtype=np.int64)

    @property
    def start_stamp_ns(self) -> int:
        """Start of integration of the first item [ns]."""
        first = self._items[0]
        return first[2] - first[3]
