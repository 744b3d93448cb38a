"""The intercept-time tracker on synthetic window estimates with the overlap of sliding windows."""
import math

import numpy as np
import pytest
from scipy import stats

from tti_core.estimate import Estimate, Status, invalid
from tti_core.tracking import METHOD, TtiTracker

BIN_NS = 100_000_000  # 10 Hz windows
WINDOW_BINS = 20
INTERCEPT_S = 12.0


def window(tti_s: float, sd_s: float, status=Status.OK) -> Estimate:
    return Estimate(method="test", status=status, tti_s=tti_s, standard_error_s=sd_s)


def sliding_errors(rng, n_windows: int, sd_s) -> np.ndarray:
    """Errors of sliding 20-bin windows, each the scaled mean of its bins' independent noise: windows
    j apart correlate as (20 - j) / 20, disjoint ones are independent, each has sd sd_s."""
    bins = rng.standard_normal(n_windows + WINDOW_BINS - 1)
    return np.asarray(sd_s) * np.convolve(bins, np.ones(WINDOW_BINS), "valid") / math.sqrt(WINDOW_BINS)


def run(tracker, errors, sd, first_bin=WINDOW_BINS):
    """Feed windows ending at bins first_bin, first_bin + 1, ...; outputs per window."""
    out = []
    for k, (e, s) in enumerate(zip(errors, np.broadcast_to(sd, errors.shape))):
        t = (first_bin + k) * BIN_NS
        out.append(tracker.update(t, window(INTERCEPT_S - t * 1e-9 + e, s)))
    return out


def test_overlapping_windows_do_not_make_the_track_overconfident():
    """300 seeded tracks of 60 correlated windows: the mean normalized error squared at the last,
    the 30th and the 45th window lies in the 99.9 % chi-square band of 1; the track's sd after 60
    windows is that of three disjoint windows."""
    rng = np.random.default_rng(7)
    runs, n = 300, 60
    nees = np.zeros((runs, n))
    for r in range(runs):
        out = run(TtiTracker(), sliding_errors(rng, n, 0.5), 0.5)
        t = (WINDOW_BINS + np.arange(n)) * 0.1
        nees[r] = [((o.tti_s - (INTERCEPT_S - tt)) / o.standard_error_s) ** 2 for o, tt in zip(out, t)]
    band = stats.chi2.ppf([0.0005, 0.9995], runs) / runs
    for k in (29, 44, 59):
        assert band[0] <= nees[:, k].mean() <= band[1]
    assert out[-1].standard_error_s == pytest.approx(0.5 / math.sqrt(3))
    assert out[-1].method == METHOD and out[-1].valid


def test_the_track_sd_shrinks_with_disjoint_windows_and_extrapolates_in_time():
    tracker = TtiTracker()
    out = run(tracker, np.zeros(41), 0.4)
    assert [o.standard_error_s for o in out[::20]] == pytest.approx([0.4, 0.4 / math.sqrt(2), 0.4 / math.sqrt(3)])
    last = 60 * BIN_NS
    later = tracker.estimate_at(last + 500_000_000)
    assert later.tti_s == pytest.approx(out[-1].tti_s - 0.5)
    assert tracker.estimate_at(last + 2_000_000_000).status is Status.INSUFFICIENT_DATA  # coasted too long


def test_a_single_outlier_is_gated_and_three_in_a_row_reset_the_track():
    tracker = TtiTracker()
    base = run(tracker, np.zeros(30), 0.2)[-1]
    t = 50 * BIN_NS
    gated = tracker.update(t, window(INTERCEPT_S - 5.0 + 5.0, 0.2))  # intercept 5 s later: 25 sd out
    assert gated.tti_s == pytest.approx(base.tti_s - 0.1) and tracker.resets == 0
    tracker.update(t + BIN_NS, window(INTERCEPT_S - 5.1 + 5.0, 0.2))
    restarted = tracker.update(t + 2 * BIN_NS, window(INTERCEPT_S - 5.2 + 5.0, 0.2))
    assert tracker.resets == 1 and "gate" in tracker.last_reset_reason
    assert restarted.status is Status.TRACK_RESET and restarted.tti_s == pytest.approx(INTERCEPT_S - 5.2 + 5.0)
    follow = tracker.update(t + 3 * BIN_NS, window(INTERCEPT_S - 5.3 + 5.0, 0.2))
    assert follow.status is Status.OK


def test_an_aoa_jump_or_backwards_stamps_restart_the_track():
    tracker = TtiTracker()
    tracker.update(BIN_NS, window(10.0, 0.3), 0.1, 0.0)
    tracker.update(2 * BIN_NS, window(9.9, 0.3), 0.1 + math.radians(1.0), 0.0)
    assert tracker.resets == 0
    out = tracker.update(3 * BIN_NS, window(9.8, 0.3), 0.1 + math.radians(20.0), 0.0)
    assert tracker.resets == 1 and "angle of arrival" in tracker.last_reset_reason
    assert out.status is Status.TRACK_RESET
    tracker.update(2 * BIN_NS, window(9.9, 0.3))
    assert tracker.resets == 2 and "backwards" in tracker.last_reset_reason


def test_a_lost_source_drops_the_track_and_unusable_estimates_are_not_fused():
    tracker = TtiTracker(lost_after_s=0.5)
    tracker.update(BIN_NS, window(10.0, 0.3))
    nothing = invalid("test", Status.NO_SIGNAL, "no counts")
    for k in range(2, 5):
        out = tracker.update(k * BIN_NS, nothing)
        assert out.valid and out.tti_s == pytest.approx(10.0 - (k - 1) * 0.1)  # coasting
    for k in range(5, 9):
        out = tracker.update(k * BIN_NS, nothing)
    assert out.status is Status.INSUFFICIENT_DATA and tracker.resets == 1 and "lost" in tracker.last_reset_reason
    fault = tracker.update(9 * BIN_NS, window(9.2, 0.3, Status.STREAM_FAULT))  # a one-stream value is used
    assert fault.status is Status.TRACK_RESET and fault.tti_s == pytest.approx(9.2)
    tracker.update(10 * BIN_NS, window(math.nan, 0.3))
    tracker.update(11 * BIN_NS, window(9.0, math.inf))
    assert tracker.estimate_at(11 * BIN_NS).iterations == 1


@pytest.mark.parametrize("kwargs, words", [({"window_s": 0.0}, "window_s"), ({"gate_sigma": -1.0}, "gate_sigma"),
                                           ({"aoa_jump_deg": 0.0}, "aoa_jump_deg"),
                                           ({"process_noise_s2_per_s": -1.0}, "process_noise")])
def test_bad_settings_are_refused(kwargs, words):
    with pytest.raises(ValueError, match=words):
        TtiTracker(**kwargs)


def test_process_noise_inflates_a_coasting_track():
    tracker = TtiTracker(process_noise_s2_per_s=0.01)
    tracker.update(BIN_NS, window(10.0, 0.3))
    assert tracker.estimate_at(BIN_NS + 500_000_000).standard_error_s == pytest.approx(math.sqrt(0.09 + 0.005))
