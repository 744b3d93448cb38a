# ROS 2 parameters of `tti_bringup play`, each at its default (generated from the node's
# parameter table: python -m tti_bringup.params_files; tests/ros/test_params_files.py keeps it current).
#   ros2 run tti_bringup play --ros-args --params-file \
#     $(ros2 pkg prefix tti_bringup)/share/tti_bringup/config/play.params.yaml
# A parameter this node does not have stops it with one line and exit code 2.
/**:
  ros__parameters:
    # rosbag2 directory to replay
    bag: ''
    # replay speed factor (2.0 = twice as fast); [0.001, 1000]
    rate: 1.0
    # ignore the recorded spacing: publish as fast as possible
    fast: false
    # publish /clock from the bag's log times
    clock: false
    # topics to replay (empty: all)
    topics: ['']
    # replay what is intact of a damaged bag (and report what is skipped) instead of refusing it
    skip_damaged: false
    # wait before the first message, for subscribers to match [s]; [0, 60]
    start_delay_s: 0.5
