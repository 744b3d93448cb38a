# ROS 2 parameters of `tti_estimator tracker`, each at its default (generated from the node's
# parameter table: python -m tti_bringup.params_files; tests/ros/test_params_files.py keeps it current).
#   ros2 run tti_estimator tracker --ros-args --params-file \
#     $(ros2 pkg prefix tti_estimator)/share/tti_estimator/config/tracker.params.yaml
# A parameter this node does not have stops it with one line and exit code 2.
/**:
  ros__parameters:
    # estimator family to track: tti/<input>/estimate and /confidence
    input: 'fusion'
    # the input estimator's window length (decides which windows are disjoint) [s]; [0.01, 600]
    window_s: 2.0
    # outlier gate on a new estimate against the track [sigma]; [0.5, 100]
    gate_sigma: 4.0
    # outliers in a row that restart the track (the engagement changed); [1, 1000]
    resets_after: 3
    # an AOA move larger than this restarts the track (a new source) [deg]; (0, 180]
    aoa_jump_deg: 5.0
    # no usable estimate for this long drops the track (a lost source) [s]; [0.01, 600]
    lost_after_s: 1.0
    # publish at every uv/window frame (100 Hz) instead of at every input estimate
    publish_on_frames: false
