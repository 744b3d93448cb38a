# One integration period of the six-sensor UV imager (thesis 1.3, 2.2).
# Published on /uv/frame at the frame rate (default 100 Hz).

# stamp: end of the integration period; frame_id: uv_array (platform body frame, REP-103:
# x forward, y left, z up).
std_msgs/Header header

# Frames since the imager started, 0-based; consecutive frames differ by exactly 1.
uint64 frame_index

# Integration period T of this frame [s] (thesis eq. 2.6).
float64 integration_time_s

# The six sensors, in this order: +x, -x, +y, -y, +z, -z boresights (SENSOR_* below).
# Each: encoding mono16, counts per pixel; header.frame_id uv_sensor_px, uv_sensor_nx, ...
# Row r, column c of a sensor look along its gnomonic tangent plane (see tti_core.physics.sensor).
sensor_msgs/Image[6] images

# Pixels that reached the readout full scale (2^bit_depth - 1) in this frame, all sensors.
uint32 saturated_pixels

# Readout bit depth used for saturation [bits].
uint8 bit_depth

uint8 SENSOR_PX = 0
uint8 SENSOR_NX = 1
uint8 SENSOR_PY = 2
uint8 SENSOR_NY = 3
uint8 SENSOR_PZ = 4
uint8 SENSOR_NZ = 5
