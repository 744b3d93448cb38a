# ROS 2 parameters of `tti_estimator param_match`, each at its default (generated from the node's
# parameter table: python -m tti_bringup.params_files; tests/ros/test_params_files.py keeps it current).
#   ros2 run tti_estimator param_match --ros-args --params-file \
#     $(ros2 pkg prefix tti_estimator)/share/tti_estimator/config/param_match.params.yaml
# A parameter this node does not have stops it with one line and exit code 2.
/**:
  ros__parameters:
    # continuous: the atmosphere continuous, marginalized (improved, in a worker process); poisson:
    # multinomial likelihood with posterior over the 27 presets; thesis: eq. 3.8 dot product,
    # coarse-to-fine search (3.4); thesis_exhaustive: eq. 3.8, every entry; one of: continuous,
    # poisson, thesis, thesis_exhaustive
    method: 'continuous'
    # continuous: worker methods: estimate every window in order (replays, --fast runs, regression
    # tests: the estimates arrive late if the worker falls behind) instead of the newest whenever
    # the worker is free (real time: an estimate is at most about one estimate's time late; the
    # windows skipped are counted on /diagnostics as windows_superseded)
    every_window: false
    # worker methods, every_window false: how much lower than the node's the worker process's
    # priority is (a niceness, 0 to 19; 10 on a loaded computer keeps the sensor chain's cores for
    # it, at the cost of fewer continuous estimates); every_window runs keep the node's; [0, 19]
    worker_nice: 0
    # continuous: AOA grid its models are built on (0: boresight whatever the AOA) [deg]; [0, 45]
    aoa_grid_deg: 2.0
    # the preset methods (poisson, thesis, thesis_exhaustive): canonical set file (empty:
    # $TTI_CACHE_DIR or ~/.cache/tti_core); built there if missing or stale (a file that is not a
    # set, a directory or a missing directory is refused)
    canonical_set_path: ''
    # 10 Hz bins per window (the canonical set's, thesis 3.1.3) [bins]; [20, 20]
    window_length: 20
    # reliability of the input subscription; one of: reliable, best_effort
    qos_reliability: 'reliable'
