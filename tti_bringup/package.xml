<?xml version="1.0"?>
<?xml-model href="http://download.ros.org/schema/package_format3.xsd" schematypens="http://www.w3.org/2001/XMLSchema"?>
<package format="3">
  <name>tti_bringup</name>
  <version>0.1.0</version>
  <description>Bringup of the TTI suite: the pipeline runner and demo, and record / play / echo tools that write and read standard rosbag2 MCAP bags where ros2cli and rosbag2 are not installed.</description>
  <maintainer email="tti-maintainers@example.org">TTI maintainers</maintainer>
  <license>Apache-2.0</license>

  <exec_depend>rclpy</exec_depend>
  <exec_depend>ament_index_python</exec_depend>
  <exec_depend>rosgraph_msgs</exec_depend>
  <exec_depend>diagnostic_msgs</exec_depend>
  <exec_depend>tti_msgs</exec_depend>
  <exec_depend>tti_core</exec_depend>
  <exec_depend>tti_ros</exec_depend>
  <exec_depend>tti_sensor_sim</exec_depend>
  <exec_depend>tti_estimator</exec_depend>
  <exec_depend>python3-yaml</exec_depend>
  <exec_depend>python3-matplotlib</exec_depend>
  <!-- bag_info reads metadata with rosbags (pip through rosdep, see tti_ros) -->
  <exec_depend>python3-rosbags-pip</exec_depend>
  <!-- the launch files (launch/*.launch.py) and `ros2 launch` -->
  <exec_depend>launch</exec_depend>
  <exec_depend>launch_ros</exec_depend>
  <exec_depend>ros2launch</exec_depend>

  <!-- the repository's test suite (tests/): pytest with pytest-timeout, hypothesis for the fuzz tests -->
  <test_depend>python3-pytest</test_depend>
  <test_depend>python3-pytest-timeout</test_depend>
  <test_depend>python3-hypothesis</test_depend>
  <!-- a ROS_DOMAIN_ID of the test session's own (tests/conftest.py) -->
  <test_depend>domain_coordinator</test_depend>

  <export>
    <build_type>ament_python</build_type>
  </export>
</package>
