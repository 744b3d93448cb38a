# ROS 2 parameters of `tti_estimator curve_fit`, each at its default (generated from the node's
# parameter table: python -m tti_bringup.params_files; tests/ros/test_params_files.py keeps it current).
#   ros2 run tti_estimator curve_fit --ros-args --params-file \
#     $(ros2 pkg prefix tti_estimator)/share/tti_estimator/config/curve_fit.params.yaml
# A parameter this node does not have stops it with one line and exit code 2.
/**:
  ros__parameters:
    # profile: Poisson profile likelihood over TTI (improved, always an estimate); thesis: Newton-
    # Raphson on log data (4.3); one of: profile, thesis
    method: 'profile'
    # frames per window (thesis 4.3.4.4: 2 s at 100 Hz) [frames]; [10, 10000]
    window_length: 200
    # an estimate every this many frames [frames]; [1, 10000]
    publish_every_frames: 10
    # thesis wavelength correction factor applied to the thesis fit (4.3.4.5); [0.5, 2]
    zeta: 1.0
    # thesis local averaging below this mean count per frame (4.3.4.7) [counts]; [0, 1e+09]
    local_average_below: 50.0
    # reliability of the input subscription; one of: reliable, best_effort
    qos_reliability: 'reliable'
