"""Monte Carlo repetitions of a case's data: the fast path and the full (image) path.

Both give, per repetition, the ring stream z (20, 3) and the window stream (200,) of the SAME
200 frames, as the aoa_rings node publishes them. Repetition r of a case draws from generators
keyed by (case seed, stream, r) only, so it is the same whatever the number of repetitions, the
estimators run or the worker that runs it (docs/design.md 8: a rerun gives identical numbers).

Fast path (exact for a fixed AOA without saturation). The pixels of the rings and of the window
nest: ring 0 [0, 2.5) lies inside the window [0, 10), which lies inside rings 0 and 1. With
A = ring 0, B = window minus ring 0, C = ring 1 minus the window and D = ring 2, all disjoint sums
of independent Poisson pixels, we draw the window per frame, W_f ~ Poisson(w_f); ring 0 of a bin
given the bin's window total, A ~ Binomial(W, a / w) (the exact conditional law of a Poisson
split); and C, D ~ Poisson per bin. Then z = (A, W - A + C, D): the joint law of the two streams,
their overlap included, from 260 draws a repetition.

Full path: the imager renders each frame (6, N, N) with Poisson noise and saturation, and the
aoa_rings node's code (tti_core.streams.ring_stream.RingIntegrator: the AOA on the sum of the last 10
frames, rings and window summed around it) reduces it; ring sums are binned by 10 frames. The
integrator is warmed up on the frames just before the window, as in a running stream. A
repetition in which the source is not detected in some frame is `lost` (the estimator nodes
reset their windows on such sums and publish nothing), and one with a saturated counted pixel is
`saturated` (the nodes publish SATURATED); the runner records those estimates as the nodes would.
With known_aoa the rings are centred on the true AOA instead (the fast path's assumption), which
separates the effect of estimating the AOA from everything else.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from tti_core.physics.engagement import Engagement
from tti_core.streams.ring_stream import RingIntegrator

from .cases import Case
from .signals import FRAMES_PER_BIN, N_FRAMES, StreamMeans, frame_end_stamps_s, shared_imager, signal_model

#: Streams of a case's seed: fast-path window frames, ring-0 split, ring-1 outer part, ring 2;
#: the full path keys one generator per repetition.
FAST_WINDOW, FAST_SPLIT, FAST_RING1, FAST_RING2, FULL_IMAGES = range(5)
#: The aoa_rings node's default: the AOA on the sum of the last 10 frames (tti_core.streams.ring_stream).
AOA_FRAMES = 10
#: Frame index of a window's first frame: a multiple of the bin length, so bins align as in the node.
FIRST_FRAME_INDEX = 1000
#: Relative float tolerance of the nesting of the means (ring 0 <= window <= rings 0 + 1).
NESTING_TOLERANCE = 1e-9


@dataclass(frozen=True)
class Draws:
    """Repetitions of both streams: rings (reps, n_bins, 3) and window (reps, n_frames) counts,
    the window's frame end stamps t_s (last = 0), and per repetition (full path only) whether any
    counted pixel saturated, whether the source was lost in some frame, and the largest AOA error
    of its frames (rad; NaN on the fast path); and the case's AOA (deg), for estimators whose model
    depends on it (the joint ones build the model of that AOA, as a node does)."""

    rings: np.ndarray
    window: np.ndarray
    t_s: np.ndarray
    saturated: np.ndarray
    lost: np.ndarray
    aoa_error_rad: np.ndarray
    azimuth_deg: float = 0.0
    elevation_deg: float = 0.0

    @property
    def reps(self) -> int:
        return self.window.shape[0]


def _generator(seed: int, *key: int) -> np.random.Generator:
    return np.random.default_rng(np.random.SeedSequence(seed, spawn_key=key))


def split_means(means: StreamMeans) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(w per frame, a / w per bin, c per bin, d per bin) of the disjoint regions; checks the nesting."""
    a, ring1, d = (means.rings[..., k] for k in range(3))
    w_bin = means.window_bins
    c = ring1 - (w_bin - a)
    scale = NESTING_TOLERANCE * np.maximum(w_bin, 1.0)
    if np.any(a > w_bin + scale) or np.any(c < -scale):
        raise ValueError("ring and window means do not nest (ring 0 inside the window inside rings 0 and 1): "
                         "the fast path needs ring radii (2.5, 14, ...) around a 10 deg window or similar")
    share = np.clip(np.divide(a, w_bin, out=np.zeros_like(a), where=w_bin > 0), 0.0, 1.0)
    return means.window, share, np.maximum(c, 0.0), d


