"""One populated message of each tti_msgs type, and the project topic each travels on; streams of
ring and window sums drawn from the signal model, as aoa_rings publishes them."""
import math
from functools import cache

import numpy as np

from tti_core.physics.atmosphere import preset
from tti_core.streams.signal_model import SignalModel, ring_bin_means, window_frame_means
from tti_msgs.msg import EngagementTruth, RingSums, TtiConfidence, TtiEstimate
from tti_ros.conversions import frame_to_msg, ns_to_stamp

T0_NS = 5 * 10**9  # the streams' first stamp

#: message type name -> the project topic it is published on (docs/design.md 3)
TOPICS = {"UvFrame": "/uv/frame", "RingSums": "/uv/rings", "TtiEstimate": "/tti/param_match/estimate",
          "TtiConfidence": "/tti/param_match/confidence", "EngagementTruth": "/tti/truth"}


def sample_messages(stamp_ns: int = 12_345_678_901, n_pixels: int = 8):
    """One populated message of each type (every field away from its default)."""
    counts = (np.arange(6 * n_pixels**2) % 65536).astype(np.uint16).reshape(6, n_pixels, n_pixels)
    frame = frame_to_msg(counts, stamp_ns=stamp_ns, frame_index=42, integration_time_s=0.01,
                         bit_depth=16, saturated_pixels=3)
    rings = RingSums(first_frame_index=10, last_frame_index=19, frames_binned=10, integration_time_s=0.1,
                     aoa_azimuth_rad=0.25, aoa_elevation_rad=-0.5, ring_inner_radius_deg=[0.0, 2.5, 14.0],
                     ring_outer_radius_deg=[2.5, 14.0, 45.0], sums=[1000, 200, 30], pixels=[40, 1200, 9000],
                     saturated=True, status=RingSums.STATUS_INCOMPLETE)
    est = TtiEstimate(method="param_match/poisson", valid=True, status=TtiEstimate.STATUS_AT_BOUND, message="edge",
                      tti_s=4.0, range_m=2000.0, closing_velocity_mps=500.0, intensity_mw_sr=50.0,
                      atmosphere_index=5, iterations=7, compute_time_s=0.001, window_start=ns_to_stamp(10**9),
                      frames_used=20)
    conf = TtiConfidence(method="curve_fit/profile", standard_error_s=0.3, interval_lower_s=3.5,
                         interval_upper_s=math.inf, interval_level=0.9, confidence=0.8,
                         confidence_kind=TtiConfidence.CONFIDENCE_POSTERIOR_20PCT, fit_cost=12.5)
    truth = EngagementTruth(frame_index=5, tti_s=9.0, range_m=4500.0, closing_velocity_mps=500.0,
                            intensity_mw_sr=50.0, aoa_azimuth_rad=0.1, aoa_elevation_rad=0.2,
                            atmosphere_index=5, ozone_ppb=40.0, visibility_km=23.0, arena="rural",
                            altitude_m=1500.0)
    for m in (rings, est, conf, truth):
        m.header.stamp = ns_to_stamp(stamp_ns)
        m.header.frame_id = "uv_array"
    return [frame, rings, est, conf, truth]


@cache
def preset_model() -> SignalModel:
    """The signal model of thesis atmosphere 5 at boresight (built once)."""
    return SignalModel(preset(5))


def bins_msgs(n_bins=25, seed=1, intensity=50.0, v=500.0, range_end=1500.0):
    """n_bins consecutive /uv/rings messages of a Poisson draw from the signal model."""
    means = ring_bin_means(preset_model(), intensity, v, range_end, n_bins=n_bins)
    z = np.random.default_rng(seed).poisson(means)
    msgs = []
    for b in range(n_bins):
        m = RingSums(first_frame_index=10 * b, last_frame_index=10 * b + 9, frames_binned=10, integration_time_s=0.1,
                     ring_inner_radius_deg=[0.0, 2.5, 14.0], ring_outer_radius_deg=[2.5, 14.0, 45.0],
                     sums=[int(x) for x in z[b]], pixels=[20, 900, 8000])
        m.header.stamp = ns_to_stamp(T0_NS + (b + 1) * 10**8)
        msgs.append(m)
    return msgs, z


def window_msgs(n_frames=230, seed=2, intensity=50.0, v=500.0, range_end=1200.0):
    means = window_frame_means(preset_model(), intensity, v, range_end, n_frames=n_frames)
    counts = np.random.default_rng(seed).poisson(means)
    msgs = []
    for k in range(n_frames):
        m = RingSums(first_frame_index=k, last_frame_index=k, frames_binned=1, integration_time_s=0.01,
                     ring_inner_radius_deg=[0.0], ring_outer_radius_deg=[10.0], sums=[int(counts[k])], pixels=[300])
        m.header.stamp = ns_to_stamp(T0_NS + (k + 1) * 10**7)
        msgs.append(m)
    return msgs, counts


def both_streams(n_bins=24, seed=4, intensity=50.0, v=500.0, range_end=1200.0):
    """Ring bins and window frames of the SAME Poisson frames: per-annulus draws A, B, C, D."""
    annuli = SignalModel(preset(5), ring_radii_deg=(2.5, 10.0, 14.0, 45.0))
    rng = np.random.default_rng(seed)
    n_frames = 10 * n_bins
    frame_means = annuli.frame_means(intensity, v, range_end, n_frames)  # (frames, 4)
    abcd = rng.poisson(frame_means)
    window = abcd[:, 0] + abcd[:, 1]
    rings = np.stack([abcd[:, 0], abcd[:, 1] + abcd[:, 2], abcd[:, 3]], axis=1).reshape(n_bins, 10, 3).sum(axis=1)
    msgs = []
    for k in range(n_frames):
        m = RingSums(first_frame_index=k, last_frame_index=k, frames_binned=1, integration_time_s=0.01,
                     ring_inner_radius_deg=[0.0], ring_outer_radius_deg=[10.0], sums=[int(window[k])], pixels=[300])
        m.header.stamp = ns_to_stamp(T0_NS + (k + 1) * 10**7)
        msgs.append(("/uv/window", m))
        if (k + 1) % 10 == 0:
            b = k // 10
            r = RingSums(first_frame_index=10 * b, last_frame_index=k, frames_binned=10, integration_time_s=0.1,
                         ring_inner_radius_deg=[0.0, 2.5, 14.0], ring_outer_radius_deg=[2.5, 14.0, 45.0],
                         sums=[int(x) for x in rings[b]], pixels=[20, 900, 8000])
            r.header.stamp = m.header.stamp
            msgs.append(("/uv/rings", r))
    return msgs, rings, window
