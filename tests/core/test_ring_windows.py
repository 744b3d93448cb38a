"""RingWindows: each window paired with the ring bins of its instant, whichever stream comes first."""
import numpy as np

from tti_core.streams.ring_windows import RingWindows


def add_bins(pairs: RingWindows, bins, offset: int = 0):
    """Ring bins b of 10 frames (sums b, 2b, 3b) for b in bins; the windows they release."""
    out = []
    for b in bins:
        first = offset + 10 * b
        out += pairs.add_bin(first, first + 9, (first + 10) * 10**7, 10**8, [b, 2 * b, 3 * b])
    return out


def test_a_window_is_paired_with_the_bins_ending_with_its_last_frame_in_either_order():
    pairs = RingWindows(n_bins=3, lag_frames=50)
    assert add_bins(pairs, range(3)) == []  # rings first: held
    (done,) = pairs.add_window(29, "w29")
    assert done.window == "w29" and np.array_equal(done.rings[:, 0], [0, 1, 2]) and done.reason == ""
    assert pairs.add_window(39, "w39") == []  # window first: it waits
    (done,) = add_bins(pairs, [3])
    assert done.window == "w39" and np.array_equal(done.rings[:, 0], [1, 2, 3])


def test_bins_lost_or_late_give_none_saying_why_in_order():
    pairs = RingWindows(n_bins=3, lag_frames=20)
    add_bins(pairs, range(3))
    assert pairs.add_window(39, "w39") == []
    assert pairs.add_window(49, "w49") == []
    released = add_bins(pairs, [5])  # bin 3 and 4 lost: the ring stream is past both, without 3 continuous bins
    assert [p.window for p in released] == ["w39", "w49"] and all(p.rings is None for p in released)
    assert "no 3 continuous ring bins end with frame 39" in released[0].reason
    assert pairs.add_window(69, "w69") == [] and pairs.window_stream_at(88) == []
    (late,) = pairs.window_stream_at(89)  # the ring stream stalled at frame 59: given up lag_frames later
    assert late.window == "w69" and late.rings is None and "10 frames behind" in late.reason


def test_a_window_stream_going_back_releases_the_waiting_windows():
    pairs = RingWindows(n_bins=2, lag_frames=50)
    assert pairs.add_window(19, "old") == []
    released = pairs.add_window(9, "new")
    assert [(p.window, p.rings) for p in released] == [("old", None)] and "went back" in released[0].reason
