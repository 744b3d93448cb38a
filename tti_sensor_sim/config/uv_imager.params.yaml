# ROS 2 parameters of `tti_sensor_sim uv_imager`, each at its default (generated from the node's
# parameter table: python -m tti_bringup.params_files; tests/ros/test_params_files.py keeps it current).
#   ros2 run tti_sensor_sim uv_imager --ros-args --params-file \
#     $(ros2 pkg prefix tti_sensor_sim)/share/tti_sensor_sim/config/uv_imager.params.yaml
# A parameter this node does not have stops it with one line and exit code 2.
/**:
  ros__parameters:
    # source in-band radiant intensity [mW/sr] (thesis test set: 5 to 500)
    intensity_mw_sr: 50.0
    # constant closing velocity [m/s]
    velocity_mps: 500.0
    # range at the end of the first frame [m]
    start_range_m: 4500.0
    # if > 0: time to intercept at the end of the first frame [s], overriding start_range_m
    start_tti_s: 0.0
    # thesis table 3.1 preset 1..27, or 0 to use ozone_ppb, visibility_km, arena, altitude_m
    atmosphere: 5
    # ozone mixing ratio [ppb] (atmosphere 0)
    ozone_ppb: 40.0
    # visibility (meteorological range) [km] (atmosphere 0)
    visibility_km: 23.0
    # aerosol arena: rural, desert, maritime or urban (atmosphere 0)
    arena: 'rural'
    # platform altitude [m] (atmosphere 0)
    altitude_m: 1500.0
    # angle of arrival, azimuth from +x toward +y [deg]
    azimuth_deg: 0.0
    # angle of arrival, elevation up from the x-y plane [deg]
    elevation_deg: 0.0
    # pixels per side of each of the six sensors
    n_pixels: 128
    # frame rate [Hz] (integration period = 1 / rate)
    frame_rate_hz: 100.0
    # noise seed: frame k draws from a generator seeded by (seed, k)
    seed: 1
    # the engagement ends when the range falls below this [m]
    stop_range_m: 100.0
    # if > 0: end after this long at the latest [s]
    duration_s: 0.0
    # Gaussian optics and crosstalk blur of the direct spot [pixel pitches]
    psf_sigma_px: 0.6
    # dark counts per pixel per second
    dark_counts_per_pixel_s: 0.0
    # readout bit depth: pixels saturate at 2^bit_depth - 1
    bit_depth: 16
    # stamp of the first frame's start of integration [s]
    start_time_s: 1000.0
    # scenario YAML file; its keys override the parameters of the same name
    scenario_file: ''
    # true: one frame per frame period of wall time; false: as fast as possible, with /clock
    realtime: true
    # stamp frames from the node clock, frame 0 integrating from when it may go out, instead of from
    # start_time_s
    stamp_from_clock: false
    # wait for this many uv/frame subscribers before the first frame; [0, 100]
    wait_for_subscribers: 0
    # longest wait for subscribers before starting anyway [s]; [0, 3600]
    wait_timeout_s: 30.0
    # wait this long after the subscribers matched, before the first frame (lets every reader finish
    # matching: a recorder must not miss frame 0) [s]; [0, 60]
    start_delay_s: 0.0
    # as fast as possible, or lossless in real time: frames ahead of the last uv/window seen (0: no
    # pacing) [frames]; [0, 100000]
    max_frames_ahead: 10
    # real time paced on uv/window like as fast as possible: frames are held back while downstream
    # lags, never lost (tests, soaks)
    lossless: false
    # reliability of uv/frame; one of: reliable, best_effort
    qos_reliability: 'reliable'
    # frame_id of frames and truth: the sensor array's body frame (REP-103: x forward, y left, z
    # up), placed on the platform by a static transform
    frame_id: 'uv_array'
    # frame_id of the six images (+x, -x, +y, -y, +z, -z): each sensor's optical frame (z along its
    # boresight, x toward increasing column, y toward increasing row)
    sensor_frame_ids:
      - 'uv_sensor_px'
      - 'uv_sensor_nx'
      - 'uv_sensor_py'
      - 'uv_sensor_ny'
      - 'uv_sensor_pz'
      - 'uv_sensor_nz'
