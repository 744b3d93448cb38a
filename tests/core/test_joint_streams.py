"""Pairing the ring and window streams message by message, and the faults it reports."""
import numpy as np
import pytest

from tti_core.joint_streams import JointWindows

FRAME_NS = 10_000_000


def feed(pairing, frames, *, skip_frames=(), frame_offset_ns=0, bins=True):
    """Frames 0..frames-1 (window sum 1 each), a bin (sums 1, 2, 3) after every 10th; the inputs returned."""
    out = []
    for f in range(frames):
        stamp = (f + 1) * FRAME_NS
        if f not in skip_frames:
            got = pairing.add_frame(f, stamp + frame_offset_ns, 1.0)
            out += [got] if got else []
        if bins and f % 10 == 9:
            got = pairing.add_bin(f - 9, f, stamp, [1, 2, 3])
            out += [got] if got else []
    return out


def test_aligned_streams_give_joint_inputs_from_the_twentieth_bin():
    out = feed(JointWindows(), 250)
    assert len(out) == 6 and all(i.fault == "" for i in out)
    assert out[0].rings.shape == (20, 3) and out[0].window.shape == (200,) and out[0].stamp_ns == 200 * FRAME_NS


def test_missing_frames_leave_the_rings_alone():
    out = feed(JointWindows(), 210, skip_frames={205})
    assert out[-1].window is None and "lacks 1 of" in out[-1].fault and out[-1].rings.shape == (20, 3)


def test_disagreeing_stamps_leave_the_rings_alone():
    out = feed(JointWindows(), 200, frame_offset_ns=5_000_000)
    assert out[-1].window is None and "disagree" in out[-1].fault


def test_a_stalled_ring_stream_gives_window_alone_inputs_per_bin():
    pairing = JointWindows(stall_s=0.5)
    feed(pairing, 200)
    out = []
    for f in range(200, 300):  # frames go on, bins stop
        got = pairing.add_frame(f, (f + 1) * FRAME_NS, 1.0)
        out += [got] if got else []
    assert out and all(i.rings is None and "ring stream stalled" in i.fault for i in out)
    assert np.all(out[-1].window == 1.0) and out[-1].stamp_ns == 300 * FRAME_NS


def test_bad_settings_are_refused():
    with pytest.raises(ValueError, match="stall_s"):
        JointWindows(stall_s=0.0)


def test_a_node_fed_message_by_message_estimates_what_the_window_arrays_give():
    from tti_core.atmosphere import preset
    from tti_core.evaluation.sampling import draw_fast
    from tti_core.evaluation.signals import signal_model, stream_means
    from tti_core.joint import estimate_joint

    draws = draw_fast(stream_means(signal_model(preset(5)), 50.0, 500.0, 1500.0), 1, seed=4)
    rings, window = draws.rings[0], draws.window[0]
    pairing, got = JointWindows(), None
    for f in range(200):
        pairing.add_frame(1000 + f, (1000 + f + 1) * FRAME_NS, window[f])
        if f % 10 == 9:
            got = pairing.add_bin(1000 + f - 9, 1000 + f, (1000 + f + 1) * FRAME_NS, rings[f // 10])
    assert got is not None and got.fault == ""
    assert estimate_joint(got.rings, got.window).tti_s == estimate_joint(rings, window).tti_s
