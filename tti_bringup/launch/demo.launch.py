"""The demo topology, one process per node: every real-time estimator, the recorder, and the demo's
monitor printing the estimates beside the truth (then estimates.csv, estimates.png, bag/ in out).

    ros2 launch tti_bringup demo.launch.py
    ros2 launch tti_bringup demo.launch.py namespace:=pod1 fast:=true out:=bags/demo/pod1
    ros2 launch tti_bringup demo.launch.py estimators:=fusion,fusion_exact,track

The same nodes as `ros2 run tti_bringup demo` (there in one process), from the same table
(tti_bringup.launch_table); the launch ends once the monitor has every estimate.
"""
from tti_bringup.launch_table import launch_description


def generate_launch_description():
    return launch_description("demo")
