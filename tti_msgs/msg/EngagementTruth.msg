# Ground truth of the simulated engagement, published by uv_imager on /tti/truth for
# evaluation only: no estimator subscribes to it.

# stamp: end of integration of the frame this truth belongs to; frame_id: uv_array.
std_msgs/Header header
uint64 frame_index

# True time to intercept at the stamp [s], range [m] and closing velocity [m/s].
float64 tti_s
float64 range_m
float64 closing_velocity_mps

# Source radiant intensity in band [mW/sr].
float64 intensity_mw_sr

# Angle of arrival, body frame (REP-103) [rad].
float64 aoa_azimuth_rad
float64 aoa_elevation_rad

# Atmosphere: thesis preset number (1..27) or 0 for explicit values, and its parameters.
int32 atmosphere_index
float64 ozone_ppb
float64 visibility_km
string arena
float64 altitude_m
