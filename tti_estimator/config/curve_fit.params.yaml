# ROS 2 parameters of `tti_estimator curve_fit`, each at its default (generated from the node's
# parameter table: python -m tti_bringup.params_files; tests/ros/test_params_files.py keeps it current).
#   ros2 run tti_estimator curve_fit --ros-args --params-file \
#     $(ros2 pkg prefix tti_estimator)/share/tti_estimator/config/curve_fit.params.yaml
# A parameter this node does not have stops it with one line and exit code 2.
/**:
  ros__parameters:
    # continuous: the continuous-atmosphere model, the atmosphere marginalized (improved,
    # calibrated, in a worker process); hybrid: the thesis Newton-Raphson seeded by the coarse
    # canonical-set estimate of the same instant's ring bins (thesis 5.5; subscribes uv/rings too);
    # profile: Poisson profile likelihood of eq. 4.12 (always an estimate); thesis: Newton-Raphson
    # on log data (4.3); one of: continuous, thesis, hybrid, profile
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
    # hybrid: canonical set file (empty: $TTI_CACHE_DIR or ~/.cache/tti_core); built there if
    # missing or stale (a file that is not a set, a directory or a missing directory is refused)
    canonical_set_path: ''
    # hybrid: frames the window stream may be past a window before its seed's ring bins are given up
    # (the window's estimate then says so) [frames]; [1, 10000]
    lag_frames: 50
    # frames per window (thesis 4.3.4.4: 2 s at 100 Hz; continuous: at least its model's 200)
    # [frames]; [10, 10000]
    window_length: 200
    # an estimate every this many frames (hybrid: a multiple of the ring bins' 10 frames) [frames];
    # [1, 10000]
    publish_every_frames: 10
    # thesis wavelength correction factor applied to the thesis and hybrid fits (4.3.4.5); [0.5, 2]
    zeta: 1.0
    # thesis and hybrid: local averaging below this mean count per frame (4.3.4.7) [counts]; [0,
    # 1e+09]
    local_average_below: 50.0
    # reliability of the input subscription; one of: reliable, best_effort
    qos_reliability: 'reliable'
