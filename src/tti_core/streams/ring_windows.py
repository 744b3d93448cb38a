"""The ring bins of a window stream's instants: for an estimate of the window frames that needs
the ring bins of the same frames (curve_fit/hybrid's seed, thesis 5.5).

A window of frames ending with frame L is paired with the window of n_bins continuous ring bins
ending with frame L, whichever stream arrives first. Windows wait, in order, until:
- that ring window is held: paired with it;
- the ring stream is past frame L without it (a lost or bad bin, a gap, bins that do not end at
  L): paired with None, saying why;
- the window stream is lag_frames past L and no ring bin has reached L (the ring stream stalled,
  or absent): paired with None, saying why. At the end of a stream the windows whose ring bins
  never came wait on (there is no end: frame indices only).
Ring windows are held while the ring stream is at most lag_frames past them (a window stream
that lags further finds none). Frame indices only, never arrival times, so a replay pairs the same.
"""
from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass
from typing import Any

import numpy as np

from tti_core.streams.bookkeeping import Push, SlidingWindow
from tti_core.validation import check_int


@dataclass(frozen=True)
class Paired:
    """A window (whatever the caller added) and the ring sums (n_bins, rings) of its instant, or None and why."""

    window: Any
    rings: np.ndarray | None
    reason: str = ""


class RingWindows:
    """Feed add_bin(), add_window() and window_stream_at() (every frame of the window stream, due
    or not); each returns the windows now paired, in the order added."""

    def __init__(self, n_bins: int = 20, lag_frames: int = 50):
        self.n_bins = check_int("n_bins", n_bins, 1, 10_000)
        self.lag_frames = check_int("lag_frames", lag_frames, 1, 100_000)
        self.bins = SlidingWindow(self.n_bins)
        self._held: OrderedDict[int, np.ndarray] = OrderedDict()  # last frame -> ring sums (n_bins, rings)
        self._waiting: OrderedDict[int, Any] = OrderedDict()  # last frame -> window
        self._last_bin_frame = -1
        self._last_window_frame = -1

    def add_bin(self, first_index: int, last_index: int, stamp_ns: int, duration_ns: int, sums) -> list[Paired]:
        """A ring bin (the sums of frames first..last); returns the windows now paired."""
        if self.bins.push(first_index, last_index, stamp_ns, duration_ns, np.asarray(sums)) is Push.RESET_BACKWARDS:
            self._held.clear()  # a replay loop: the frames held are not those to come
        self._last_bin_frame = last_index
        if self.bins.full:
            self._held[last_index] = self.bins.values()
        while self._held and next(iter(self._held)) < last_index - self.lag_frames:
            self._held.popitem(last=False)
        return self._release()

    def add_window(self, last_index: int, window) -> list[Paired]:
        """A window of frames ending with frame last_index; returns the windows now paired (it may be one)."""
        out = []
        if last_index <= self._last_window_frame:  # the window stream went back (a replay loop): none waits behind it
            out = [Paired(w, None, "the window stream went back before the ring bins came")
                   for w in self._waiting.values()]
            self._waiting.clear()
        self._waiting[last_index] = window
        self._last_window_frame = last_index
        return out + self._release()

    def window_stream_at(self, index: int) -> list[Paired]:
        """The window stream reached frame index; returns the windows now given up (lag_frames behind it)."""
        self._last_window_frame = max(self._last_window_frame, index)
        return self._release()

    def _release(self) -> list[Paired]:
        out = []
        for last in list(self._waiting):
            if last in self._held:
                out.append(Paired(self._waiting.pop(last), self._held[last]))
            elif self._last_bin_frame >= last:
                out.append(Paired(self._waiting.pop(last), None, f"no {self.n_bins} continuous ring bins end with "
                                                                 f"frame {last} (bins lost, bad or not aligned)"))
            elif self._last_window_frame - last >= self.lag_frames:
                behind = last - self._last_bin_frame if self._last_bin_frame >= 0 else None
                out.append(Paired(self._waiting.pop(last), None, "no ring bins" if behind is None else
                                  f"the ring stream is {behind} frames behind"))
            else:
                break
        return out
