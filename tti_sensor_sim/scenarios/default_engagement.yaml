# A scenario file (not a ROS parameters file): the default engagement of `make demo`.
# A flat mapping of the keys of tti_core.physics.scenario.Scenario. Give it to the imager as
#   ros2 run tti_sensor_sim uv_imager --ros-args -p scenario_file:=<this file>
# or to the runners as --scenario <this file> (launch files: scenario:=<this file>).
# ROS parameters files (--params-file) are the *.params.yaml in share/<package>/config/.
# 50 mW/sr closing at 500 m/s from 4500 m, AOA straight ahead (the thesis's own reference cell,
# 3.6, docs/design.md 8), in air that is none of the 27 presets: 25 ppb of ozone and 12 km visibility,
# rural (between the low and nominal levels of thesis table 3.1), the world the nodes meet.
# `--set atmosphere=5` gives the thesis's atmosphere 5.
intensity_mw_sr: 50.0
velocity_mps: 500.0
start_range_m: 4500.0
atmosphere: 0
ozone_ppb: 25.0
visibility_km: 12.0
arena: rural
azimuth_deg: 0.0
elevation_deg: 0.0
n_pixels: 128
frame_rate_hz: 100.0
seed: 1
stop_range_m: 150.0
