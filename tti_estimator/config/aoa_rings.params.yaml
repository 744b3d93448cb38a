# ROS 2 parameters of `tti_estimator aoa_rings`, each at its default (generated from the node's
# parameter table: python -m tti_bringup.params_files; tests/ros/test_params_files.py keeps it current).
#   ros2 run tti_estimator aoa_rings --ros-args --params-file \
#     $(ros2 pkg prefix tti_estimator)/share/tti_estimator/config/aoa_rings.params.yaml
# A parameter this node does not have stops it with one line and exit code 2.
/**:
  ros__parameters:
    # outer radii of the three rings around the AOA (thesis 3.1.2: 2.5, 14, 45; the estimators
    # refuse sums of rings their models are not built for) [deg]
    ring_radii_deg: [2.5, 14.0, 45.0]
    # rho window radius (thesis 4.3.4.1) [deg]; (0, 180]
    window_radius_deg: 10.0
    # frames summed per uv/rings bin (thesis 3.1.3: 10 Hz from 100 Hz) [frames]; [1, 1000]
    frames_per_bin: 10
    # consecutive frames summed for the AOA estimate (1: each frame alone, as the thesis; see
    # tti_core.streams.ring_stream) [frames]; [1, 1000]
    aoa_frames: 10
    # reliability of the uv/frame subscription; one of: reliable, best_effort
    qos_reliability: 'reliable'
    # in a process of its own, rebuild the node on a new DDS participant when uv/frame has a
    # publisher and no frame came for this long of the node's running time (tti_ros.link_watch; 0:
    # never) [s]; [0, 600]
    frame_silence_s: 0.0
