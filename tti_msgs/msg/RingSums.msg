# Pixel sums in angular annuli around the angle of arrival (thesis 3.1.2, 4.1).
# /uv/rings: three rings, each the sum of 10 consecutive 100 Hz frames (a 10 Hz bin).
# /uv/window: one rho window ([0, 10) deg), the sum of every single frame.

# stamp: end of integration of the last frame in the sum; frame_id: uv_array.
std_msgs/Header header

# Frame indices of the first and last frame summed (inclusive).
uint64 first_frame_index
uint64 last_frame_index

# Number of frames summed (last - first + 1 when no frame is missing).
uint32 frames_binned

# Total integration time of the sums [s] (frames_binned x the frame period).
float64 integration_time_s

# Angle of arrival used as the ring centre, body frame (REP-103) [rad]:
# azimuth from +x toward +y, elevation up from the x-y plane. For a bin, the last frame's.
float64 aoa_azimuth_rad
float64 aoa_elevation_rad

# Ring k covers pixels whose centre lies at an angle in [inner_k, outer_k) from the AOA [deg].
float64[] ring_inner_radius_deg
float64[] ring_outer_radius_deg

# Summed counts per ring, same order as the radii [counts].
uint64[] sums

# Number of pixels summed per ring (for background or dark-count models).
uint32[] pixels

# True if any pixel inside the rings saturated in any summed frame: the sums are then low.
bool saturated

# Status of the sums (STATUS_* below); estimators skip sums that are not STATUS_OK.
uint8 status
uint8 STATUS_OK = 0
# No pixel rose above the noise: no source, AOA meaningless, sums are background only.
uint8 STATUS_NO_SOURCE = 1
# A frame inside the bin was malformed and skipped; the bin holds fewer frames.
uint8 STATUS_INCOMPLETE = 2
