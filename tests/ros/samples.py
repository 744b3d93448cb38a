"""One populated message of each tti_msgs type, and the project topic each travels on."""
import math

import numpy as np

from tti_msgs.msg import EngagementTruth, RingSums, TtiConfidence, TtiEstimate
from tti_ros.conversions import frame_to_msg, ns_to_stamp

#: message type name -> the project topic it is published on (DESIGN 3)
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
