# ROS 2 parameters of `tti_bringup record`, each at its default (generated from the node's
# parameter table: python -m tti_bringup.params_files; tests/ros/test_params_files.py keeps it current).
#   ros2 run tti_bringup record --ros-args --params-file \
#     $(ros2 pkg prefix tti_bringup)/share/tti_bringup/config/record.params.yaml
# A parameter this node does not have stops it with one line and exit code 2.
/**:
  ros__parameters:
    # directory of the new bag (must not exist)
    output: ''
    # topics to record (relative names resolve in the recorder's namespace, as ros2 bag record
    # resolves them)
    topics:
      - 'uv/frame'
      - 'uv/rings'
      - 'uv/window'
      - 'tti/truth'
      - '/diagnostics'
      - 'tti/param_match/estimate'
      - 'tti/param_match/confidence'
      - 'tti/param_match_presets/estimate'
      - 'tti/param_match_presets/confidence'
      - 'tti/param_match_thesis/estimate'
      - 'tti/param_match_thesis/confidence'
      - 'tti/curve_fit/estimate'
      - 'tti/curve_fit/confidence'
      - 'tti/curve_fit_thesis/estimate'
      - 'tti/curve_fit_thesis/confidence'
      - 'tti/curve_fit_hybrid/estimate'
      - 'tti/curve_fit_hybrid/confidence'
      - 'tti/curve_fit_profile/estimate'
      - 'tti/curve_fit_profile/confidence'
      - 'tti/fusion/estimate'
      - 'tti/fusion/confidence'
      - 'tti/fusion_presets/estimate'
      - 'tti/fusion_presets/confidence'
      - 'tti/fusion_exact/estimate'
      - 'tti/fusion_exact/confidence'
      - 'tti/track/estimate'
      - 'tti/track/confidence'
    # record every topic that appears (like ros2 bag record -a)
    all_topics: false
    # MCAP chunk compression; one of: zstd, none
    compression: 'zstd'
    # how often to look for new topics [s]; [0.01, 10]
    discovery_period_s: 0.2
    # how often the open chunk is written to the file: at most this much is lost if the recorder is
    # killed outright [s]; [0.005, 10]
    chunk_period_s: 0.05
