# ROS 2 parameters of `tti_estimator fusion`, each at its default (generated from the node's
# parameter table: python -m tti_bringup.params_files; tests/ros/test_params_files.py keeps it current).
#   ros2 run tti_estimator fusion --ros-args --params-file \
#     $(ros2 pkg prefix tti_estimator)/share/tti_estimator/config/fusion.params.yaml
# A parameter this node does not have stops it with one line and exit code 2.
/**:
  ros__parameters:
    # joint estimator: joint/continuous (the atmosphere continuous, every window, tens of ms, in a
    # worker process), joint/poisson (the 27 presets, every window, a few ms) or
    # joint/continuous_exact (exact physics, about 1 s a window: the newest window whenever it is
    # free); one of: joint/continuous, joint/poisson, joint/continuous_exact
    method: 'joint/continuous'
    # joint/continuous_exact: prior probability that the atmosphere is one of the 27 presets, in (0,
    # 1)
    preset_prior_mass: 0.5
    # worker methods: estimate every window in order (replays, --fast runs, regression tests: the
    # estimates arrive late if the worker falls behind) instead of the newest whenever the worker is
    # free (real time: an estimate is at most about one estimate's time late; the windows skipped
    # are counted on /diagnostics as windows_superseded)
    every_window: false
    # worker methods, every_window false: how much lower than the node's the worker process's
    # priority is (a niceness, 0 to 19; 10 on a loaded computer keeps the sensor chain's cores for
    # it, at the cost of fewer continuous estimates); every_window runs keep the node's; [0, 19]
    worker_nice: 0
    # AOA grid the joint models are built on (0: the boresight model whatever the AOA) [deg]; [0,
    # 45]
    aoa_grid_deg: 2.0
    # frames the window stream may lag a ring bin before the rings go alone [frames]; [1, 10000]
    lag_frames: 50
    # reliability of the input subscriptions; one of: reliable, best_effort
    qos_reliability: 'reliable'
