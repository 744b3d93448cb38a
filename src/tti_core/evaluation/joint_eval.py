"""Campaign hooks of the joint estimator and the tracker (issue 9 item 4).

- `estimate_joint_draws(draws, n)`: the evaluation registry's adapter for "joint" (stream "both"),
  with the model of the case's AOA (Draws.azimuth_deg, elevation_deg), as a node builds the
  model of its own AOA (the parameter matcher's canonical set is the boresight one).
- `estimate_joint_continuous_draws(draws, n)`: the same for "joint-cont-exact"
  (estimators/joint/continuous_exact.py), on JOINT_CONTINUOUS_REPS repetitions a case (it costs about 240 times joint's time).
- Engagement-level runs for the tracker: one simulated engagement's streams, drawn once (the
  frames of successive windows are shared, as in flight), cut into sliding windows at the ring
  rate, estimated window by window and fed to a TtiTracker. `Engagement` allows a velocity
  change (a manoeuvre or burnout) at a bin boundary.
"""
from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from tti_core.estimate import Estimate
from tti_core.estimators.joint.continuous_exact import continuous_model, estimate_joint_continuous
from tti_core.estimators.joint.model import default_model
from tti_core.estimators.joint.poisson import estimate_joint
from tti_core.tracking import TtiTracker

from .sampling import Draws, draw_fast
from .signals import FRAME_PERIOD_S, FRAMES_PER_BIN, N_BINS, StreamMeans, signal_model, stream_means

BIN_S = FRAME_PERIOD_S * FRAMES_PER_BIN


def estimate_joint_draws(draws: Draws, n: int) -> list[Estimate]:
    """The joint estimate of each of the first n repetitions of a case's draws (the model of their AOA)."""
    model = default_model(draws.azimuth_deg, draws.elevation_deg)
    return [estimate_joint(draws.rings[k], draws.window[k], model) for k in range(n)]


#: Repetitions a case for joint/continuous_exact in campaigns (about 1 s a window).
JOINT_CONTINUOUS_REPS = 10


def estimate_joint_continuous_draws(draws: Draws, n: int) -> list[Estimate]:
    """The joint/continuous_exact estimate of each of the first n repetitions (the model of the draws' AOA)."""
    model = continuous_model(draws.azimuth_deg, draws.elevation_deg)
    return [estimate_joint_continuous(draws.rings[k], draws.window[k], model) for k in range(n)]


@dataclass(frozen=True)
class Engagement:
    """A simulated engagement: atmosphere, AOA (deg), intensity, and velocity segments
    ((velocity m/s, bins), ...) in time order, ending at range_end_m at the last frame's end."""

    atmosphere: object
    intensity_mw_sr: float
    segments: tuple[tuple[float, int], ...]
    range_end_m: float
    azimuth_deg: float = 0.0
    elevation_deg: float = 0.0

    def means(self) -> tuple[StreamMeans, np.ndarray]:
        """Both streams' means over the whole engagement, and the true TTI (range / current
        velocity) at the end of every bin."""
        model = signal_model(self.atmosphere, self.azimuth_deg, self.elevation_deg)
        rings, window, tti = [], [], []
        range_m = self.range_end_m
        for velocity, bins in reversed(self.segments):
            m = stream_means(model, self.intensity_mw_sr, velocity, range_m, n_frames=bins * FRAMES_PER_BIN)
            rings.insert(0, m.rings)
            window.insert(0, m.window)
            ends = range_m + velocity * BIN_S * np.arange(bins - 1, -1, -1)
            tti.insert(0, ends / velocity)
            range_m += velocity * BIN_S * bins
        return StreamMeans(np.concatenate(rings), np.concatenate(window)), np.concatenate(tti)


def sliding_windows(draws: Draws, rep: int, n_bins: int = N_BINS):
    """(last bin index, rings (n_bins, 3), window frames) of every full window of one repetition."""
    for end in range(n_bins, draws.rings.shape[1] + 1):
        yield end - 1, draws.rings[rep, end - n_bins:end], draws.window[rep, (end - n_bins) * FRAMES_PER_BIN:
                                                                         end * FRAMES_PER_BIN]


@dataclass(frozen=True)
class TrackRun:
    """Per window of one engagement: elapsed time at its end (s), true TTI, the window estimate and
    the tracker's output."""

    elapsed_s: np.ndarray
    tti_s: np.ndarray
    windows: list[Estimate]
    track: list[Estimate]
    resets: int


def track_engagement(engagement: Engagement, reps: int, seed: int,
                     window_estimator: Callable = estimate_joint,
                     tracker_factory: Callable[[], TtiTracker] = TtiTracker) -> list[TrackRun]:
    """reps independent draws of one engagement, each estimated window by window and tracked."""
    means, truth = engagement.means()
    draws = draw_fast(means, reps, seed)
    runs = []
    for rep in range(reps):
        tracker = tracker_factory()
        elapsed, tti, windows, track = [], [], [], []
        for last, rings, window in sliding_windows(draws, rep):
            stamp_ns = int(round((last + 1) * BIN_S * 1e9))
            est = window_estimator(rings, window)
            windows.append(est)
            track.append(tracker.update(stamp_ns, est))
            elapsed.append((last + 1) * BIN_S)
            tti.append(truth[last])
        runs.append(TrackRun(np.array(elapsed), np.array(tti), windows, track, tracker.resets))
    return runs


def rms_by_time(runs: Sequence[TrackRun], which: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(elapsed s, rms error s, mean normalized error squared) over runs, per window, of the
    'track' or the 'windows' estimates (invalid ones count as missing)."""
    elapsed = runs[0].elapsed_s
    err = np.full((len(runs), elapsed.size), np.nan)
    nees = np.full_like(err, np.nan)
    for r, run in enumerate(runs):
        for k, est in enumerate(getattr(run, which)):
            if np.isfinite(est.tti_s) and np.isfinite(est.standard_error_s):
                err[r, k] = est.tti_s - run.tti_s[k]
                nees[r, k] = (err[r, k] / est.standard_error_s) ** 2
    return elapsed, np.sqrt(np.nanmean(err**2, axis=0)), np.nanmean(nees, axis=0)
