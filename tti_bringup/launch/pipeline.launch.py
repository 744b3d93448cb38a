"""The pipeline, one process per node: simulator, ring node, estimators and (optionally) the recorder.

    ros2 launch tti_bringup pipeline.launch.py
    ros2 launch tti_bringup pipeline.launch.py namespace:=pod1 estimators:=param_match,fusion,track
    ros2 launch tti_bringup pipeline.launch.py scenario:=my_engagement.yaml fast:=true record:=bags/run1
    ros2 launch tti_bringup pipeline.launch.py --show-args

The same nodes, parameters and remappings as `ros2 run tti_bringup pipeline --processes`, from the
same table (tti_bringup.launch_table); the launch ends 1.5 s after the engagement does.
"""
from tti_bringup.launch_table import launch_description


def generate_launch_description():
    return launch_description("pipeline")