def draw_fast(means: StreamMeans, reps: int, seed: int) -> Draws:
    """reps repetitions of both streams drawn from one case's means (see the module docstring)."""
    w, share, c, d = split_means(means)
    n_bins = share.shape[-1]
    window = _generator(seed, FAST_WINDOW).poisson(w, size=(reps, w.size))
    w_bin = window.reshape(reps, n_bins, -1).sum(axis=-1)
    ring0 = _generator(seed, FAST_SPLIT).binomial(w_bin, share)
    ring1 = w_bin - ring0 + _generator(seed, FAST_RING1).poisson(c, size=(reps, n_bins))
    ring2 = _generator(seed, FAST_RING2).poisson(d, size=(reps, n_bins))
    return Draws(rings=np.stack([ring0, ring1, ring2], axis=-1), window=window, t_s=frame_end_stamps_s(w.size),
                 saturated=np.zeros(reps, dtype=bool), lost=np.zeros(reps, dtype=bool),
                 aoa_error_rad=np.full(reps, np.nan))


def draw_full(case: Case, reps: int, n_frames: int = N_FRAMES, frames_per_bin: int = FRAMES_PER_BIN,
              known_aoa: bool = False) -> Draws:
    """reps repetitions rendered as images and reduced by the aoa_rings code (see the module docstring)."""
    model = signal_model(case.make_atmosphere(), case.azimuth_deg, case.elevation_deg)
    imager = shared_imager()
    engagement = Engagement(case.intensity_mw_sr, case.velocity_mps, case.range_m, math.radians(case.azimuth_deg),
                            math.radians(case.elevation_deg), case.make_atmosphere())
    warm = AOA_FRAMES - 1
    ends = frame_end_stamps_s(n_frames + warm, imager.frame_period_s)
    rings = np.empty((reps, n_frames, model.n_rings), dtype=np.int64)
    window = np.empty((reps, n_frames), dtype=np.int64)
    saturated, lost = np.zeros(reps, dtype=bool), np.zeros(reps, dtype=bool)
    aoa_error = np.full(reps, np.nan) if known_aoa else np.zeros(reps)
    for rep in range(reps):
        rng = _generator(case.seed, FULL_IMAGES, rep)
        integrator = RingIntegrator(model.geometry.radii_deg, model.geometry.window_radius_deg, frames_per_bin,
                                    AOA_FRAMES)
        for f, end_s in enumerate(ends[warm if known_aoa else 0:], start=warm if known_aoa else 0):
            counts = imager.noisy_frame(engagement, end_s, rng).counts
            if known_aoa:
                sums, detected, unit = model.geometry.ring_sums(counts, model.aoa_unit, imager.full_scale), True, None
            else:
                found = integrator.add(FIRST_FRAME_INDEX + f - warm, round(end_s * 1e9), counts, imager.full_scale)
                sums, detected, unit = found.sums, found.aoa.detected, found.aoa.unit
            if f < warm:
                continue
            k = f - warm
            rings[rep, k], window[rep, k] = sums.sums, sums.window_sum
            saturated[rep] |= sums.saturated
            lost[rep] |= not detected
            if unit is not None:
                aoa_error[rep] = max(aoa_error[rep], math.acos(min(1.0, float(unit @ model.aoa_unit))))
    binned = rings.reshape(reps, n_frames // frames_per_bin, frames_per_bin, model.n_rings).sum(axis=2)
    return Draws(rings=binned, window=window, t_s=ends[warm:], saturated=saturated, lost=lost, aoa_error_rad=aoa_error,
                 azimuth_deg=case.azimuth_deg, elevation_deg=case.elevation_deg)
